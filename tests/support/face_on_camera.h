// A camera for tests on the unit square: orthographic, looking down the z axis at (0.5, 0.5, 0) from
// height `eye_z`, y up, the view one unit high (the square fills a square canvas).
#pragma once

#include "common/model/camera.h"

namespace tessera::test {

inline Camera faceOnCamera(double eye_z = 2.0) {
  Camera cam;
  cam.eye = {0.5, 0.5, eye_z};
  cam.center = {0.5, 0.5, 0.0};
  cam.up = {0, 1, 0};
  cam.orthographic = true;
  cam.ortho_height = 1.0;
  return cam;
}

}  // namespace tessera::test
