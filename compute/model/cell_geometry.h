// Geometry of the linear cell types in VTK node order: shape functions, the map from parametric to
// physical space, its Jacobian, volumes, and the inverse map (point location inside one cell).
//
// Parametric domains (as VTK): tetrahedron u,v,w >= 0, u+v+w <= 1; hexahedron [0,1]^3;
// wedge u,v >= 0, u+v <= 1, w in [0,1] (nodes 0-2 at w = 0, 3-5 at w = 1);
// pyramid [0,1]^2 base (nodes 0-3) at w = 0, apex (node 4) at w = 1.
#pragma once

#include <array>
#include <span>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "common/model/mesh.h"

namespace tessera::geom {

inline constexpr int kMaxNodes = 8;

// Shape function values N_i(p), i < nodeCount(type). They sum to 1.
void shapeFunctions(CellType type, const glm::dvec3& p, double* n);
// Derivatives dN_i/du, dN_i/dv, dN_i/dw, stored as d[3*i + axis].
void shapeDerivatives(CellType type, const glm::dvec3& p, double* d);

// x(p) = sum_i N_i(p) nodes[i].
glm::dvec3 toPhysical(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& p);
// Interpolated scalar at parametric point p.
double interpolate(CellType type, std::span<const double> values, const glm::dvec3& p);
// Jacobian dx/dp (columns are dx/du, dx/dv, dx/dw).
glm::dmat3 jacobian(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& p);
// det J at p; for hexahedra from the edge vectors (dx/du is the bilinear blend in (v, w) of the 4
// edges along u, and so on), a third of the generic Jacobian's work: the sampler evaluates it per
// candidate.
double jacobianDeterminant(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& p);

// Volume of the parametric domain: 1/6 tet, 1 hex, 1/2 wedge, 1 pyramid (the pyramid's map
// collapses the top face, so its Jacobian vanishes at w = 1).
constexpr double parametricVolume(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return 1.0 / 6.0;
    case CellType::Hexahedron:
      return 1.0;
    case CellType::Wedge:
      return 0.5;
    case CellType::Pyramid:
      return 1.0;
  }
  return 0;
}
// True if p lies in the parametric domain, with tolerance tol.
bool insideParametric(CellType type, const glm::dvec3& p, double tol = 1e-9);
// Parametric centre (centroid of the domain).
glm::dvec3 parametricCenter(CellType type);

// Local node numbers of one tetrahedron of a cell's split.
using TetCorners = std::array<int, 4>;
// The cell split into tetrahedra (flat faces): a hexahedron into 6 around its 0-6 diagonal, a wedge
// into 3, a pyramid into 2, a tetrahedron into itself.
std::span<const TetCorners> tetDecomposition(CellType type);
// Unsigned volume of the tetrahedron (a, b, c, d).
double tetVolume(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d);

// A quadrature point in the parametric domain.
struct QuadraturePoint {
  glm::dvec3 p;
  double weight;
};
// The rule volume() integrates det J with (exact for these cells); the weights sum to
// parametricVolume(). Integrating det J * f with it gives the volume integral of f.
std::span<const QuadraturePoint> volumeRule(CellType type);

// Physical volume by Gauss quadrature of det J (exact for the trilinear hexahedron map).
// Negative for inverted cells; zero for degenerate ones.
double volume(CellType type, std::span<const glm::dvec3> nodes);

// Rigorous bounds on det J over the whole parametric domain: lo <= det J(p) <= hi for every p.
// det J is a polynomial of degree <= 2 in each of u, v, w (hexahedron), degree 1 in (u, v) times
// degree 2 in w (wedge), constant (tetrahedron), and (1 - w)^2 q(u, v) with q of degree 2 in u and v
// (pyramid: 0 at the apex, so lo is the bound of q, det J's value on the base). A polynomial lies
// between its smallest and largest Bernstein coefficient, and the corner coefficients are values,
// so the bounds are tight where the extremes are at corners. Sampling over-estimates nothing and
// under-estimates nothing with them (the 27-point maximum times 1.25 could be exceeded by 1.95x).
struct JacobianBounds {
  double lo = 0, hi = 0;
};
JacobianBounds jacobianBounds(CellType type, std::span<const glm::dvec3> nodes);

// Hadamard's bound on a hexahedron's det J over its parametric cube: |det J| <= |e_u| |e_v| |e_w|, e_u
// the longest of the four edges along u (dx/du at any (v, w) is a convex combination of them, and
// |det [a b c]| <= |a| |b| |c|), likewise for v and w. Equal to det J for a box, at most a few times
// it for skewed cells; about a tenth of jacobianBounds' work, for tests that need only an upper bound.
double hexDetBound(std::span<const glm::dvec3> nodes);

// Quality check shared by the particle model and the reference renderer, so that both draw the same
// cells: a cell is valid if det J > 1e-12 h^3 (h the longest edge: relative to the cell's size) on the
// whole parametric domain (the pyramid's apex excepted, where the collapsed map has det J = 0 by
// construction). Decided by the Bernstein bounds, refined by subdivision where the lower bound is not
// conclusive; a cell whose det J dips below the threshold between its nodes (tangled) is invalid.
bool isValid(CellType type, std::span<const glm::dvec3> nodes);
// The same, reusing the cell's jacobianBounds (computed for sampling anyway): a lower bound above the
// threshold settles it without evaluating det J again, the common case.
bool isValid(CellType type, std::span<const glm::dvec3> nodes, const JacobianBounds& bounds);

// Inverse map by Newton iteration (bounded: at most 30 steps). Returns true and p if x lies in the
// cell (within tol in parametric units); false otherwise. Linear for tetrahedra.
bool toParametric(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& x, glm::dvec3& p,
                  double tol = 1e-9);

}  // namespace tessera::geom
