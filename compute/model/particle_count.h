// The number of particles in a cell (paper eqs. 8 and 9).
//
// N = integral over the cell of rho(x) dV with rho = min(tau(s(x)) / (A(x) dt), rho_max(x)) (eqs. 4-7
// at each point: view_density.h). Closed forms where they are exact or provably within tolerance:
// - one density everywhere (orthographic views): tetrahedra exactly (s linear, tau piecewise linear:
//   tet_integral.h) or, where the range spans many table knots, within 2e-4 from tau's piecewise
//   quartic (tau_pieces.h); other cells exactly when min(tau, cap) is linear over the cell's range;
// - perspective cells of small depth range: fully clamped (rho = rho_max) or never clamped with tau
//   linear, by Gauss quadrature of the product with the volume rule; tetrahedra whose density varies
//   so little that the product's error bound is within tolerance.
// Otherwise hexahedra and pyramids are subdivided adaptively where the feature is (adaptive_count.h);
// wedges, perspective tetrahedra and the `refined` counts are split into straight tetrahedra
// (cell_subdivision.h) at levels k = 1, 2, 4, 8 until two levels agree. Either way each piece has its
// own density: this integrates the product of min(tau, cap) and the perspective weight (not the
// product of their means).
//
// The count drawn for a cell (CountMode) is Poisson with mean N by default: the opacity law of eq. 4
// is that of a Poisson process, and the paper's rounding (eq. 9) makes images too opaque where cells
// cover few sub-pixels (+39 % coverage at one sub-pixel per cell and opacity 0.5).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/base/counter_rng.h"
#include "common/model/count_mode.h"
#include "common/model/mesh.h"
#include "compute/model/optical_depth_table.h"
#include "compute/model/view_density.h"

namespace tessera {

// The count of one cell, from the cell's own random stream. 64-bit: a big cell at high opacity and
// L = 16 can need more than 2^32 particles.
uint64_t drawCount(CountMode mode, double expected, CellRandom& rng);

// Eq. 9: floor(N) + 1 with probability N - floor(N). `u` is uniform in (0, 1).
inline uint64_t roundStochastically(double n, double u) {
  if (!(n > 0)) return 0;
  if (n >= 1.8e19) return UINT64_MAX;
  const double f = n - static_cast<double>(static_cast<uint64_t>(n));
  return static_cast<uint64_t>(n) + (u <= f && f > 0 ? 1 : 0);
}

// Accuracy of counts that are not exact: an error below kCountTolerance particles, or below
// kRelativeCountTolerance of the count, is accepted.
inline constexpr double kCountTolerance = 0.01;
inline constexpr double kRelativeCountTolerance = 2e-3;
inline double countTolerance(double n) {
  return std::max(kCountTolerance, kRelativeCountTolerance * n);
}
// Perspective cells whose far corner is at most this much deeper than the near one use the volume
// rule for the perspective weight (2-point Gauss per axis of z^-2: error below 2e-4 of the count).
inline constexpr double kGaussDepthRatio = 1.25;
// True where the volume rules may take the perspective weights over a set with these bounds: its
// depths within kGaussDepthRatio of each other and all beyond the near plane `near` (in front of it a
// point is seen as on it, so the weights have a kink there: the 3-point rule on such sub-cubes was up
// to 2 % off rho_max's integral).
inline bool gaussDepthOk(const DensityBounds& b, double near) {
  return b.depth_lo > near && b.depth_hi <= kGaussDepthRatio * b.depth_lo;
}

// A cell as the count sees it: nodes relative to `origin` (the first node), values at the nodes.
struct CellShape {
  CellType type = CellType::Tetra;
  std::span<const glm::dvec3> nodes;
  std::span<const double> values;
  glm::dvec3 origin{0};
};

// The cell's volume rule (cell_geometry.h; tetrahedra: the 4-point degree-2 rule) evaluated once:
// volume, volume mean of the scalar, and the points with their weights w det J.
struct CellMoments {
  struct Point {
    glm::dvec3 x;  // relative to the cell's origin
    double weight;
    double s;
  };
  double volume = 0;
  double mean_scalar = 0;
  std::array<Point, 8> points{};
  int count = 0;
};
CellMoments cellMoments(const CellShape& cell);

struct CellCount {
  double expected = 0;  // N, eq. 8
  // 0: a closed form; k >= 1: the level-k split into straight tetrahedra the refinement settled on.
  int subdivision = 0;
  // tau's maximum over the cell's scalar range divided by the smallest cap in the cell: above 1 the
  // hard-core clamp (eq. 7) may limit the density somewhere in the cell. The cap grows as L, so
  // L * clamp_ratio is the level that lifts it.
  double clamp_ratio = 0;
  bool line_rule = false;  // settled by adaptive_count.h's line rule
};

// Eq. 8 for one cell. With `refined`, the closed forms for non-tetrahedral cells are skipped and the
// level the split converges on is returned (what exact sampling decomposes the cell with).
CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const ViewDensity& density, bool refined = false);
// The same with the density's bounds over the cell already known (the sampler needs them too).
CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const ViewDensity& density, const DensityBounds& bounds, bool refined = false);
// The same with one density everywhere (no view): `density` at every point.
CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const PointDensity& density, bool refined = false);

