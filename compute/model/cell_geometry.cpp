// Shape functions, Jacobians, volumes and the inverse map of the linear cells (see cell_geometry.h).
//
// Conventions, checked against VTK's vtkTetra, vtkHexahedron, vtkWedge and vtkPyramid:
// - tetrahedron: N = (1-u-v-w, u, v, w);
// - hexahedron: the trilinear map, node 0 at (0,0,0), 1 at (1,0,0), 2 at (1,1,0), 3 at (0,1,0), 4-7 the
//   same at w = 1;
// - pyramid: VTK's collapsed hexahedron (base bilinear at w = 0, N_4 = w), not the rational
//   (Bedrosian) pyramid: it is polynomial, so Gauss rules integrate its det J exactly;
// - wedge: VTK's functions with the roles of u and v exchanged (node 1 at v = 1, node 2 at u = 1).
//   VTK orders a wedge so that the base (0,1,2) faces away from the top (3,4,5); with VTK's own
//   (r, s) the map is then left-handed and det J < 0 for every correctly ordered wedge. Exchanging
//   u and v keeps the parametric domain and makes det J > 0 for valid cells of every type, which is
//   what volume(), isValid() and the samplers rely on.
#include "compute/model/cell_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec2.hpp>

namespace tessera::geom {
namespace {

// Edges of each cell type (node pairs in VTK order), for the size scale of isValid().
constexpr int kTetEdges[][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
constexpr int kHexEdges[][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
// The same edges by the parametric axis they run along (u, v, w), each from its lower end.
constexpr int kHexEdgesByAxis[3][4][2] = {
    {{0, 1}, {3, 2}, {4, 5}, {7, 6}}, {{0, 3}, {1, 2}, {4, 7}, {5, 6}}, {{0, 4}, {1, 5}, {2, 6}, {3, 7}}};
constexpr int kWedgeEdges[][2] = {{0, 1}, {1, 2}, {2, 0}, {3, 4}, {4, 5}, {5, 3}, {0, 3}, {1, 4}, {2, 5}};
constexpr int kPyramidEdges[][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}};

template <size_t N>
double longestEdge(const int (&edges)[N][2], std::span<const glm::dvec3> nodes) {
  double h2 = 0;
  for (const auto& e : edges) {
    const glm::dvec3 d = nodes[e[1]] - nodes[e[0]];
    h2 = std::max(h2, d.x * d.x + d.y * d.y + d.z * d.z);
  }
  return std::sqrt(h2);
}

double longestEdge(CellType type, std::span<const glm::dvec3> nodes) {
  switch (type) {
    case CellType::Tetra:
      return longestEdge(kTetEdges, nodes);
    case CellType::Hexahedron:
      return longestEdge(kHexEdges, nodes);
    case CellType::Wedge:
      return longestEdge(kWedgeEdges, nodes);
    case CellType::Pyramid:
      return longestEdge(kPyramidEdges, nodes);
  }
  return 0;
}

// Parametric positions of the corners, in node order (the wedge's follow the u/v exchange above).
constexpr glm::dvec3 kTetCorners[] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
constexpr glm::dvec3 kHexCorners[] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                      {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr glm::dvec3 kWedgeCorners[] = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}};
// The apex (node 4) is left out: the collapsed map has det J = 0 there by construction.
constexpr glm::dvec3 kPyramidCorners[] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};

std::span<const glm::dvec3> checkedCorners(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return kTetCorners;
    case CellType::Hexahedron:
      return kHexCorners;
    case CellType::Wedge:
      return kWedgeCorners;
    case CellType::Pyramid:
      return kPyramidCorners;
  }
  return {};
}

// Gauss-Legendre, 2 points on [0, 1]: exact for polynomials of degree 3.
constexpr double kG0 = 0.5 - 0.28867513459481288225;  // 0.5 - 1/(2 sqrt 3)
constexpr double kG1 = 0.5 + 0.28867513459481288225;

double det(const glm::dmat3& j) {
  return glm::determinant(j);
}

