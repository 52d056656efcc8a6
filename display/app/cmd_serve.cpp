// `tessera serve`: the live wall (docs/CONTROL.md). Loads the data once, opens every tile's window
// and, on the master, a control window, then renders frame after frame as the command channel, the
// control window and the tile windows' keys say, refining the view progressively when it rests.
#include <cstdio>

#include "common/base/error.h"
#include "display/app/args.h"
#include "display/app/cache_options.h"
#include "display/app/commands.h"
#include "display/app/scene_options.h"
#include "display/app/wall_render.h"
#include "display/control/command_server.h"
#include "display/control/control_options.h"
#include "display/live/live_frames.h"
#include "display/presenters/preview.h"
#include "display/presenters/window/control_window.h"
#include "display/presenters/window/window_presenter.h"

namespace tessera::cli {

int runServe(int argc, char** argv) {
  Args args(
      "serve",
      "tessera serve --wall FILE --data PATH [--field NAME] [--tf TF] [--level L] [--repeat R] "
      "[--control HOST:PORT]",
      "Runs the live wall: the data is loaded once; the camera, field, transfer function and quality are\n"
      "driven through the command channel (docs/CONTROL.md), the control window and the tile windows'\n"
      "keys. While the camera moves frames use one repetition (and a lower L if frames would exceed\n"
      "--frame-budget-ms); at rest repetitions accumulate up to R, every step shown on all tiles together.");
  addSceneOptions(args, true);
  args.option("threads", "N", "worker threads per compute rank (0: one per core)", "0")
      .option("control", "HOST:PORT", "the command channel's address (loopback unless --token-file is given)",
              "127.0.0.1:7878")
      .option("token-file", "FILE", "a file holding the token every client must send first ('token VALUE')")
      .option("frame-budget-ms", "MS", "the time a frame while moving, and a refinement step, aims at", "250")
      .option(
          "control-window", "auto|on|off",
          "the master's control window (auto: when a display is present; in one process only without tile "
          "windows)",
          "auto")
      .option("preview-width", "PX", "width of the control window's preview of the canvas", "960")
      .option("snapshots", "PATTERN", "files of the poster key (p)", "tessera-snapshot-%04d.png")
      .flag("quiet", "print nothing but errors");
  addCacheOption(args);
  addWallOptions(args);
  if (!args.parse(argc, argv, 2)) return 0;
  if (!args.has("wall")) throw InputError("serve: option '--wall' is required: give a wall configuration");
  for (const char* render_only : {"poster", "tiles-dir", "frames", "orbit"})
    if (args.declared(render_only) && args.has(render_only))
      throw InputError(std::string("serve: option '--") + render_only + "' belongs to 'tessera render'");

  return runWallJob(args, argc, argv, true, [&](WallJobContext& job) -> std::shared_ptr<FrameSource> {
    const double budget_ms = args.getDouble("frame-budget-ms");
    if (!(budget_ms > 0 && budget_ms < 1e7))
      throw InputError("option '--frame-budget-ms' expects a positive number, found " +
                       args.get("frame-budget-ms"));
    const long long preview_width = args.getInt("preview-width");
    if (preview_width < 64 || preview_width > 8192)
      throw InputError("option '--preview-width' expects an integer in [64, 8192], found " +
                       args.get("preview-width"));
    const std::string window_mode = args.get("control-window");
    if (window_mode != "auto" && window_mode != "on" && window_mode != "off")
      throw InputError("option '--control-window' must be auto, on or off, found '" + window_mode + "'");
    // SDL windows belong to one thread: in one process the control window and tile windows exclude
    // each other.
    bool window = window_mode == "on" || (window_mode == "auto" && displayAvailable());
    if (window && job.one_process && job.tile_windows) {
      if (window_mode == "on")
        throw InputError(
            "'--control-window on' in one process needs '--windows off' (run under mpirun for both)");
      window = false;
    }
    const control::ControlEndpoint endpoint = control::parseControlEndpoint(args.get("control"));
    const std::optional<std::string> token =
        args.has("token-file") ? std::optional(control::readTokenFile(args.get("token-file"))) : std::nullopt;
    hasFrameNumber(args.get("snapshots"), "snapshots");
    if (!job.master) return nullptr;

    const wall::WallConfig& wall = job.spec.wall;
    LiveOptions options;
    options.frame_budget_s = budget_ms * 1e-3;
    options.snapshot_pattern = args.get("snapshots");
    options.canvas_width = wall.canvas_width;
    options.canvas_height = wall.canvas_height;
    LiveFrames::SurfaceFactory surface;
    if (window) {
      options.preview_scale = std::min(1.0, double(preview_width) / wall.canvas_width);
      const int w = previewSide(wall.canvas_width, options.preview_scale),
                h = previewSide(wall.canvas_height, options.preview_scale);
      surface = [w, h, name = wall.name]() -> std::unique_ptr<ControlSurface> {
        return std::make_unique<ControlWindow>(w, h, "tessera control" + (name.empty() ? "" : " - " + name));
      };
    }
    auto server = std::make_unique<control::CommandServer>(endpoint.host, endpoint.port, token);
    if (!args.has("quiet"))
      std::printf("tessera serve: commands on %s (docs/CONTROL.md)\n", server->address().c_str()),
          std::fflush(stdout);
    return std::make_shared<LiveFrames>(job.spec.scene, options, std::move(server), std::move(surface));
  });
}

}  // namespace tessera::cli
