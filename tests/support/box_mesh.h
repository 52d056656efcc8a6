// Test meshes: an axis-aligned box split into nx x ny x nz bricks, each brick one hexahedron or
// split conformingly into 6 tetrahedra, 2 wedges or 6 pyramids (around an extra centre node),
// with a point field given as a function. Every cell is oriented positively (VTK order).
#pragma once

#include <functional>
#include <random>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"
#include "compute/model/cell_geometry.h"

namespace tessera::test {

// Type of the cells a brick is split into; `Mixed` draws one of the four per brick.
enum class BrickSplit { Hexahedron, Tetra, Wedge, Pyramid, Mixed };

inline void addOriented(Partition& part, CellType type, std::vector<uint32_t> ids) {
  std::vector<glm::dvec3> x;
  for (uint32_t id : ids) x.push_back(part.points[id]);
  if (geom::volume(type, x) < 0) {
    // Mirror the parametric orientation: swap two base nodes (and their top partners).
    switch (type) {
      case CellType::Tetra:
        std::swap(ids[1], ids[2]);
        break;
      case CellType::Wedge:
        std::swap(ids[1], ids[2]);
        std::swap(ids[4], ids[5]);
        break;
      case CellType::Pyramid:
        std::swap(ids[1], ids[3]);
        break;
      case CellType::Hexahedron:
        std::swap(ids[1], ids[3]);
        std::swap(ids[5], ids[7]);
        break;
    }
  }
  part.addCell(type, ids);
}

// `jitter` moves interior nodes by up to jitter x brick size per axis (distorted, non-planar cells;
// faces between bricks of different split types then no longer match exactly).
inline Partition boxMesh(BrickSplit split, glm::dvec3 lo, glm::dvec3 hi, glm::ivec3 n,
                         const std::function<double(const glm::dvec3&)>& field, uint32_t index = 0,
                         double jitter = 0, uint64_t seed = 1) {
  Partition part;
  part.source = "box";
  part.index = index;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1, 1);
  const glm::dvec3 size = (hi - lo) / glm::dvec3(n);
  auto node = [&](int i, int j, int k) { return uint32_t((k * (n.y + 1) + j) * (n.x + 1) + i); };
  for (int k = 0; k <= n.z; ++k)
    for (int j = 0; j <= n.y; ++j)
      for (int i = 0; i <= n.x; ++i) {
        glm::dvec3 x = lo + glm::dvec3(i, j, k) * size;
        const bool interior = i > 0 && j > 0 && k > 0 && i < n.x && j < n.y && k < n.z;
        if (interior && jitter > 0) x += glm::dvec3(uni(rng), uni(rng), uni(rng)) * size * jitter;
        part.points.push_back(x);
      }
  std::uniform_int_distribution<int> pick(0, 3);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) {
        const uint32_t c[8] = {
            node(i, j, k),     node(i + 1, j, k),     node(i + 1, j + 1, k),     node(i, j + 1, k),
            node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)};
        BrickSplit s = split;
        if (s == BrickSplit::Mixed) s = BrickSplit(pick(rng));
        switch (s) {
          case BrickSplit::Hexahedron:
            addOriented(part, CellType::Hexahedron, std::vector<uint32_t>(c, c + 8));
            break;
          case BrickSplit::Tetra: {
            // Six tetrahedra around the diagonal 0-6: the split of each face matches the neighbour's.
            const int t[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                 {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
            for (const auto& q : t) addOriented(part, CellType::Tetra, {c[q[0]], c[q[1]], c[q[2]], c[q[3]]});
            break;
          }
          case BrickSplit::Wedge:
            // Two prisms split by the plane through the diagonals 0-2 and 4-6.
            addOriented(part, CellType::Wedge, {c[0], c[1], c[2], c[4], c[5], c[6]});
            addOriented(part, CellType::Wedge, {c[0], c[2], c[3], c[4], c[6], c[7]});
            break;
          case BrickSplit::Pyramid: {
            glm::dvec3 centre(0.0);
            for (uint32_t id : c) centre += part.points[id] / 8.0;
            const uint32_t apex = uint32_t(part.points.size());
            part.points.push_back(centre);
            const int f[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                 {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 2, 6, 5}};
            for (const auto& q : f)
              addOriented(part, CellType::Pyramid, {c[q[0]], c[q[1]], c[q[2]], c[q[3]], apex});
            break;
          }
          case BrickSplit::Mixed:
            break;
        }
      }
  for (const auto& x : part.points) part.scalars.push_back(float(field(x)));
  return part;
}

}  // namespace tessera::test
