// What the master renders, frame after frame. The batch orbit (`--frames N --orbit DEG`) is one
// source; the live service and camera paths are others.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/model/camera.h"
#include "common/model/image.h"
#include "common/model/transfer_function.h"
#include "common/protocol/control_messages.h"
#include "common/scene/scene.h"

namespace tessera {

// One frame as its source wants it. What is not set comes from the scene request.
struct FrameRequest {
  Framing framing;                     // the framing camera (unless `camera` or the scene's camera file)
  std::optional<Camera> camera;        // an explicit camera (a trackball, a camera path)
  std::optional<std::string> field;    // a field other than the loaded one: compute ranks reload first
  std::optional<TransferFunction> tf;  // as loaded (the master resolves it over the field's range)
  std::optional<int> level;
  std::optional<int> repetitions;  // this frame's repetitions (0 only when accumulating)
  int first_repetition = 0;        // the index of the first one (progressive refinement)
  bool accumulate = false;         // add to the previous frame's image (same view and level)
  std::string poster_path;         // empty: no poster
  std::string tiles_dir;           // empty: no tile PNGs
  double preview_scale = 0;        // display ranks send the master scaled copies of their tiles
  // Track the noise for the error estimate (a fresh frame; nullopt: when the frame has R >= 2).
  std::optional<bool> track_noise;
};

// What the master knows about a frame once it is done.
struct FrameReport {
  uint64_t frame_id = 0;
  Camera camera;
  std::string field;
  int level = 1, first_repetition = 0, repetitions = 1;
  double dt = 0;
  glm::dvec3 background{0, 0, 0};
  uint64_t particles = 0;
  // The reference-free RMSE estimate of the image, 8-bit units (NaN: fewer than two repetitions or no
  // noise tracking): sqrt of the display ranks' summed squared standard errors over their samples.
  double error_estimate = 0;
  // Over the compute ranks: the hard-core clamp (eq. 7) and the smallest L that lifts it (0: none).
  uint64_t cells_clamped = 0;
  double expected_particles = 0, expected_particles_clamped = 0;
  uint32_t level_unclamped = 0;
  double seconds = 0;                  // from sending the frame spec to the last statistics
  double poster_seconds = 0;           // writing the poster
  std::string poster_path, tiles_dir;  // what the frame wrote (empty: nothing)
  std::vector<FrameStats> stats;       // every rank's, in rank order
  std::optional<Image> preview;        // the whole canvas scaled, when the request asked for it
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // True once the run is over (the master then sends the quit).
  virtual bool done() const = 0;
  // The request for frame `frame_id` (0, 1, ...), or nullopt when there is nothing to render yet: a
  // live source waits a little for commands here and returns, and the master asks again.
  virtual std::optional<FrameRequest> next(uint64_t frame_id) = 0;
  // Called after every frame (its poster written).
  virtual void finished(const FrameReport&) {}
  // Keys pressed in tile windows (the master collects them between frames).
  virtual void keys(const std::vector<UiKey>&) {}
  // Long work of the master in progress: "loading" (compute ranks done), "poster" (rows written).
  virtual void progress(const std::string& /*what*/, uint64_t /*done*/, uint64_t /*total*/) {}
  // How many frames the source will give, if it knows (a progress bar for recordings and orbits).
  virtual std::optional<uint64_t> frameCount() const { return std::nullopt; }
};

// N frames; frame k's azimuth is the base framing's plus k * degrees / N (elevation and zoom
// unchanged). The poster path and tiles directory take the frame number (framePath).
class OrbitFrames final : public FrameSource {
 public:
  OrbitFrames(const Framing& base, int frames, double degrees, std::string poster_pattern,
              std::string tiles_pattern);
  bool done() const override { return next_ >= uint64_t(frames_); }
  std::optional<uint64_t> frameCount() const override { return uint64_t(frames_); }
  std::optional<FrameRequest> next(uint64_t frame_id) override;

 private:
  uint64_t next_ = 0;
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