// The nodes relative to node 0. The Jacobian is made of node differences; taking them before the
// shape-function sums keeps small cells far from the origin (offset 1e7, edge 1e-6) accurate.
struct LocalNodes {
  std::array<glm::dvec3, kMaxNodes> data;
  std::span<const glm::dvec3> nodes;
  LocalNodes(CellType type, std::span<const glm::dvec3> global) {
    const int count = nodeCount(type);
    for (int i = 0; i < count; ++i) data[i] = global[i] - global[0];
    nodes = std::span<const glm::dvec3>(data.data(), size_t(count));
  }
  LocalNodes(const LocalNodes&) = delete;  // `nodes` points into `data`
  LocalNodes& operator=(const LocalNodes&) = delete;
};

}  // namespace

void shapeFunctions(CellType type, const glm::dvec3& p, double* n) {
  const double u = p.x, v = p.y, w = p.z;
  switch (type) {
    case CellType::Tetra:
      n[0] = 1 - u - v - w;
      n[1] = u;
      n[2] = v;
      n[3] = w;
      return;
    case CellType::Hexahedron: {
      const double um = 1 - u, vm = 1 - v, wm = 1 - w;
      n[0] = um * vm * wm;
      n[1] = u * vm * wm;
      n[2] = u * v * wm;
      n[3] = um * v * wm;
      n[4] = um * vm * w;
      n[5] = u * vm * w;
      n[6] = u * v * w;
      n[7] = um * v * w;
      return;
    }
    case CellType::Wedge: {
      const double t = 1 - u - v, wm = 1 - w;
      n[0] = t * wm;
      n[1] = v * wm;
      n[2] = u * wm;
      n[3] = t * w;
      n[4] = v * w;
      n[5] = u * w;
      return;
    }
    case CellType::Pyramid: {
      const double um = 1 - u, vm = 1 - v, wm = 1 - w;
      n[0] = um * vm * wm;
      n[1] = u * vm * wm;
      n[2] = u * v * wm;
      n[3] = um * v * wm;
      n[4] = w;
      return;
    }
  }
}

void shapeDerivatives(CellType type, const glm::dvec3& p, double* d) {
  const double u = p.x, v = p.y, w = p.z;
  auto set = [d](int i, double du, double dv, double dw) {
    d[3 * i + 0] = du;
    d[3 * i + 1] = dv;
    d[3 * i + 2] = dw;
  };
  switch (type) {
    case CellType::Tetra:
      set(0, -1, -1, -1);
      set(1, 1, 0, 0);
      set(2, 0, 1, 0);
      set(3, 0, 0, 1);
      return;
    case CellType::Hexahedron: {
      const double um = 1 - u, vm = 1 - v, wm = 1 - w;
      set(0, -vm * wm, -um * wm, -um * vm);
      set(1, vm * wm, -u * wm, -u * vm);
      set(2, v * wm, u * wm, -u * v);
      set(3, -v * wm, um * wm, -um * v);
      set(4, -vm * w, -um * w, um * vm);
      set(5, vm * w, -u * w, u * vm);
      set(6, v * w, u * w, u * v);
      set(7, -v * w, um * w, um * v);
      return;
    }
    case CellType::Wedge: {
      const double t = 1 - u - v, wm = 1 - w;
      set(0, -wm, -wm, -t);
      set(1, 0, wm, -v);
      set(2, wm, 0, -u);
      set(3, -w, -w, t);
      set(4, 0, w, v);
      set(5, w, 0, u);
      return;
    }
    case CellType::Pyramid: {
      const double um = 1 - u, vm = 1 - v, wm = 1 - w;
      set(0, -vm * wm, -um * wm, -um * vm);
      set(1, vm * wm, -u * wm, -u * vm);
      set(2, v * wm, u * wm, -u * v);
      set(3, -v * wm, um * wm, -um * v);
      set(4, 0, 0, 1);
      return;
    }
  }
}

glm::dvec3 toPhysical(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& p) {
  double n[kMaxNodes];
  shapeFunctions(type, p, n);
  glm::dvec3 x(0.0);
  for (int i = 0; i < nodeCount(type); ++i) x += n[i] * nodes[i];
  return x;
}

double interpolate(CellType type, std::span<const double> values, const glm::dvec3& p) {
  double n[kMaxNodes];
  shapeFunctions(type, p, n);
  double s = 0;
  for (int i = 0; i < nodeCount(type); ++i) s += n[i] * values[i];
  return s;
}

