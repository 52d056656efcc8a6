// `tessera reference`: the ground-truth image, by emission-absorption ray casting through the grid
// with the same scene options (data, TF, camera, dt, background) as `tessera render`.
#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "common/model/image.h"
#include "common/scene/scene.h"
#include "compute/reference/reference_raycaster.h"
#include "display/app/args.h"
#include "display/app/commands.h"
#include "display/app/scene_options.h"

namespace tessera::cli {

int runReference(int argc, char** argv) {
  Args args(
      "reference",
      "tessera reference --data PATH [--field NAME] [--tf TF] [--size WxH] [--step LENGTH] [--supersample N] "
      "--out FILE",
      "Renders the reference image: emission-absorption ray casting through the unstructured grid, sampling\n"
      "the interpolated field every --step along each ray, with the TF's alpha defined per length dt (the\n"
      "particle model's convention). Slow and simple: the ground truth for `tessera compare`.");
  addSceneOptions(args, false);
  args.option("size", "WxH", "image size in pixels", "512x512")
      .option("out", "FILE", "output PNG", "out.png")
      .option("step", "LENGTH", "object-space sampling step (0: a quarter of the median cell edge)", "0")
      .option("supersample", "N", "N x N rays per pixel, averaged", "1")
      .option("threads", "N", "worker threads (0: one per core)", "0")
      .flag("quiet", "print nothing but errors");
  if (!args.parse(argc, argv, 2)) return 0;

  ReferenceOptions options;
  options.step = args.getDouble("step");
  if (!(options.step >= 0) || !std::isfinite(options.step))
    throw InputError("option '--step' expects a length >= 0 (0: automatic), found '" + args.get("step") +
                     "'");
  const long long supersample = args.getInt("supersample"), threads = args.getInt("threads");
  if (supersample < 1 || supersample > 64)
    throw InputError("option '--supersample' expects an integer in [1, 64], found '" +
                     args.get("supersample") + "'");
  if (threads < 0)
    throw InputError("option '--threads' expects an integer >= 0, found '" + args.get("threads") + "'");
  options.supersample = int(supersample);
  options.threads = int(threads);

  const SceneRequest request = validateScene(sceneOptions(args));
  const auto [w, h] = args.getSize("size");
  const auto t0 = Clock::now();
  const std::vector<Partition> parts = loadPartitions(request);
  const DataExtent extent = extentOf(parts);
  const Scene scene = resolveScene(request, extent, w, h);
  const double load_s = secondsSince(t0);
  if (options.step == 0) options.step = defaultReferenceStep(parts);
  // A step far below the scene's size would take forever: refuse more than 10^6 samples per ray.
  if (options.step > 0 && extent.bounds.diagonal() / options.step > 1e6)
    throw InputError("option '--step' is too small for this scene: " + args.get("step") +
                     " against a diagonal of " + std::to_string(extent.bounds.diagonal()) +
                     " (more than 10^6 samples per ray)");

  const auto t1 = Clock::now();
  const View view(scene.camera, w, h, extent.bounds);
  const Image image = renderReference(parts, scene.tf, view, scene.background, scene.dt, options);
  const double cast_s = secondsSince(t1);
  writePng(args.get("out"), image);

  if (!args.has("quiet")) {
    size_t cells = 0;
    for (const auto& p : parts) cells += p.cellCount();
    std::printf("wrote %s (%dx%d, %zu cells, step %g, dt %g, supersample %d)\n", args.get("out").c_str(), w,
                h, cells, options.step, scene.dt, options.supersample);
    std::printf("time: load %.3f s, ray casting %.3f s\n", load_s, cast_s);
  }
  return 0;
}

}  // namespace tessera::cli
