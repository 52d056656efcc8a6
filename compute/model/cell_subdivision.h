// A cell approximated by straight tetrahedra with linear fields at subdivision level k (1, 2, 4, 8):
// the parametric domain is cut into k^3 sub-cells (hexahedra and pyramids: sub-cubes of 6
// tetrahedra; wedges: sub-wedges of 3; tetrahedra: Bey's red refinement, 8 children per halving),
// whose corners are mapped by the cell's own map and carry the interpolated field. Level 1 is the
// cell's own split (geom::tetDecomposition). As k grows the pieces converge to the true map and field
// (errors O(1/k^2)), which is what counts of non-linear densities (eq. 8), the near-eye split and the
// exact sampling of narrow transfer-function features rely on.
#pragma once

#include <array>
#include <span>
#include <type_traits>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"
#include "compute/model/cell_geometry.h"

namespace tessera {

struct SubTet {
  std::array<glm::dvec3, 4> x;
  std::array<double, 4> s;
};

inline constexpr int kMaxSubdivision = 8;

// Bey's red refinement: 8 children of equal volume through the edge midpoints (linear field).
void refineTet(const SubTet& t, SubTet out[8]);

// Calls fn(const SubTet&) for every tetrahedron of the level-k split (k a power of 2, at most
// kMaxSubdivision) of the cell with these nodes (any frame) and values. Degenerate tetrahedra (the
// pyramid's collapsed top) are passed too, with zero volume.
void forEachSubTet(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values, int k,
                   void (*fn)(const SubTet&, void*), void* context);

template <class Fn>
void forEachSubTet(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values, int k,
                   Fn&& fn) {
  using F = std::remove_reference_t<Fn>;
  forEachSubTet(
      type, nodes, values, k, [](const SubTet& t, void* c) { (*static_cast<F*>(c))(t); },
      const_cast<void*>(static_cast<const void*>(&fn)));
}

}  // namespace tessera
