// The transfer function's optical depth tau(s) = -ln(1 - alpha(s)) as a piecewise-linear function of
// the scalar, with knots fine enough that linear interpolation is accurate to a relative tolerance.
//
// Per-cell particle counts (eq. 8) integrate min(tau(s), tau_max) exactly for this piecewise-linear
// representation (see tet_integral.h), so a step or a spike narrower than a cell's scalar range is
// counted from its real width, not from the cell-average opacity.
#pragma once

#include <span>
#include <vector>

#include "common/model/transfer_function.h"

namespace tessera {

class OpticalDepthTable {
 public:
  // Optical depth used where alpha = 1: opacity 1 - e^-40, indistinguishable from 1 in 8-bit output.
  // (The density clamp of eq. 7 usually caps it far lower.)
  static constexpr double kOpaqueDepth = 40.0;

  // `relative_tolerance`: bound on |tau_linear - tau| / max(tau, 1e-3) at segment midpoints.
  explicit OpticalDepthTable(const TransferFunction& tf, double relative_tolerance = 1e-3);

  // Knots in increasing s; equal consecutive knots mean a jump (a step in the transfer function).
  std::span<const double> knots() const { return s_; }
  std::span<const double> values() const { return tau_; }

  // tau at s: the right-hand value at a jump; end values outside the knots.
  double operator()(double s) const;
  // Largest tau over [lo, hi] (exact for the piecewise-linear function: attained at a knot or an end).
  double maxOver(double lo, double hi) const;
  // Smallest tau over [lo, hi] (likewise exact).
  double minOver(double lo, double hi) const;
  // True if tau is zero everywhere on [lo, hi] (the cell produces no particles: DESIGN.md section 9).
  bool zeroOver(double lo, double hi) const { return maxOver(lo, hi) <= 0.0; }
  // Index of the first knot with s_k > s (upper bound).
  size_t upper(double s) const;

 private:
  std::vector<double> s_, tau_;
};

}  // namespace tessera
