// `tessera render`: particle-based volume rendering of a dataset to PNGs, in one process, or through the
// distributed wall pipeline with --wall (wall_render.cpp).
#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "common/model/image.h"
#include "common/scene/scene.h"
#include "display/app/args.h"
#include "display/app/cache_options.h"
#include "display/app/commands.h"
#include "display/app/frame_options.h"
#include "display/app/scene_options.h"
#include "display/app/wall_render.h"
#include "display/clamp_warning.h"
#include "display/frame_source.h"
#include "display/local_renderer.h"

namespace tessera::cli {

namespace {

void printSummary(const std::string& path, int w, int h, const Scene& scene, const PbvrResult& r,
                  double load_s) {
  const GenerationStats& s = r.stats;
  std::printf("wrote %s (%dx%d, L=%d, R=%d)\n", path.c_str(), w, h, scene.level, scene.repetitions);
  if (r.partitions_culled)
    std::printf("partitions outside the view, left out whole: %llu\n",
                (unsigned long long)r.partitions_culled);
  std::printf("cells %llu: empty %llu, culled %llu, invalid %llu, non-finite %llu\n",
              (unsigned long long)s.cells, (unsigned long long)s.cells_empty,
              (unsigned long long)s.cells_culled, (unsigned long long)s.cells_invalid,
              (unsigned long long)s.cells_nonfinite);
  if (s.cells_split || s.cells_exact || s.cells_clamped || s.cells_extreme)
    std::printf("cells split near the eye %llu, sampled exactly %llu, clamped %llu, extreme %llu\n",
                (unsigned long long)s.cells_split, (unsigned long long)s.cells_exact,
                (unsigned long long)s.cells_clamped, (unsigned long long)s.cells_extreme);
  if (s.cells_full_count || s.cells_bounded)
    std::printf("cells counted in full %llu, settled as empty by their bound %llu\n",
                (unsigned long long)s.cells_full_count, (unsigned long long)s.cells_bounded);
  std::printf("particles %llu (expected per repetition %.0f), given up %llu\n",
              (unsigned long long)s.particles, s.expected_particles,
              (unsigned long long)s.particles_given_up);
  std::printf("time: load %.3f s, generate+project %.3f s (%.1f M particles/s), resolve %.3f s\n", load_s,
              r.seconds_generate_project,
              double(s.particles) / std::max(1e-9, r.seconds_generate_project) * 1e-6, r.seconds_resolve);
  const std::string clamp = clampWarning(s.cells_clamped, s.expected_particles_clamped, s.expected_particles,
                                         scene.level, s.level_unclamped);
  if (!clamp.empty()) std::fprintf(stderr, "tessera: %s\n", clamp.c_str());
  if (std::isnan(r.error_estimate))
    std::printf("error estimate: needs R >= 2\n");
  else
    std::printf("error estimate: RMSE %.3f (8-bit units, from the repetitions' spread; bias not included)\n",
                r.error_estimate);
}

}  // namespace

int runRender(int argc, char** argv) {
  Args args(
      "render",
      "tessera render --data PATH [--field NAME] [--tf TF] [--size WxH] [--level L] [--repeat R] --out FILE\n"
      "       tessera render --wall FILE --data PATH ... [--poster FILE] [--tiles-dir DIR] [--stats FILE]",
      "Renders the dataset with particle-based volume rendering (PBVR): each cell emits opaque particles "
      "whose\n"
      "density follows the transfer function; L x L sub-pixels per pixel and R repetitions are averaged.\n"
      "With --wall the distributed pipeline renders the wall's canvas (under mpirun, or as threads of one "
      "process).");
  addSceneOptions(args, true);
  args.option("size", "WxH", "image size in pixels (without --wall)", "512x512")
      .option("out", "FILE",
              "output PNG (without --wall); with --frames N > 1 a pattern such as out/f%04d.png", "out.png")
      .option("threads", "N", "worker threads per process or compute rank (0: one per core)", "0")
      .flag("quiet", "print nothing but errors");
  addCacheOption(args);
  addFrameOptions(args);
  addWallOptions(args);
  if (!args.parse(argc, argv, 2)) return 0;
  if (args.has("wall")) return runWallRender(args, argc, argv);
  for (const char* wall_only :
       {"poster", "tiles-dir", "stats", "map", "balance", "ranks", "windows", "hold", "timeout"})
    if (args.has(wall_only))
      throw InputError(std::string("option '--") + wall_only + "' needs '--wall' (a wall configuration)");

  const SceneRequest request = validateScene(sceneOptions(args));
  const FrameOptions frames = frameOptions(args, request);
  const std::string out = outputPattern(args, "out", frames.frames, false);
  const long long threads = args.getInt("threads");
  if (threads < 0)
    throw InputError("option '--threads' expects an integer >= 0, found " + args.get("threads"));
  const auto [w, h] = args.getSize("size");
  // Summaries kept from frame to frame (a single frame has nothing to reuse them for).
  const size_t cache_bytes = cacheBytes(args);
  CellCache cell_cache(frames.frames > 1 ? cache_bytes : 0);

  const auto t0 = Clock::now();
  const std::vector<Partition> parts = loadPartitions(request);
  const DataExtent extent = extentOf(parts);
  const double load_s = secondsSince(t0);
  for (int k = 0; k < frames.frames; ++k) {
    Framing framing = request.framing;
    framing.azimuth_deg = orbitAzimuth(framing.azimuth_deg, k, frames.frames, frames.orbit_deg);
    const Scene scene = resolveScene(request, extent, w, h, glm::dvec3(0), framing);
    const View view(scene.camera, w, h, extent.bounds);
    PbvrOptions opt;
    opt.level = scene.level;
    opt.repetitions = scene.repetitions;
    opt.seed = scene.seed;
    opt.dt = scene.dt;
    opt.threads = int(threads);
    opt.count = scene.count;
    const PbvrResult r = renderPbvr(parts, scene.tf, view, scene.background, opt, &cell_cache);
    const std::string path = framePath(out, uint64_t(k));
    writePng(path, r.image);
    if (!args.has("quiet")) printSummary(path, w, h, scene, r, k == 0 ? load_s : 0.0);
  }
  return 0;
}

}  // namespace tessera::cli
