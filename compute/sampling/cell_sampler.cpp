#include "compute/sampling/cell_sampler.h"

#include <utility>

namespace tessera {

namespace {

// Uniform in the reference tetrahedron u, v, w >= 0, u + v + w <= 1: sort three uniforms and take
// the gaps (the spacings of uniform order statistics are uniform on the simplex).
glm::dvec3 sampleTetra(CellRandom& rng) {
  double a = rng.uniform(), b = rng.uniform(), c = rng.uniform();
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return {a, b - a, c - b};
}

// Uniform in the triangle u, v >= 0, u + v <= 1 (fold the unit square), times w uniform in [0, 1].
glm::dvec3 sampleWedge(CellRandom& rng) {
  double u = rng.uniform(), v = rng.uniform();
  const double w = rng.uniform();
  if (u + v > 1.0) {
    u = 1.0 - u;
    v = 1.0 - v;
  }
  return {u, v, w};
}

glm::dvec3 sampleCube(CellRandom& rng) {
  const double u = rng.uniform(), v = rng.uniform(), w = rng.uniform();
  return {u, v, w};
}

}  // namespace

glm::dvec3 sampleParametric(CellType type, CellRandom& rng) {
  switch (type) {
    case CellType::Tetra:
      return sampleTetra(rng);
    case CellType::Wedge:
      return sampleWedge(rng);
    case CellType::Hexahedron:
    case CellType::Pyramid:
      return sampleCube(rng);
  }
  return sampleCube(rng);
}

}  // namespace tessera
