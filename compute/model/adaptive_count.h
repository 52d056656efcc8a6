// The full count (eq. 8) of a hexahedron or pyramid whose scalar range holds a feature of tau (a
// transfer-function point, the hard-core cap, or a flank too steep for one polynomial).
//
// First the line rule (issue 8), where the cell's ball is in front of the near plane and the cell
// stays below the cap or the cap is one constant (orthographic, min(tau, cap) walked exactly):
// along a parametric axis s and x are linear and det J quadratic, so the integral of
// tau(s) |det J| / (A dt) along each line is exact for the table with 1/(A dt) linear (orthographic,
// or within 2.5e-4 in perspective), else within about 3e-8 with the view's own weight at each point,
// the lines cut into parts short against the distance (line_integral.h, adaptive_count.cpp); what is left is
// a function of the other two coordinates, continuous with its first derivatives across a kink of tau where
// lines cross it at a slant (only continuous across a step), integrated by Simpson's rule on 2, 4, 8, ...
// panels per axis until two agree (25 to 81 lines for most cells, against ~100 000 instructions for the
// octants below).
//
// Else the parametric cube is cut into octants recursively. The scalar is trilinear, so its range over
// a sub-cube is the range of the sub-cube's 8 corner values, exactly. A sub-cube whose range lies
// inside one analytic piece of tau, below the cap, is integrated with a polynomial P of tau
// (tau_polynomial.h) by a tensor Gauss rule that is exact for P(s) det J (degree 2 per axis with 3
// points, degree 4 with 4), each such sub-cube within 2e-4 of its share (or 1e-3 particles over the
// whole cell), proven; with the view's density at each Gauss point in perspective. A sub-cube where tau
// is at or above the cap all over it has the clamp's density rho_max there (eq. 7), whatever tau does:
// its integral is that of rho_max |det J| (a cell wholly above it is settled before, particle_count.h). Else,
// where the line integrals across one of its axes are smooth, by the line rule on the sub-cube as a
// hexahedron of its own, within a quarter of its share of the count's tolerance: this settles the sub-cubes
// on a face where alpha reaches 1 (tau's log singularity there is exact along lines across the face, and no
// polynomial holds), which at a fixed depth limit had left the count up to 9 times the tolerance high.
// Only sub-cubes across the feature are split further; at each depth they are integrated as the uniform split
// does (6 straight tetrahedra with linear fields, tetMean exact for the piecewise-linear table, the density
// at each centroid), and the depths are refined until two agree within the count's tolerance, sub-cube
// by sub-cube (the sum of |children - parent| over the refined sub-cubes, so that their errors cannot
// cancel; from depth 2: depths 0 and 1 agreed by chance on random distorted cells, up to 10 times the
// tolerance off), or until the sub-cubes evaluated reach what depths 1 to 4 with none settled cost. The
// feature's sub-cubes shrink in number as 4^d instead of 8^d (a feature surface inside the cell; on an edge
// or a corner of tau's singularity as 2^d or 1), and their share of the error with their volume, so the count
// settles at a coarser depth than the uniform split at a fraction of its tetrahedra.
#pragma once

#include <glm/vec3.hpp>

#include "compute/model/optical_depth_table.h"
#include "compute/model/particle_count.h"
#include "compute/model/view_density.h"

namespace tessera {

// The density as a count sees it: the view's at each point (relative to `origin`), or one everywhere.
struct CountDensity {
  const ViewDensity* view = nullptr;  // null: `uniform` everywhere
  PointDensity uniform{};
  glm::dvec3 origin{0};
  const DensityBounds* bounds = nullptr;  // over the cell, if known
  PointDensity at(const glm::dvec3& local) const { return view ? view->at(origin + local) : uniform; }
  bool constant() const { return !view || view->uniform(); }
};

// A cell summary's integrals (cell_summary.h) by the line rule, for the cells whose scalar range holds a
// feature of tau, where no polynomial of tau is accurate: T = integral of tau |det J| and D = integral of
// tau |det J| (x - centre) over the parametric cube, exact along each line for the table's tau (one walk
// for the four weights, line_integral.h), or for the exact tau where a line comes near an opaque end
// (the table is within its tolerance, 1e-4, of that), Simpson's rule across. The panels are doubled as
// the count's line rule does until two levels agree within `relative` of T (D: of `radius` T,
// radius >= |x - centre| over the cell); the errors are twice those differences plus the piecewise
// quartics' share, 2e-4, which also holds the table's tolerance where lines take the exact tau (the same
// convergence test as the count's, with the same margin: not a proof). False where the finest grid
// does not settle them. No cap: T is of tau itself.
struct LineMoments {
  double t = 0, t_err = 0;
  glm::dvec3 d{0};
  double d_err = 0;
  int subdivision = 0;  // as adaptiveCount's from the line rule, for exact sampling
};
bool lineMoments(const CellShape& cell, const OpticalDepthTable& tau, const glm::dvec3& centre, double radius,
                 double relative, LineMoments& out);

// N of a valid hexahedron or pyramid (cell.type; det J of one sign), nodes relative to cell.origin.
// `cap_lo` is a lower bound of the cap over the cell (where tau stays below it, min(tau, cap) = tau).
// The result's subdivision is the uniform split with the finest sub-cubes' size, 2^depth (at most
// kMaxSubdivision): the split exact sampling starts from; from the line rule, half its Simpson panels
// per axis (2 to kMaxSubdivision).
CellCount adaptiveCount(const CellShape& cell, const OpticalDepthTable& tau, const CountDensity& density,
                        double cap_lo);

}  // namespace tessera