glm::dmat3 jacobian(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& p) {
  double d[3 * kMaxNodes];
  shapeDerivatives(type, p, d);
  glm::dmat3 j(0.0);
  for (int i = 0; i < nodeCount(type); ++i) {
    j[0] += d[3 * i + 0] * nodes[i];
    j[1] += d[3 * i + 1] * nodes[i];
    j[2] += d[3 * i + 2] * nodes[i];
  }
  return j;
}

double jacobianDeterminant(CellType type, std::span<const glm::dvec3> x, const glm::dvec3& p) {
  if (type != CellType::Hexahedron) return glm::determinant(jacobian(type, x, p));
  auto blend = [](const glm::dvec3& e00, const glm::dvec3& e10, const glm::dvec3& e01, const glm::dvec3& e11,
                  double s,
                  double t) { return (1 - s) * ((1 - t) * e00 + t * e01) + s * ((1 - t) * e10 + t * e11); };
  const glm::dvec3 du = blend(x[1] - x[0], x[2] - x[3], x[5] - x[4], x[6] - x[7], p.y, p.z);
  const glm::dvec3 dv = blend(x[3] - x[0], x[2] - x[1], x[7] - x[4], x[6] - x[5], p.x, p.z);
  const glm::dvec3 dw = blend(x[4] - x[0], x[5] - x[1], x[7] - x[3], x[6] - x[2], p.x, p.y);
  return glm::dot(du, glm::cross(dv, dw));
}

bool insideParametric(CellType type, const glm::dvec3& p, double tol) {
  const double u = p.x, v = p.y, w = p.z;
  switch (type) {
    case CellType::Tetra:
      return u >= -tol && v >= -tol && w >= -tol && u + v + w <= 1 + tol;
    case CellType::Hexahedron:
    case CellType::Pyramid:
      return u >= -tol && v >= -tol && w >= -tol && u <= 1 + tol && v <= 1 + tol && w <= 1 + tol;
    case CellType::Wedge:
      return u >= -tol && v >= -tol && u + v <= 1 + tol && w >= -tol && w <= 1 + tol;
  }
  return false;
}

glm::dvec3 parametricCenter(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return {0.25, 0.25, 0.25};
    case CellType::Hexahedron:
      return {0.5, 0.5, 0.5};
    case CellType::Wedge:
      return {1.0 / 3.0, 1.0 / 3.0, 0.5};
    case CellType::Pyramid:
      return {0.5, 0.5, 0.5};
  }
  return {0, 0, 0};
}

// det J has degree <= 2 in each of u, v, w for the trilinear hexahedron and the collapsed pyramid
// (even with a non-planar base), so the 2x2x2 Gauss rule (degree 3 per axis) is exact. For the wedge
// det J is linear in (u, v) and quadratic in w: the 3-point edge-midpoint triangle rule (degree 2)
// times 2-point Gauss in w is exact, with a margin in (u, v). The tetrahedron's is constant.
constexpr QuadraturePoint kTetRule[] = {{{0.25, 0.25, 0.25}, 1.0 / 6.0}};
constexpr QuadraturePoint kCubeRule[] = {
    {{kG0, kG0, kG0}, 0.125}, {{kG0, kG0, kG1}, 0.125}, {{kG0, kG1, kG0}, 0.125}, {{kG0, kG1, kG1}, 0.125},
    {{kG1, kG0, kG0}, 0.125}, {{kG1, kG0, kG1}, 0.125}, {{kG1, kG1, kG0}, 0.125}, {{kG1, kG1, kG1}, 0.125}};
// Triangle area 1/2 split in three, Gauss weights 1/2 each.
constexpr double kWedgeWeight = (0.5 / 3.0) * 0.5;
constexpr QuadraturePoint kWedgeRule[] = {{{0.5, 0.0, kG0}, kWedgeWeight}, {{0.5, 0.0, kG1}, kWedgeWeight},
                                          {{0.5, 0.5, kG0}, kWedgeWeight}, {{0.5, 0.5, kG1}, kWedgeWeight},
                                          {{0.0, 0.5, kG0}, kWedgeWeight}, {{0.0, 0.5, kG1}, kWedgeWeight}};

