// tau on one cell's scalar range as a polynomial with a proven error (the count of eq. 8 without
// subdivision: issue 8).
//
// Where the range [lo, hi] lies inside one piece of the transfer function (alpha linear in s,
// OpticalDepthTable::segmentOver), tau(s) = -ln(1 - alpha(s)) is analytic there; its Chebyshev
// interpolant P of degree n satisfies (the interpolation remainder with tau's derivatives
// tau^(k) = (k - 1)! m^k / (1 - alpha)^k, m = d alpha / ds, largest at the range's most opaque end)
//   |tau(s) - P(s)| <= 2 q^(n + 1) / (n + 1),   q = |m| (hi - lo) / (4 (1 - alpha_max)),
// and the table the sampler follows is within its relative tolerance of tau (`integralError` bounds
// the difference of their integrals). P of degree n composed with a trilinear field is a polynomial
// of degree n per parametric axis, which Gauss rules integrate exactly (cell_summary.cpp).
#pragma once

#include <array>

#include "compute/model/optical_depth_table.h"

namespace tessera {

struct TauPolynomial {
  double mid = 0, half = 1;   // P is a polynomial in t = (s - mid) / half, t in [-1, 1] on the range
  int degree = 0;             // at most kMaxDegree
  std::array<double, 5> c{};  // P(t) = sum_k c[k] t^k
  double cheb_error = 0;      // |tau(s) - P(s)| on [lo, hi], tau the exact optical depth
  double table_relative = 0;  // |tau_table(s) - tau(s)| <= table_relative * tau(s)

  static constexpr int kMaxDegree = 4;

  double operator()(double s) const {
    const double t = (s - mid) / half;
    double p = c[size_t(degree)];
    for (int k = degree - 1; k >= 0; --k) p = p * t + c[size_t(k)];
    return p;
  }
  // A bound on |integral of (tau_table(s) - P(s)) dV| over a region of volume `volume` where the
  // integral of P is `integral_p`: cheb V + rel * integral of tau, and the integral of tau is at most
  // integral_p + cheb V. The same bound holds with any non-negative weight in both integrals.
  double integralError(double volume, double integral_p) const {
    return cheb_error * volume * (1.0 + table_relative) + table_relative * std::abs(integral_p);
  }
};

// The degree-n Chebyshev interpolant (0 <= n <= kMaxDegree) of the piece's exact tau on [lo, hi]
// (lo < hi, inside the piece), with its error bounds.
TauPolynomial fitTau(const OpticalDepthTable::Segment& piece, double lo, double hi, int degree);

}  // namespace tessera
