// The reference N of a hexahedron for the count's tests and benchmarks: the midpoint rule over m^3
// parametric sub-cubes of rho(x, tau(s)) |det J|, with the table's tau (what the count integrates) and
// the density of `density` at each point (its cap included). Its error is O(1/m^2) where tau is
// continuous, O(1/m) at a face of tau's log singularity (alpha = 1).
#pragma once

#include <cmath>
#include <span>

#include <glm/glm.hpp>

#include "common/model/camera.h"
#include "compute/model/adaptive_count.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/optical_depth_table.h"

namespace tessera::test {

// The perspective view of the random-cell tests and benchmarks: the eye 2 above the unit square's
// centre, looking down, 1000 x 1000 pixels.
inline View perspectiveView() {
  Camera cam;
  cam.eye = {0.5, 0.5, 2.0};
  cam.center = {0.5, 0.5, 0.0};
  cam.up = {0, 1, 0};
  Bounds scene;
  scene.extend(glm::dvec3(0, 0, -1));
  scene.extend(glm::dvec3(1, 1, 1));
  return View(cam, 1000, 1000, scene);
}

inline double midpointCount(std::span<const glm::dvec3> x, std::span<const double> s,
                            const OpticalDepthTable& tau, const CountDensity& density, int m) {
  double sum = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m);
        const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, p)));
        const PointDensity d = density.at(geom::toPhysical(CellType::Hexahedron, x, p));
        sum += d(tau(geom::interpolate(CellType::Hexahedron, s, p))) * j;
      }
  return sum / (double(m) * m * m);
}

}  // namespace tessera::test