constexpr TetCorners kTetSelf[] = {{0, 1, 2, 3}};
constexpr TetCorners kHexTets[] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                   {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
constexpr TetCorners kWedgeTets[] = {{0, 1, 2, 3}, {1, 2, 3, 4}, {2, 3, 4, 5}};
constexpr TetCorners kPyramidTets[] = {{0, 1, 2, 4}, {0, 2, 3, 4}};

std::span<const TetCorners> tetDecomposition(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return kTetSelf;
    case CellType::Hexahedron:
      return kHexTets;
    case CellType::Wedge:
      return kWedgeTets;
    case CellType::Pyramid:
      return kPyramidTets;
  }
  return {};
}

double tetVolume(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  return std::abs(glm::dot(b - a, glm::cross(c - a, d - a))) / 6.0;
}

std::span<const QuadraturePoint> volumeRule(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return kTetRule;
    case CellType::Hexahedron:
    case CellType::Pyramid:
      return kCubeRule;
    case CellType::Wedge:
      return kWedgeRule;
  }
  return {};
}

double volume(CellType type, std::span<const glm::dvec3> global_nodes) {
  const LocalNodes local(type, global_nodes);
  const std::span<const glm::dvec3> nodes = local.nodes;
  double sum = 0;
  for (const QuadraturePoint& q : volumeRule(type)) sum += q.weight * det(jacobian(type, nodes, q.p));
  return sum;
}

namespace {

// Bernstein coefficients of a polynomial of degree <= 2 per axis on a box, from its values on the
// 3 x 3 x 3 grid {0, 1/2, 1} of the box (index a + 3 b + 9 c). In one variable the quadratic with
// values f0, fm, f1 has coefficients f0, 2 fm - (f0 + f1) / 2, f1; the tensor product applies that
// along each axis. `axes` = 2 for a polynomial in (u, v) only (9 values).
void toBernstein(double* f, int axes) {
  // Each line of three values along an axis on its own (lines along one axis are independent).
  const auto line = [f](int i, int stride) {
    f[i + stride] = 2.0 * f[i + stride] - 0.5 * (f[i] + f[i + 2 * stride]);
  };
  const int layers = axes == 3 ? 3 : 1;
  for (int c = 0; c < layers; ++c)
    for (int b = 0; b < 3; ++b) line(3 * b + 9 * c, 1);
  for (int c = 0; c < layers; ++c)
    for (int a = 0; a < 3; ++a) line(a + 9 * c, 3);
  if (axes == 3)
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) line(a + 3 * b, 9);
}

// det J on the 3^axes grid of the parametric box [lo, lo + size] (w fixed at 0 when axes = 2).
void gridValues(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& lo, double size, int axes,
                double* f) {
  for (int c = 0; c < (axes == 3 ? 3 : 1); ++c)
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) {
        const glm::dvec3 p = lo + size * 0.5 * glm::dvec3(a, b, axes == 3 ? c : 0);
        f[a + 3 * b + 9 * c] = det(jacobian(type, nodes, p));
      }
}

// det J of a hexahedron on the grid {0, 1/2, 1}^3 (index a + 3 b + 9 c for (u, v, w) = (a, b, c) / 2),
// without the generic shape-function sums: dx/du is bilinear in (v, w) between the 4 edges along u,
// and likewise for v and w, so the 27 Jacobians need only 27 blends of 4 vectors and 27 triple products.
void hexGridValues(std::span<const glm::dvec3> x, double* f) {
  const glm::dvec3 eu[2][2] = {{x[1] - x[0], x[5] - x[4]}, {x[2] - x[3], x[6] - x[7]}};  // [v][w]
  const glm::dvec3 ev[2][2] = {{x[3] - x[0], x[7] - x[4]}, {x[2] - x[1], x[6] - x[5]}};  // [u][w]
  const glm::dvec3 ew[2][2] = {{x[4] - x[0], x[7] - x[3]}, {x[5] - x[1], x[6] - x[2]}};  // [u][v]
  // The bilinear blend at (i / 2, j / 2): the edges at the corners, halves of sums between them (the
  // bits of the general blend (1 - s)((1 - t) e00 + t e01) + s(...), without its multiplications).
  auto blend = [](const glm::dvec3(&e)[2][2], glm::dvec3(&out)[3][3]) {
    out[0][0] = e[0][0], out[0][2] = e[0][1], out[2][0] = e[1][0], out[2][2] = e[1][1];
    out[0][1] = 0.5 * (e[0][0] + e[0][1]);
    out[2][1] = 0.5 * (e[1][0] + e[1][1]);
    out[1][0] = 0.5 * (e[0][0] + e[1][0]);
    out[1][2] = 0.5 * (e[0][1] + e[1][1]);
    out[1][1] = 0.5 * (out[0][1] + out[2][1]);
  };
  glm::dvec3 du[3][3], dv[3][3], dw[3][3];
  blend(eu, du);  // du[i][j] at v = i / 2, w = j / 2
  blend(ev, dv);  // dv[i][j] at u = i / 2, w = j / 2
  blend(ew, dw);  // dw[i][j] at u = i / 2, v = j / 2
  for (int c = 0; c < 3; ++c)
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) f[a + 3 * b + 9 * c] = glm::dot(du[b][c], glm::cross(dv[a][c], dw[a][b]));
}

