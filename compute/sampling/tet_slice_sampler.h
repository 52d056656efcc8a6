// Exact sampling inside a straight tetrahedron with a linear scalar (narrow transfer-function
// features): the level s = t is drawn from the tetrahedron's weighted level distribution
// (tet_integral.h: sampleLevel), then the point uniformly on the slice s = t, which is what the
// density restricted to that level is (the slices are parallel planes and |grad s| is constant).
// No candidate is ever rejected for missing a spike, however narrow.
#pragma once

#include <array>

#include <glm/vec3.hpp>

#include "common/base/counter_rng.h"

namespace tessera {

// A point uniformly distributed on the slice s = t of the tetrahedron with vertices `x` and values
// `s` (ascending, s[0] < t < s[3]): a triangle near one vertex or a quadrilateral between two pairs.
// Uses 3 uniforms.
glm::dvec3 pointOnSlice(const std::array<glm::dvec3, 4>& x, const std::array<double, 4>& s, double t,
                        CellRandom& rng);

}  // namespace tessera
