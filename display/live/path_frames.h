// Playing a camera path (docs/PRESENTATIONS.md): the frames of `tessera play`, and of the live
// service's `play PATH` command. Frame k shows path time t0 + k / fps (the path's own frame times) and
// is handed to the master no earlier than k / fps seconds after the first (with fps = 0: as fast as
// possible). No frame is dropped: a slow frame is shown late and the next ones follow it. Every frame
// renders its whole R at its L (the path's, else the command line's): a path frame is final.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/base/timing.h"
#include "common/model/camera_path.h"
#include "common/scene/scene.h"
#include "display/frame_source.h"

namespace tessera {

class PathPlayer {
 public:
  // `fps` 0: as fast as possible, at the path's own frame rate. `laps` of a looping path (0: forever).
  PathPlayer(CameraPath path, double fps, int laps);

  bool done() const;
  // Frame k's request: its camera and the path's scene changes (field, TF loaded from its name, L, R).
  // Waits until the frame is due when playing at a frame rate.
  FrameRequest next();
  double time() const;  // path time of the last frame handed out
  std::optional<uint64_t> frameCount() const;  // none for endless laps

 private:
  CameraPath path_;
  std::optional<std::pair<std::string, TransferFunction>> tf_;  // the last one loaded, by name
  double fps_;
  int laps_;
  std::vector<double> times_;
  size_t index_ = 0;
  int lap_ = 0;
  uint64_t frames_ = 0;
  Clock::time_point start_;
  double last_t_ = 0;
};

// Checks what a path needs of the data and the command line before the first frame: every field it
// names exists in the first file, and L^2 R stays within the limit wherever the path sets only one of
// them. Throws InputError naming the path file and the keyframe.
void checkPathAgainstScene(const CameraPath& path, const SceneRequest& scene, const std::string& path_file);

// `tessera play`: the path once (or its laps); every frame's poster (and tiles) recorded if asked.
class PathFrames final : public FrameSource {
 public:
  PathFrames(CameraPath path, double fps, int laps, std::string poster_pattern, std::string tiles_pattern);
  bool done() const override { return player_.done() || quit_; }
  std::optional<uint64_t> frameCount() const override { return player_.frameCount(); }
  std::optional<FrameRequest> next(uint64_t frame_id) override;
  void keys(const std::vector<UiKey>& keys) override;

 private:
  PathPlayer player_;
  std::string poster_pattern_, tiles_pattern_;
  bool quit_ = false;
};

}  // namespace tessera
