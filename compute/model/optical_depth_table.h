// The transfer function's optical depth tau(s) = -ln(1 - alpha(s)) as a piecewise-linear function of
// the scalar, with knots fine enough that linear interpolation is within a relative tolerance of the
// exact tau everywhere (a proven bound, not a check at midpoints).
//
// Per-cell particle counts (eq. 8) integrate min(tau(s), tau_max) exactly for this piecewise-linear
// representation (see tet_integral.h), so a step or a spike narrower than a cell's scalar range is
// counted from its real width, not from the cell-average opacity. Where a cell's scalar range lies
// inside one segment of the transfer function (alpha linear there), tau is analytic on it and the
// count can use a polynomial with a proven error instead (tau_polynomial.h): `segmentOver` says which.
//
// Evaluation for the sampler (`at`) is O(1): a uniform grid over the knots gives the segment.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/model/transfer_function.h"

namespace tessera {

class TauPieces;

class OpticalDepthTable {
 public:
  // Optical depth used where alpha = 1: opacity 1 - e^-40, indistinguishable from 1 in 8-bit output.
  // (The density clamp of eq. 7 usually caps it far lower.)
  static constexpr double kOpaqueDepth = 40.0;
  // |tau_table(s) - tau(s)| <= this * tau(s) everywhere on analytic segments (below). The count's own
  // tolerance is 2e-3 (particle_count.h) and the summary's polynomial fits aim at 2e-4
  // (cell_summary.cpp), so the table takes at most half of the latter and a twentieth of the former.
  // Knots cost time wherever the table is walked (full counts, exact level sampling: O(knots in the
  // range)): examples/tf/pressure.json has 181 (main's 1e-3 at midpoints: 63; 1e-5: 599, which made
  // an R = 1 sequence with the spike TF 2.5x slower than main).
  static constexpr double kDefaultTolerance = 1e-4;

  explicit OpticalDepthTable(const TransferFunction& tf, double relative_tolerance = kDefaultTolerance);

  // Knots in increasing s; equal consecutive knots mean a jump (a step in the transfer function).
  std::span<const double> knots() const { return s_; }
  std::span<const double> values() const { return tau_; }
  // The slope of each knot's piece (to the next knot; 0 at a jump and after the last).
  std::span<const double> slopes() const { return slope_; }

  // tau at s: the right-hand value at a jump; end values outside the knots.
  double operator()(double s) const;
  // The same value (to rounding) in O(1): the sampler's lookup. s must not be NaN.
  __attribute__((always_inline)) double at(double s) const {
    const size_t k = upperFast(s);
    if (k == 0) return tau_.front();
    if (k == s_.size()) return tau_.back();
    return tau_[k - 1] + (s - s_[k - 1]) * slope_[k - 1];
  }
  // Largest tau over [lo, hi] (exact for the piecewise-linear function: attained at a knot or an end;
  // only the ends and the transfer function's own points can be maxima, tau being monotone between).
  double maxOver(double lo, double hi) const;
  // Smallest tau over [lo, hi] (likewise exact).
  double minOver(double lo, double hi) const;
  // True if tau is zero everywhere on [lo, hi] (the cell produces no particles: DESIGN.md section 9).
  bool zeroOver(double lo, double hi) const { return maxOver(lo, hi) <= 0.0; }
  // Index of the first knot with s_k > s (upper bound), in O(1).
  size_t upper(double s) const { return upperFast(s); }

  // A piece of the transfer function on which alpha is linear: tau(s) = -log1p(-alpha(s)) with
  // alpha(s) = alpha0 + (alpha1 - alpha0) (s - s0) / (s1 - s0), and the table within
  // `relative_error` * tau of it on [open0, open1]. Outside the points the end values continue as
  // constant pieces.
  struct Segment {
    double s0, s1;
    double alpha0, alpha1;
    double relative_error;  // bound of |table - tau| / tau on [open0, open1]
    // tau finite and smooth on the whole piece: not where alpha reaches 1 at one end (a piece of
    // constant alpha = 1 is, at the constant kOpaqueDepth)
    bool analytic;
    // Where tau is finite and smooth and the bound holds: the whole piece if it is analytic; on a
    // piece where alpha reaches 1 at an end, all of it but a sliver at that end (alpha above 1 - 1e-9,
    // and the table's last sub-pieces, whose chords miss the tolerance where bisection stops), the
    // bound then being the tolerance; empty (open0 > open1) if none.
    double open0, open1;
    // alpha at s by the expression above: the table's knots and exactTau both evaluate it so, so a
    // knot's value is exactTau's (a finite piece only).
    double alphaAt(double s) const { return alpha0 + (alpha1 - alpha0) * ((s - s0) / (s1 - s0)); }
  };
  // The piece containing all of [lo, hi] (lo < hi) on which tau is analytic over [lo, hi], if one
  // does: null if a point of the transfer function lies strictly inside, or [lo, hi] reaches where
  // alpha is 1 (a ramp to full opacity is analytic below its last sub-piece: a cell's range there
  // takes tau's polynomial, not the table's walk).
  const Segment* segmentOver(double lo, double hi) const;
  // The piece containing all of [lo, hi] (lo < hi), its ends included, if one does (null if a point of
  // the transfer function lies strictly inside): unlike segmentOver, also where alpha reaches 1.
  const Segment* pieceOver(double lo, double hi) const;
  // Every piece, in increasing s, covering (-inf, inf) (the outer ones constant).
  std::span<const Segment> segments() const { return segments_; }
  // The exact tau of a piece at s (what the table approximates), for tests and fits.
  static double exactTau(const Segment& seg, double s);
  // tau as a piecewise quartic with a proven error (tau_pieces.h), built with the table.
  const TauPieces& pieces() const { return *pieces_; }

 private:
  // Indices of the knots that are transfer-function points strictly inside (lo, hi).
  std::span<const uint32_t> pointsInside(double lo, double hi) const;
  __attribute__((always_inline)) size_t upperFast(double s) const {
    double f = (s - grid_lo_) * grid_inv_;
    if (!(f >= 0.0)) f = 0.0;  // also NaN
    if (f > grid_max_) f = grid_max_;
    const size_t cell = size_t(f);
    size_t k = grid_[cell];
    // Knots crowded into one cell (a narrow spike): binary search among them.
    if (grid_[cell + 1] - k > 8)
      k = size_t(std::upper_bound(s_.begin() + ptrdiff_t(k), s_.begin() + ptrdiff_t(grid_[cell + 1]), s) -
                 s_.begin());
    // Rounding of the cell index: correct in both directions, so the answer is always exact.
    while (k < s_.size() && s_[k] <= s) ++k;
    while (k > 0 && s_[k - 1] > s) --k;
    return k;
  }

  std::vector<double> s_, tau_, slope_;
  std::vector<Segment> segments_;      // in increasing s, covering (-inf, inf)
  std::vector<uint32_t> point_knots_;  // indices of knots that are transfer-function points
  std::vector<uint32_t> grid_;         // grid_[b] = upper(grid_lo_ + b / grid_inv_); last: knot count
  std::shared_ptr<const TauPieces> pieces_;
  double grid_lo_ = 0, grid_inv_ = 0, grid_max_ = 0;
};

}  // namespace tessera
