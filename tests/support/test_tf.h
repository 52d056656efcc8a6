// Transfer functions for tests.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "common/model/transfer_function.h"

namespace tessera::test {

// A transfer function in data units: constant colour, opacity points given.
inline TransferFunction makeTf(std::vector<TfOpacityPoint> opacity, glm::dvec3 rgb = {1, 1, 1}) {
  TransferFunction tf;
  tf.name = "test";
  tf.relative = false;
  tf.color = {{0.0, rgb}, {1.0, rgb}};
  tf.opacity = std::move(opacity);
  return tf;
}

}  // namespace tessera::test
