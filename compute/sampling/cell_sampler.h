// Uniform random points in a cell's parametric domain, one strategy per cell type.
//
// Tetrahedra are sampled by barycentric coordinates (uniform in space, since the map is affine).
// The other types draw uniformly in their parametric domain; the particle generator then accepts with
// probability |det J| / J_max so that the accepted points are uniform in physical space.
#pragma once

#include <glm/vec3.hpp>

#include "common/base/counter_rng.h"
#include "common/model/mesh.h"

namespace tessera {

// Uses 3 uniforms from `rng`.
glm::dvec3 sampleParametric(CellType type, CellRandom& rng);

// Whether the map from the parametric domain to space has a constant Jacobian (no rejection needed).
inline bool hasConstantJacobian(CellType type) {
  return type == CellType::Tetra;
}

}  // namespace tessera