// The exact minimum over [0, 1] of the quadratic with values f0, fm, f1 at 0, 1/2, 1:
// f(w) = f0 + b w + c w^2 with b = 4 fm - 3 f0 - f1, c = 2 (f0 + f1 - 2 fm).
double quadraticMin(double f0, double fm, double f1) {
  double m = std::min(f0, f1);
  const double b = 4.0 * fm - 3.0 * f0 - f1, c = 2.0 * (f0 + f1 - 2.0 * fm);
  if (c > 0) {
    const double w = -b / (2.0 * c);
    if (w > 0 && w < 1) m = std::min(m, f0 + b * w + c * w * w);
  }
  return m;
}

// True if det J > threshold on the whole box [lo, lo + size]^axes: the Bernstein minimum decides,
// otherwise the box is split in 2^axes and each half checked, up to `depth` more levels. A grid value
// (a point of the cell) at or below the threshold proves the contrary. Undecided at the last level
// (det J within round-off of the threshold somewhere) counts as valid.
bool positiveOnBox(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& lo, double size,
                   int axes, double threshold, int depth) {
  double f[27];
  gridValues(type, nodes, lo, size, axes, f);
  const int count = axes == 3 ? 27 : 9;
  for (int i = 0; i < count; ++i)
    if (!(f[i] > threshold)) return false;
  toBernstein(f, axes);
  if (*std::min_element(f, f + count) > threshold || depth == 0) return true;
  const double half = 0.5 * size;
  for (int c = 0; c < (axes == 3 ? 2 : 1); ++c)
    for (int b = 0; b < 2; ++b)
      for (int a = 0; a < 2; ++a)
        if (!positiveOnBox(type, nodes, lo + half * glm::dvec3(a, b, c), half, axes, threshold, depth - 1))
          return false;
  return true;
}

}  // namespace

JacobianBounds jacobianBounds(CellType type, std::span<const glm::dvec3> global_nodes) {
  const LocalNodes local(type, global_nodes);
  const std::span<const glm::dvec3> nodes = local.nodes;
  switch (type) {
    case CellType::Tetra: {
      const double d = det(jacobian(type, nodes, {0, 0, 0}));
      return {d, d};
    }
    case CellType::Hexahedron:
    case CellType::Pyramid: {
      // The pyramid's det J = (1 - w)^2 q(u, v): the bounds of q (its values at w = 0).
      const int axes = type == CellType::Hexahedron ? 3 : 2;
      double f[27];
      if (type == CellType::Hexahedron)
        hexGridValues(nodes, f);
      else
        gridValues(type, nodes, glm::dvec3(0), 1.0, axes, f);
      toBernstein(f, axes);
      const int count = axes == 3 ? 27 : 9;
      const double lo = *std::min_element(f, f + count), hi = *std::max_element(f, f + count);
      return {type == CellType::Pyramid ? std::min(lo, 0.0) : lo, hi};
    }
    case CellType::Wedge: {
      // Linear in (u, v): the extremes over each triangle are at its vertices; quadratic in w along
      // the three vertical edges (Bernstein coefficients in w for the maximum, the exact minimum).
      JacobianBounds r{INFINITY, -INFINITY};
      for (const glm::dvec2 c : {glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(0, 1)}) {
        const double f0 = det(jacobian(type, nodes, {c.x, c.y, 0.0}));
        const double fm = det(jacobian(type, nodes, {c.x, c.y, 0.5}));
        const double f1 = det(jacobian(type, nodes, {c.x, c.y, 1.0}));
        r.lo = std::min(r.lo, quadraticMin(f0, fm, f1));
        r.hi = std::max({r.hi, f0, f1, 2.0 * fm - 0.5 * (f0 + f1)});
      }
      return r;
    }
  }
  return {};
}

