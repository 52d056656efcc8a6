// The live service's frames (`tessera serve`, issue 9): the master's frame source driven by the command
// channel, the control window and the tile windows' keys.
//
// Progressive refinement: a new view (camera, field, TF or L changed) is first rendered with one
// repetition, at a lower L while frames take longer than the frame budget (so the wall stays
// responsive while the camera moves); when the view rests, frames add repetitions to the image already
// shown (FrameRequest::accumulate) until the requested R is reached, each step about one frame budget
// long and presented frame-locked. A change interrupts a refinement between steps, and a step is one
// whole frame, so no tile ever shows a mix of two views. Because repetition r of a view always uses the
// same random numbers, the refined image equals, bit for bit, one frame of all R repetitions.
//
// Commands are handled in order: a `snapshot` waits until the view has reached its R (and is written
// by a frame that only writes the poster) before the next command is looked at, so a script's camera
// changes and snapshots pair up as written.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/scene/scene.h"
#include "display/control/command_server.h"
#include "display/frame_source.h"
#include "display/live/camera_control.h"
#include "display/live/control_surface.h"
#include "display/live/path_frames.h"

namespace tessera {

struct LiveOptions {
  double frame_budget_s = 0.25;  // moving frames and refinement steps aim at this duration
  double preview_scale = 0;      // > 0: display ranks send previews for the control surface
  std::string snapshot_pattern = "tessera-snapshot-%04d.png";  // the poster key's files
  int canvas_width = 1, canvas_height = 1;                     // for the pointer's pan
};

class LiveFrames final : public FrameSource {
 public:
  using SurfaceFactory = std::function<std::unique_ptr<ControlSurface>()>;
  // `server` may be null (no command channel); `make_surface` (may be null: no control window) is
  // called on the master's thread at the first frame, since a window belongs to the thread that opens it.
  LiveFrames(const SceneRequest& scene, const LiveOptions& options,
             std::unique_ptr<control::CommandServer> server, SurfaceFactory make_surface);
  ~LiveFrames() override;

  bool done() const override { return quit_; }
  std::optional<FrameRequest> next(uint64_t frame_id) override;
  void finished(const FrameReport& report) override;
  void keys(const std::vector<UiKey>& keys) override;
  void progress(const std::string& what, uint64_t done, uint64_t total) override;

  // For tests and the HUD: what the wall shows now.
  struct Shown {
    uint64_t view = UINT64_MAX;  // the view version of the image on the wall
    int level = 0;
    int repetitions = 0;  // accumulated so far
    uint64_t frame_id = 0;
    double seconds = 0;
    uint64_t particles = 0;
    double error_estimate = NAN;
    Camera camera;
  };
  const Shown& shown() const { return shown_; }

 private:
  struct Snapshot {
    std::string path;
    std::optional<control::ReplyTo> reply_to;  // none for the poster key
  };

  // Input: commands in order until one has to wait; keys; the pointer.
  void pollInput(double wait_s);
  bool handle(const control::Incoming& in);  // false: it waits (a snapshot not yet possible)
  void apply(UiKey key);
  std::string setField(const std::string& name);  // empty on success, else the error
  std::string setTransferFunction(const std::string& name_or_file);
  std::string setQuality(int level, int repetitions);
  std::string statsLine() const;
  std::vector<std::string> hud() const;
  void reply(const std::optional<control::ReplyTo>& to, const std::string& line);
  uint64_t viewVersion() const { return camera_.version() + (scene_version_ << 32); }

  SceneRequest scene_;  // field, TF, L and R as the user set them last
  LiveOptions options_;
  std::unique_ptr<control::CommandServer> server_;
  SurfaceFactory make_surface_;
  std::unique_ptr<ControlSurface> surface_;
  CameraControl camera_;
  uint64_t scene_version_ = 0;  // field, TF or L changed
  std::vector<std::string> fields_, tf_names_;
  size_t tf_index_ = 0;

  std::optional<PathPlayer> player_;  // a camera path being played (`play PATH`)
  std::deque<control::Incoming> pending_;
  std::deque<Snapshot> snapshots_;
  bool quit_ = false;
  std::optional<control::ReplyTo> quit_reply_;

  // The frame in flight (between next() and finished()).
  bool waiting_frame_ = false;
  uint64_t frame_view_ = 0;
  std::optional<Snapshot> frame_snapshot_;

  Shown shown_;
  int moving_level_;            // L of new views while frames are slow
  double seconds_per_rep_ = 0;  // of the last frame at the requested L
  Image preview_;
};

}  // namespace tessera
