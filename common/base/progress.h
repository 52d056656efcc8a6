// A progress bar on the terminal for long work (loading, a big poster, recording), drawn on standard
// error only when it is a terminal, so logs and pipes stay clean.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace tessera {

class ProgressBar {
 public:
  // `enabled` false: draws nothing (for a quiet run); it also draws nothing when stderr is not a tty.
  explicit ProgressBar(bool enabled = true) : enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() { finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // "label [#######.....]  7 of 12"; redrawn in place when the fraction moves on visibly.
  void update(const std::string& label, uint64_t done, uint64_t total) {
    if (!enabled_ || total == 0) return;
    const int width = 30, filled = int(double(done) / double(total) * width + 0.5);
    if (label == label_ && filled == filled_ && done != total) return;
    label_ = label;
    filled_ = filled;
    std::fprintf(stderr, "\r%s [%s%s] %llu of %llu\x1b[K", label.c_str(), std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(width - filled), '.').c_str(), (unsigned long long)done, (unsigned long long)total);
    std::fflush(stderr);
    drawn_ = true;
  }
  // Ends the line (the next output starts on a fresh one).
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
    label_.clear();
    filled_ = -1;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::string label_;
  int filled_ = -1;
};

}  // namespace tessera
