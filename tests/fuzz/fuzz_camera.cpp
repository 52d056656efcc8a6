// Fuzz target for camera files (--camera): an InputError naming the file, or a camera whose view
// projects the scene to finite pixel coordinates.
#include <cmath>
#include <cstdint>
#include <string>

#include "common/model/camera.h"
#include "fuzz_support.h"

using namespace tessera;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::writeInput(data, size, "camera.json");
  Camera camera;
  if (!fuzz::expectInputError(path, [&] { camera = Camera::load(path); })) return 0;
  Bounds scene;
  scene.extend(glm::dvec3(-1, -1, -1));
  scene.extend(glm::dvec3(1, 1, 1));
  const View view(camera, 64, 48, scene);
  const glm::dvec3 f = view.forward();
  if (!std::isfinite(f.x) || !std::isfinite(f.y) || !std::isfinite(f.z))
    fuzz::finding("the view direction is not finite");
  glm::dvec3 origin, dir;
  view.ray(32, 24, origin, dir);
  if (!std::isfinite(dir.x + dir.y + dir.z)) fuzz::finding("the central ray's direction is not finite");
  double px, py, depth;
  if (view.project(camera.center, px, py, depth) && !(std::isfinite(px) && std::isfinite(py)))
    fuzz::finding("the camera's centre projects to non-finite pixel coordinates");
  return 0;
}