// N from a cell's view-independent integrals (cell_summary.h: T = integral of tau dV with error t_err,
// D = integral of tau (x - c) dV with error d_err, c = `centre`, the cell inside the ball of `radius`
// about it), without subdividing. One weight w = 1/(A dt) everywhere (`view` null or orthographic:
// `weight`): N = w T. Perspective: w about c, w(x) = w(c) + grad w(c) . (x - c) + R2 with
// |R2| <= |H| |x - c|^2 / 2, so
//   N = w(c) T + grad w(c) . D + E,  |E| <= w(c) t_err + |grad w(c)| d_err + |H| r^2 (T + t_err) / 2
// (ViewDensity::expand; no estimate where the ball reaches the near plane). `accepted` where the
// error is within the count's tolerance: a frame then takes N from it (ParticleGenerator's
// frameFromCheck), else the full count decides. The clamp is not modelled: callers use it only where
// the clamp cannot act.
struct SummaryCount {
  double n = 0;
  double error = INFINITY;
  bool accepted = false;
};
inline SummaryCount countFromIntegrals(const ViewDensity* view, double weight, const glm::dvec3& centre,
                                       double radius, double t, double t_err, const glm::dvec3& d,
                                       double d_err) {
  SummaryCount c;
  if (!view || view->uniform()) {
    c.n = weight * t;
    c.error = weight * t_err;
  } else {
    ViewDensity::Expansion e;
    if (view->expand(centre, radius, e)) {
      c.n = e.value * t + glm::dot(e.gradient, d);
      c.error =
          e.value * t_err + glm::length(e.gradient) * d_err + 0.5 * e.hessian * radius * radius * (t + t_err);
    }
  }
  c.accepted = c.error <= countTolerance(std::max(c.n, 0.0));
  return c;
}

// Orthographic-style parameters of the density (density.h): cross-section A, dt, and the cap
// tau_cap = A dt rho_max.
struct DensityParams {
  double cross_section = 1;  // A = (l / L)^2
  double dt = 1;             // the transfer function's reference length
  double tau_cap = 1;        // A dt rho_max: optical depth per dt where the hard-core clamp starts
  PointDensity point() const { return {1.0 / (cross_section * dt), tau_cap / (cross_section * dt)}; }
};

// Expected particle count of one cell (eq. 8) with one density everywhere; `volume` is the cell's
// physical volume (> 0), `nodes` in any frame.
double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, const OpticalDepthTable& tau, const DensityParams& density);

}  // namespace tessera