double hexDetBound(std::span<const glm::dvec3> nodes) {
  double bound = 1;
  for (const auto& axis : kHexEdgesByAxis) {
    double longest = 0;  // squared
    for (const auto& e : axis) {
      const glm::dvec3 d = nodes[size_t(e[1])] - nodes[size_t(e[0])];
      longest = std::max(longest, glm::dot(d, d));
    }
    bound *= std::sqrt(longest);
  }
  return bound;
}

bool isValid(CellType type, std::span<const glm::dvec3> global_nodes, const JacobianBounds& bounds) {
  const LocalNodes local(type, global_nodes);
  const double h = longestEdge(type, local.nodes);
  if (!(h > 0) || !std::isfinite(h)) return false;
  if (type != CellType::Pyramid && bounds.lo > 1e-12 * h * h * h) return true;
  return isValid(type, global_nodes);
}

bool isValid(CellType type, std::span<const glm::dvec3> global_nodes) {
  const LocalNodes local(type, global_nodes);
  const std::span<const glm::dvec3> nodes = local.nodes;
  const double h = longestEdge(type, nodes);
  const double threshold = 1e-12 * h * h * h;
  if (!(h > 0) || !std::isfinite(h)) return false;
  for (const glm::dvec3& c : checkedCorners(type))
    if (!(det(jacobian(type, nodes, c)) > threshold)) return false;
  switch (type) {
    case CellType::Tetra:
      return true;  // constant det J: the corner decides
    case CellType::Wedge:
      return jacobianBounds(type, nodes).lo > threshold;  // exact minimum
    case CellType::Hexahedron:
      return positiveOnBox(type, nodes, glm::dvec3(0), 1.0, 3, threshold, 3);
    case CellType::Pyramid:
      return positiveOnBox(type, nodes, glm::dvec3(0), 1.0, 2, threshold, 3);
  }
  return false;
}

bool toParametric(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& x, glm::dvec3& p,
                  double tol) {
  // Relative to node 0, as in volume(): Newton works with small differences.
  const LocalNodes local(type, nodes);
  const std::span<const glm::dvec3> nd = local.nodes;
  const glm::dvec3 target = x - nodes[0];

  if (type == CellType::Tetra) {
    const glm::dmat3 j(nd[1], nd[2], nd[3]);
    const double dj = det(j);
    if (!(std::abs(dj) > 0) || !std::isfinite(dj)) return false;
    p = glm::inverse(j) * target;
    return insideParametric(type, p, tol);
  }

  // Newton from the parametric centre. For a valid cell the map is close to affine near the
  // centre, and a point inside the cell is reached in a few steps; points far outside either land
  // outside the domain or diverge, both reported as false.
  glm::dvec3 q = parametricCenter(type);
  double last_step = 1e300;
  for (int iter = 0; iter < 30; ++iter) {
    const glm::dvec3 r = toPhysical(type, nd, q) - target;
    const glm::dmat3 j = jacobian(type, nd, q);
    const double dj = det(j);
    if (!(std::abs(dj) > 0) || !std::isfinite(dj)) return false;
    const glm::dvec3 dq = glm::inverse(j) * r;
    q -= dq;
    last_step = std::max({std::abs(dq.x), std::abs(dq.y), std::abs(dq.z)});
    if (!std::isfinite(last_step) || std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z)}) > 1e3)
      return false;
    if (last_step < 1e-12) break;
  }
  // Round-off can keep the last step just above 1e-12 (large offsets, slivers); a step below the
  // requested tolerance still locates the point to within it.
  if (!(last_step <= tol)) return false;
  p = q;
  return insideParametric(type, p, tol);
}

}  // namespace tessera::geom
