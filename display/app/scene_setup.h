// Scene setup shared by `tessera render` and `tessera reference`: the same options load the same
// data, transfer function, camera, dt and background, so the two images are directly comparable.
#pragma once

#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/camera.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"
#include "display/app/args.h"

namespace tessera::cli {

// Declares --data (repeatable), --field, --tf, --size, --camera, --azimuth, --elevation, --zoom,
// --ortho, --dt, --background and --out.
void addSceneOptions(Args& args);

struct Scene {
  std::vector<Partition> parts;
  TransferFunction tf;  // resolved onto [smin, smax]
  Camera camera;
  Bounds bounds;  // of all partitions
  double dt = 0;  // object-space reference length of the TF's alpha
  glm::dvec3 background{0, 0, 0};
  int width = 0, height = 0;
  double smin = 0, smax = 0;  // range of the loaded field over all partitions (NaN/Inf ignored)
};

// Loads everything the options describe. Precedence: dt from --dt, else the TF's dt, else the
// scene's bounding-box diagonal / 100; background from --background, else the TF's, else black.
// Throws InputError for bad options and bad data (naming the option, or the file and place).
Scene loadScene(const Args& args);

// "--background r,g,b" if given (components in [0, 1]); throws InputError for a malformed value.
std::optional<glm::dvec3> backgroundOption(const Args& args);

}  // namespace tessera::cli
