// `tessera render`: particle-based volume rendering of a dataset to a PNG, all roles in one process.
#include <chrono>
#include <cstdio>

#include "common/base/error.h"
#include "common/model/image.h"
#include "display/app/args.h"
#include "display/app/commands.h"
#include "display/app/scene_setup.h"
#include "display/app/wall_render.h"
#include "display/local_renderer.h"
#include "display/compositing/pixel_accumulator.h"

namespace tessera::cli {

int runRender(int argc, char** argv) {
  Args args(
      "render",
      "tessera render --data PATH [--field NAME] [--tf TF] [--size WxH] [--level L] [--repeat R] --out FILE",
      "Renders the dataset with particle-based volume rendering (PBVR): each cell emits opaque particles "
      "whose\n"
      "density follows the transfer function; L x L sub-pixels per pixel and R repetitions are averaged.");
  addSceneOptions(args);
  args.option("level", "L", "sub-pixel level: L x L sub-pixels per pixel, particle radius l/(2L)", "1")
      .option("repeat", "R", "repetitions (independent particle sets averaged)", "1")
      .option("seed", "N", "random seed (the same seed gives the same image, bit for bit)", "1")
      .option("threads", "N", "worker threads (0: one per core)", "0")
      .flag("quiet", "print nothing but errors");
  addWallOptions(args);
  if (!args.parse(argc, argv, 2)) return 0;
  const long long level = args.getInt("level"), repeat = args.getInt("repeat"),
                  threads = args.getInt("threads");
  if (level < 1 || level > 64)
    throw InputError("option '--level' expects an integer in [1, 64], found " + args.get("level"));
  if (repeat < 1 || repeat > 1000000)
    throw InputError("option '--repeat' expects an integer in [1, 1000000], found " + args.get("repeat"));
  if (threads < 0)
    throw InputError("option '--threads' expects an integer >= 0, found " + args.get("threads"));
  if (uint64_t(level * level) * uint64_t(repeat) > PixelAccumulator::kMaxSamplesPerPixel)
    throw InputError("--level " + args.get("level") + " with --repeat " + args.get("repeat") + " averages " +
                     std::to_string(level * level * repeat) + " samples per pixel; at most " +
                     std::to_string(PixelAccumulator::kMaxSamplesPerPixel) + " are supported");
  if (args.has("wall")) return runWallRender(args, argc, argv);
  for (const char* wall_only : {"poster", "tiles-dir", "stats", "map"})
    if (args.has(wall_only))
      throw InputError(std::string("option '--") + wall_only + "' needs '--wall' (a wall configuration)");

  const auto t0 = std::chrono::steady_clock::now();
  Scene scene = loadScene(args);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const View view(scene.camera, scene.width, scene.height, scene.bounds);
  PbvrOptions opt;
  opt.level = int(level);
  opt.repetitions = int(repeat);
  opt.seed = uint64_t(args.getInt("seed"));
  opt.dt = scene.dt;
  opt.threads = int(threads);
  const PbvrResult r = renderPbvr(scene.parts, scene.tf, view, scene.background, opt);
  writePng(args.get("out"), r.image);
  if (!args.has("quiet")) {
    const auto& s = r.stats;
    std::printf("wrote %s (%dx%d, L=%d, R=%d)\n", args.get("out").c_str(), scene.width, scene.height,
                opt.level, opt.repetitions);
    std::printf("cells %llu: empty %llu, culled %llu, invalid %llu, non-finite %llu\n",
                (unsigned long long)s.cells, (unsigned long long)s.cells_empty,
                (unsigned long long)s.cells_culled, (unsigned long long)s.cells_invalid,
                (unsigned long long)s.cells_nonfinite);
    std::printf("particles %llu (expected per repetition %.0f), given up %llu\n",
                (unsigned long long)s.particles, s.expected_particles,
                (unsigned long long)s.particles_given_up);
    std::printf("time: load %.3f s, generate+project %.3f s (%.1f M particles/s), resolve %.3f s\n", load_s,
                r.seconds_generate_project, s.particles / std::max(1e-9, r.seconds_generate_project) * 1e-6,
                r.seconds_resolve);
  }
  return 0;
}

}  // namespace tessera::cli
