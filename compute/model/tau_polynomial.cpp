#include "compute/model/tau_polynomial.h"

#include <algorithm>
#include <cmath>

namespace tessera {

TauPolynomial fitTau(const OpticalDepthTable::Segment& piece, double lo, double hi, int degree) {
  TauPolynomial p;
  p.degree = std::clamp(degree, 0, TauPolynomial::kMaxDegree);
  p.mid = 0.5 * (lo + hi);
  p.half = 0.5 * (hi - lo);
  p.table_relative = piece.relative_error;
  const bool constant = piece.alpha0 == piece.alpha1 || !std::isfinite(piece.s0) || !std::isfinite(piece.s1);
  if (constant || !(p.half > 0)) {
    p.degree = 0;
    p.c[0] = OpticalDepthTable::exactTau(piece, p.mid);
    return p;
  }
  // Chebyshev nodes t_i = cos((2i + 1) pi / (2n + 2)); coefficients a_k = 2/(n+1) sum f_i T_k(t_i)
  // (a_0 halved), then T_k expanded into monomials.
  const int n = p.degree;
  // cos((2i + 1) pi / (2n + 2)) for n = 0 .. 4.
  static constexpr double kNodes[5][5] = {
      {6.123233995736766e-17},
      {0.7071067811865476, -0.7071067811865475},
      {0.8660254037844387, 6.123233995736766e-17, -0.8660254037844387},
      {0.9238795325112867, 0.38268343236508984, -0.3826834323650897, -0.9238795325112867},
      {0.9510565162951535, 0.5877852522924731, 6.123233995736766e-17, -0.587785252292473,
       -0.9510565162951535}};
  double f[TauPolynomial::kMaxDegree + 1], t[TauPolynomial::kMaxDegree + 1];
  for (int i = 0; i <= n; ++i) {
    t[i] = kNodes[n][i];
    f[i] = OpticalDepthTable::exactTau(piece, p.mid + p.half * t[i]);
  }
  double a[TauPolynomial::kMaxDegree + 1] = {};
  for (int i = 0; i <= n; ++i) {
    // T_k(t_i) by the recurrence T_(k+1) = 2 t T_k - T_(k-1).
    double t0 = 1.0, t1 = t[i];
    a[0] += f[i];
    for (int k = 1; k <= n; ++k) {
      a[k] += f[i] * t1;
      const double t2 = 2.0 * t[i] * t1 - t0;
      t0 = t1;
      t1 = t2;
    }
  }
  for (int k = 0; k <= n; ++k) a[k] *= 2.0 / (n + 1);
  a[0] *= 0.5;
  // Monomial coefficients of T_0 .. T_4.
  constexpr double kT[5][5] = {
      {1, 0, 0, 0, 0}, {0, 1, 0, 0, 0}, {-1, 0, 2, 0, 0}, {0, -3, 0, 4, 0}, {1, 0, -8, 0, 8}};
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= k; ++j) p.c[size_t(j)] += a[k] * kT[k][j];
  // The interpolation error: tau^(n+1) = n! m^(n+1) / (1 - alpha)^(n+1) in s.
  const double m = (piece.alpha1 - piece.alpha0) / (piece.s1 - piece.s0);
  const double alpha_max = std::clamp(std::max(piece.alphaAt(lo), piece.alphaAt(hi)), 0.0, 1.0);
  const double q = std::abs(m) * (hi - lo) / (4.0 * (1.0 - alpha_max));
  // Rounding in the fit and in evaluating P (a few ulps of the largest value) on top.
  double size = 0;
  for (int i = 0; i <= n; ++i) size += std::abs(f[i]) + std::abs(p.c[size_t(i)]);
  p.cheb_error = 2.0 * std::pow(q, n + 1) / (n + 1) + 1e-13 * size;
  if (!std::isfinite(p.cheb_error)) p.cheb_error = INFINITY;
  return p;
}

}  // namespace tessera
