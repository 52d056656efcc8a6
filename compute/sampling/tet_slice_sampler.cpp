// Uniform points on a level slice of a tetrahedron (see tet_slice_sampler.h).
#include "compute/sampling/tet_slice_sampler.h"

#include <glm/geometric.hpp>

namespace tessera {

namespace {

// Uniform in the triangle (a, b, c): fold the unit square onto it.
glm::dvec3 pointInTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double u,
                           double v) {
  if (u + v > 1.0) {
    u = 1.0 - u;
    v = 1.0 - v;
  }
  return a + u * (b - a) + v * (c - a);
}

}  // namespace

glm::dvec3 pointOnSlice(const std::array<glm::dvec3, 4>& x, const std::array<double, 4>& s, double t,
                        CellRandom& rng) {
  // The point where the slice cuts edge (i, j), s[i] < t <= s[j]: a fraction in [0, 1] of the edge.
  auto cut = [&](int i, int j) {
    return x[size_t(i)] +
           (x[size_t(j)] - x[size_t(i)]) * ((t - s[size_t(i)]) / (s[size_t(j)] - s[size_t(i)]));
  };
  const double pick = rng.uniform(), u = rng.uniform(), v = rng.uniform();
  int below = 0;
  for (double si : s) below += si < t;
  switch (below) {
    case 1:  // the triangle cutting the three edges at vertex 0
      return pointInTriangle(cut(0, 1), cut(0, 2), cut(0, 3), u, v);
    case 3: {  // the triangle cutting the three edges at vertex 3
      auto cut_down = [&](int j) {
        return x[3] + (x[size_t(j)] - x[3]) * ((s[3] - t) / (s[3] - s[size_t(j)]));
      };
      return pointInTriangle(cut_down(0), cut_down(1), cut_down(2), u, v);
    }
    case 2: {
      // The quadrilateral through the edges 0-2, 0-3, 1-3, 1-2 (in that order around it), split along
      // its diagonal 02-13 into two triangles chosen by area.
      const glm::dvec3 p02 = cut(0, 2), p03 = cut(0, 3), p13 = cut(1, 3), p12 = cut(1, 2);
      const double a1 = glm::length(glm::cross(p03 - p02, p13 - p02));
      const double a2 = glm::length(glm::cross(p13 - p02, p12 - p02));
      if (pick * (a1 + a2) < a1) return pointInTriangle(p02, p03, p13, u, v);
      return pointInTriangle(p02, p13, p12, u, v);
    }
    default:  // t at an extreme value (probability zero): the extreme vertex
      return below == 0 ? x[0] : x[3];
  }
}

}  // namespace tessera
