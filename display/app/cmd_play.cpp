// `tessera play`: a camera path (docs/PRESENTATIONS.md) played frame-locked on the wall, optionally
// recorded to numbered posters (and tiles) for a movie.
#include <cmath>
#include <filesystem>

#include "common/base/error.h"
#include "common/model/camera_path.h"
#include "display/app/args.h"
#include "display/app/cache_options.h"
#include "display/app/commands.h"
#include "display/app/scene_options.h"
#include "display/app/wall_render.h"
#include "display/live/path_frames.h"

namespace tessera::cli {

int runPlay(int argc, char** argv) {
  Args args(
      "play", "tessera play --wall FILE --data PATH --path PATH.json [--fps F] [--record DIR]",
      "Plays a camera path (keyframes with times; docs/PRESENTATIONS.md) on the wall, every frame presented\n"
      "on all tiles together, at the path's frame rate or --fps (0: as fast as possible); --record writes\n"
      "every frame's poster as DIR/00000.png, ... for a movie.");
  addSceneOptions(args, true);
  args.option("threads", "N", "worker threads per compute rank (0: one per core)", "0")
      .option("path", "FILE", "the camera path (JSON)")
      .option("fps", "F", "frames per second of path time (default: the path's; 0: as fast as possible)")
      .option("record", "DIR", "write every frame's poster as DIR/00000.png, DIR/00001.png, ...")
      .flag("record-tiles", "with --record: also every tile, as DIR/tiles/00000/tile_000.png, ...")
      .option("laps", "N", "laps of a looping path (0: until quit)", "1")
      .flag("quiet", "print nothing but errors");
  addCacheOption(args);
  addWallOptions(args);
  if (!args.parse(argc, argv, 2)) return 0;
  if (!args.has("wall")) throw InputError("play: option '--wall' is required: give a wall configuration");
  if (!args.has("path")) throw InputError("play: option '--path' is required: give a camera path file");
  for (const char* camera : {"camera", "azimuth", "elevation", "zoom", "ortho", "poster", "tiles-dir"})
    if (args.has(camera))
      throw InputError(
          std::string("play: option '--") + camera + "' does not apply: the path is the camera" +
          (std::string(camera) == "poster" || std::string(camera) == "tiles-dir" ? " (use --record)" : ""));

  return runWallJob(args, argc, argv, false, [&](WallJobContext& job) -> std::shared_ptr<FrameSource> {
    CameraPath path = CameraPath::load(args.get("path"));
    checkPathAgainstScene(path, job.spec.scene, args.get("path"));
    double fps = path.options().fps;
    if (args.has("fps")) {
      fps = args.getDouble("fps");
      if (!(fps >= 0 && fps <= kMaxPathFps))
        throw InputError("option '--fps' expects a number in [0, " + std::to_string(int(kMaxPathFps)) +
                         "], found " + args.get("fps"));
    }
    const long long laps = args.getInt("laps");
    if (laps < 0) throw InputError("option '--laps' expects an integer >= 0, found " + args.get("laps"));
    if (laps == 0 && !path.options().loop)
      throw InputError("option '--laps 0' (until quit) needs a looping path (\"loop\": true)");
    if (args.has("record-tiles") && !args.has("record"))
      throw InputError("option '--record-tiles' needs '--record DIR'");
    std::string poster, tiles;
    if (args.has("record")) {
      const std::string dir = args.get("record");
      if (dir.empty() || hasFrameNumber(dir, "record"))
        throw InputError("option '--record' expects a directory, found '" + dir + "'");
      poster = dir + "/%05d.png";
      if (args.has("record-tiles")) tiles = dir + "/tiles/%05d";
    }
    if (!job.master) return nullptr;
    if (!poster.empty()) std::filesystem::create_directories(args.get("record"));
    return std::make_shared<PathFrames>(std::move(path), fps, int(laps), poster, tiles);
  });
}

}  // namespace tessera::cli
