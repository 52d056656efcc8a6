// Transfer functions for tests.
#pragma once

#include <cmath>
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

// The exact optical depth -ln(1 - alpha(s)) of a piecewise-linear opacity (steps allowed:
// right-continuous), the references' tau.
inline double exactTau(const std::vector<TfOpacityPoint>& pts, double s) {
  if (s < pts.front().s) return -std::log1p(-pts.front().alpha);
  for (size_t i = 1; i < pts.size(); ++i)
    if (s < pts[i].s) {
      const double t = (s - pts[i - 1].s) / (pts[i].s - pts[i - 1].s);
      return -std::log1p(-(pts[i - 1].alpha + t * (pts[i].alpha - pts[i - 1].alpha)));
    }
  return -std::log1p(-pts.back().alpha);
}

}  // namespace tessera::test
