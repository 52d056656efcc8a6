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

// Volume of the parametric domain: 1/6 tet, 1 hex, 1/2 wedge, 1 pyramid (the pyramid's map
// collapses the top face, so its Jacobian vanishes at w = 1).
double parametricVolume(CellType type);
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

// Quality check used by the particle model: the cell is "valid" if det J > 0 at every node (corner)
// and at the parametric centre (the Jacobian test of mesh quality tools), relative to the cell's
// size (det J > 1e-12 * h^3 with h the longest edge). The pyramid apex is excluded from the check.
bool isValid(CellType type, std::span<const glm::dvec3> nodes);

// Inverse map by Newton iteration (bounded: at most 30 steps). Returns true and p if x lies in the
// cell (within tol in parametric units); false otherwise. Linear for tetrahedra.
bool toParametric(CellType type, std::span<const glm::dvec3> nodes, const glm::dvec3& x, glm::dvec3& p,
                  double tol = 1e-9);

}  // namespace tessera::geom
