// Fuzz target for camera path files (tessera play, common/model/camera_path.h): an InputError naming
// the source, or a path whose camera is finite and viewable at every time asked and whose frame times,
// when they are few, come out sorted from the first keyframe to the last.
#include <cmath>
#include <cstdint>
#include <string>

#include "common/model/camera_path.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {
bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz-path.json";
  std::optional<CameraPath> path;
  if (!fuzz::expectInputError(source, [&] {
        path.emplace(CameraPath::fromJson(fuzz::text(data, size), source, fuzz::scratchDir().string()));
      }))
    return 0;
  const double t0 = path->startTime(), t1 = path->endTime();
  for (double t : {t0, t1, 0.5 * (t0 + t1), t0 + 0.37 * (t1 - t0), t0 - 1, t1 + 2.5}) {
    const Camera c = path->cameraAt(t);
    if (!finite(c.eye) || !finite(c.center) || !finite(c.up))
      fuzz::finding("cameraAt(" + std::to_string(t) + ") is not finite");
    Bounds scene;
    scene.extend(glm::dvec3(-1));
    scene.extend(glm::dvec3(1));
    const View view(c, 64, 48, scene);
    if (!finite(view.forward())) fuzz::finding("cameraAt(" + std::to_string(t) + ") gives no finite view");
    path->sceneAt(t);
  }
  if (path->duration() * path->options().fps < 1e5) {
    std::vector<double> times;
    try {
      times = path->frameTimes();
    } catch (const InputError&) {
      return 0;
    }
    for (size_t i = 1; i < times.size(); ++i)
      if (!(times[i - 1] < times[i])) fuzz::finding("frame times not increasing");
    if (!times.empty() && times.front() != t0)
      fuzz::finding("the first frame is not the first keyframe's time");
  }
  return 0;
}
