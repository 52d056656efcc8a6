// Small in-memory meshes and transfer functions for tests.
#pragma once

#include <functional>
#include <vector>

#include <glm/vec3.hpp>

#include "common/mesh.h"
#include "common/transfer_function.h"

namespace tessera::test {

enum class BoxCells { Hex, Tet, Wedge, Pyramid };

// An nx x ny x nz grid of cells filling the box [lo, hi], the scalar field f(x) at the nodes.
// Tet: 6 per hex; Wedge: 2 per hex; Pyramid: 6 per hex around an added centre node.
inline Partition makeBox(int nx, int ny, int nz, glm::dvec3 lo, glm::dvec3 hi,
                         const std::function<double(const glm::dvec3&)>& f, BoxCells cells = BoxCells::Hex,
                         uint32_t partition_index = 0) {
  Partition p;
  p.index = partition_index;
  p.source = "test-box";
  auto node = [&](int i, int j, int k) { return uint32_t((k * (ny + 1) + j) * (nx + 1) + i); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const glm::dvec3 x(lo.x + (hi.x - lo.x) * i / nx, lo.y + (hi.y - lo.y) * j / ny, lo.z + (hi.z - lo.z) * k / nz);
        p.points.push_back(x);
        p.scalars.push_back(float(f(x)));
      }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const uint32_t h[8] = {node(i, j, k),         node(i + 1, j, k),         node(i + 1, j + 1, k),
                               node(i, j + 1, k),     node(i, j, k + 1),         node(i + 1, j, k + 1),
                               node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)};
        switch (cells) {
          case BoxCells::Hex: p.addCell(CellType::Hexahedron, h); break;
          case BoxCells::Tet: {
            const int t[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
            for (const auto& q : t) {
              // Orient each tetrahedron positively (VTK: (1-0) x (2-0) . (3-0) > 0).
              uint32_t n[4] = {h[q[0]], h[q[1]], h[q[2]], h[q[3]]};
              const glm::dvec3 a = p.points[n[0]], b = p.points[n[1]], c = p.points[n[2]], d = p.points[n[3]];
              const glm::dvec3 e1 = b - a, e2 = c - a, e3 = d - a;
              const double det = e1.x * (e2.y * e3.z - e2.z * e3.y) - e1.y * (e2.x * e3.z - e2.z * e3.x) +
                                 e1.z * (e2.x * e3.y - e2.y * e3.x);
              if (det < 0) std::swap(n[1], n[2]);
              p.addCell(CellType::Tetra, n);
            }
            break;
          }
          case BoxCells::Wedge: {
            // VTK orders a wedge so that the base (0, 1, 2) faces away from the top (3, 4, 5).
            const uint32_t w1[6] = {h[0], h[2], h[1], h[4], h[6], h[5]};
            const uint32_t w2[6] = {h[0], h[3], h[2], h[4], h[7], h[6]};
            p.addCell(CellType::Wedge, w1);
            p.addCell(CellType::Wedge, w2);
            break;
          }
          case BoxCells::Pyramid: {
            glm::dvec3 c(0);
            for (uint32_t n : h) c += p.points[n];
            c /= 8.0;
            const uint32_t ci = uint32_t(p.points.size());
            p.points.push_back(c);
            p.scalars.push_back(float(f(c)));
            // The hex's faces with outward normals; VTK wants the pyramid base's normal to point
            // at the apex (the centre, inwards), so each face is taken in reverse.
            const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
            for (const auto& fc : faces) {
              const uint32_t py[5] = {h[fc[0]], h[fc[3]], h[fc[2]], h[fc[1]], ci};
              p.addCell(CellType::Pyramid, py);
            }
            break;
          }
        }
      }
  return p;
}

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
