// One cell's data gathered from its partition, and its map in one form for every cell type: the
// position and the scalar as polynomials in the trilinear monomials {1, u, v, w, uv, uw, vw, uvw}
// (tetrahedra and wedges use a subset; the pyramid is VTK's collapsed hexahedron, its top face the
// apex). Built once per cell, so neither the count's quadrature nor the sampler's candidates evaluate
// shape functions or switch on the cell type per point. Positions are relative to the first node.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/model/mesh.h"
#include "compute/model/cell_geometry.h"

namespace tessera {

// A cell's nodes and values, gathered once.
struct GatheredCell {
  CellType type = CellType::Tetra;
  int n = 0;
  glm::dvec3 origin{0};  // the first node, absolute
  // Nodes relative to `origin` and their values: the first n are set by gather (not zeroed first: a
  // cell is gathered several times per frame, and zeroing 256 bytes cost more than the gather).
  std::array<glm::dvec3, geom::kMaxNodes> local;
  std::array<double, geom::kMaxNodes> values;
  double lo = 0, hi = 0;  // scalar range over the nodes
  bool finite = true;     // every node value finite

  void gather(const Partition& part, size_t cell) {
    type = part.types[cell];
    const auto ids = part.cellNodes(cell);
    n = int(ids.size());
    origin = part.points[ids[0]];
    lo = INFINITY;
    hi = -INFINITY;
    finite = true;
    for (int i = 0; i < n; ++i) {
      local[size_t(i)] = part.points[ids[size_t(i)]] - origin;
      const double v = part.scalars[ids[size_t(i)]];
      values[size_t(i)] = v;
      finite = finite && std::isfinite(v);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  std::span<const glm::dvec3> nodes() const { return {local.data(), size_t(n)}; }
  std::span<const double> scalars() const { return {values.data(), size_t(n)}; }
};

struct CellMap {
  // Coefficients of 1, u, v, w, uv, uw, vw, uvw.
  std::array<glm::dvec3, 8> x{};
  std::array<double, 8> s{};

  // The trilinear monomials at p.
  static std::array<double, 8> monomials(const glm::dvec3& p) {
    const double uv = p.x * p.y;
    return {1.0, p.x, p.y, p.z, uv, p.x * p.z, p.y * p.z, uv * p.z};
  }
  glm::dvec3 position(const std::array<double, 8>& m) const {
    glm::dvec3 r = x[0];
    for (size_t k = 1; k < 8; ++k) r += m[k] * x[k];
    return r;
  }
  double scalar(const std::array<double, 8>& m) const {
    double r = s[0];
    for (size_t k = 1; k < 8; ++k) r += m[k] * s[k];
    return r;
  }
  // The polynomial with coefficients c (x or s) at q, with only the terms a cell of type T has (a
  // tetrahedron's map is affine, a wedge's has no uv or uvw term): the sampler's inner loop.
  template <CellType T, class V>
  __attribute__((always_inline)) static V evaluate(const std::array<V, 8>& c, const glm::dvec3& q) {
    if constexpr (T == CellType::Tetra)
      return c[0] + q.x * c[1] + q.y * c[2] + q.z * c[3];
    else if constexpr (T == CellType::Wedge)
      return c[0] + q.x * c[1] + q.y * c[2] + q.z * (c[3] + q.x * c[5] + q.y * c[6]);
    else
      return c[0] + q.x * c[1] + q.y * c[2] + q.z * c[3] + (q.x * q.y) * (c[4] + q.z * c[7]) +
             q.z * (q.x * c[5] + q.y * c[6]);
  }
  // The map along the line of u at fixed (v, w): s = s0 + u s1 and x = x0 + u x1 are linear, and
  // det J = j0 + j1 u + j2 u^2 is quadratic (dx/du = x1, dx/dv and dx/dw linear in u). What the
  // counts' quadratures along such lines take per line (adaptive_count.cpp).
  struct Line {
    double s0, s1;
    glm::dvec3 x0, x1;
    double j0, j1, j2;
  };
  Line alongU(double v, double w) const {
    const double vw = v * w;
    Line l;
    l.s0 = s[0] + v * s[2] + w * s[3] + vw * s[6];
    l.s1 = s[1] + v * s[4] + w * s[5] + vw * s[7];
    l.x0 = x[0] + v * x[2] + w * x[3] + vw * x[6];
    l.x1 = x[1] + v * x[4] + w * x[5] + vw * x[7];
    // dx/dv = a0 + u a1 and dx/dw = c0 + u c1.
    const glm::dvec3 a0 = x[2] + w * x[6], a1 = x[4] + w * x[7];
    const glm::dvec3 c0 = x[3] + v * x[6], c1 = x[5] + v * x[7];
    l.j0 = glm::dot(l.x1, glm::cross(a0, c0));
    l.j1 = glm::dot(l.x1, glm::cross(a0, c1) + glm::cross(a1, c0));
    l.j2 = glm::dot(l.x1, glm::cross(a1, c1));
    return l;
  }
  // det J at p (the columns dx/du, dx/dv, dx/dw are bilinear in the other two variables).
  __attribute__((always_inline)) double jacobian(const glm::dvec3& p) const {
    const glm::dvec3 du = x[1] + p.y * x[4] + p.z * x[5] + (p.y * p.z) * x[7];
    const glm::dvec3 dv = x[2] + p.x * x[4] + p.z * x[6] + (p.x * p.z) * x[7];
    const glm::dvec3 dw = x[3] + p.x * x[5] + p.y * x[6] + (p.x * p.y) * x[7];
    return glm::dot(du, glm::cross(dv, dw));
  }
};

// The map of a gathered cell (geom::shapeFunctions' conventions, so positions and det J agree with
// cell_geometry.h to rounding).
CellMap makeCellMap(const GatheredCell& cell);

}  // namespace tessera
