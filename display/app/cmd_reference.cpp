// `tessera reference`: the ground-truth image, by emission-absorption ray casting through the grid
// with the same scene options (data, TF, camera, dt, background) as `tessera render`.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "common/model/image.h"
#include "compute/reference/reference_raycaster.h"
#include "display/app/args.h"
#include "display/app/commands.h"
#include "display/app/scene_setup.h"

namespace tessera::cli {

int runReference(int argc, char** argv) {
  Args args(
      "reference",
      "tessera reference --data PATH [--field NAME] [--tf TF] [--size WxH] [--step LENGTH] [--supersample N] "
      "--out FILE",
      "Renders the reference image: emission-absorption ray casting through the unstructured grid, sampling\n"
      "the interpolated field every --step along each ray, with the TF's alpha defined per length dt (the\n"
      "particle model's convention). Slow and simple: the ground truth for `tessera compare`.");
  addSceneOptions(args);
  args.option("step", "LENGTH", "object-space sampling step (0: a quarter of the median cell edge)", "0")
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

  const auto t0 = std::chrono::steady_clock::now();
  const Scene scene = loadScene(args);
  const auto t1 = std::chrono::steady_clock::now();
  if (options.step == 0) options.step = defaultReferenceStep(scene.parts);
  // A step far below the scene's size would take forever: refuse more than 10^6 samples per ray.
  if (options.step > 0 && scene.bounds.diagonal() / options.step > 1e6)
    throw InputError("option '--step' is too small for this scene: " + args.get("step") +
                     " against a diagonal of " + std::to_string(scene.bounds.diagonal()) +
                     " (more than 10^6 samples per ray)");

  const View view(scene.camera, scene.width, scene.height, scene.bounds);
  const Image image = renderReference(scene.parts, scene.tf, view, scene.background, scene.dt, options);
  const auto t2 = std::chrono::steady_clock::now();
  writePng(args.get("out"), image);

  if (!args.has("quiet")) {
    size_t cells = 0;
    for (const auto& p : scene.parts) cells += p.cellCount();
    std::printf("wrote %s (%dx%d, %zu cells, step %g, dt %g, supersample %d)\n", args.get("out").c_str(),
                scene.width, scene.height, cells, options.step, scene.dt, options.supersample);
    std::printf("time: load %.3f s, ray casting %.3f s\n", std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
  }
  return 0;
}

}  // namespace tessera::cli
