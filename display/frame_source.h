// What the master renders, frame after frame. The batch orbit (`--frames N --orbit DEG`) is one
// source; the live service and camera paths are others.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/scene/scene.h"

namespace tessera {

struct FrameRequest {
  Framing framing;          // the framing camera of this frame (ignored when the scene has a camera file)
  std::string poster_path;  // empty: no poster
  std::string tiles_dir;    // empty: no tile PNGs
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The request for frame `frame_id` (0, 1, ...), or nullopt when the run is over.
  virtual std::optional<FrameRequest> next(uint64_t frame_id) = 0;
};

// N frames; frame k's azimuth is the base framing's plus k * degrees / N (elevation and zoom
// unchanged). The poster path and tiles directory take the frame number (framePath).
class OrbitFrames final : public FrameSource {
 public:
  OrbitFrames(const Framing& base, int frames, double degrees, std::string poster_pattern,
              std::string tiles_pattern);
  std::optional<FrameRequest> next(uint64_t frame_id) override;

 private:
  Framing base_;
  int frames_;
  double degrees_;
  std::string poster_pattern_, tiles_pattern_;
};

// Frame k's azimuth in an orbit of `frames` frames over `degrees`.
double orbitAzimuth(double base_deg, int frame, int frames, double degrees);

// A path with one printf-style integer conversion (%d, %4d, %04d; %% is a literal %) formatted with
// `frame`; a path without one is returned as it is.
std::string framePath(const std::string& pattern, uint64_t frame);
// Whether `pattern` holds exactly one such conversion. Throws InputError (naming `option`) for any other
// use of % (a second conversion, %s, a dangling %).
bool hasFrameNumber(const std::string& pattern, const std::string& option);

}  // namespace tessera
