// The per-frame statistics CSV of a wall run: one row per frame and rank, written as frames finish so a
// long run's figures survive its end.
#pragma once

#include <fstream>
#include <span>
#include <string>

#include "common/protocol/control_messages.h"

namespace tessera {

class StatsCsv {
 public:
  // Creates (truncates) `path` and writes the header. Throws RuntimeError if it cannot.
  explicit StatsCsv(const std::string& path);
  // Appends one frame's rows (in the order given) and flushes.
  void write(std::span<const FrameStats> frame);

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace tessera
