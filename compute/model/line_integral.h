// The count's integral (eq. 8) along one line of a trilinear cell.
//
// On a line along a parametric axis of a hexahedron or pyramid the scalar and the position are linear
// and det J is quadratic. With a weight 1/(A dt) linear along the line, the integrand is a polynomial
// of degree 4 between consecutive knots of the table's piecewise-linear tau (degree 7 on a piece of
// tau's quartics), which 4 Gauss points integrate exactly (the table's or the quartics' tau); with the view's
// own weight at each point (perspective, cells near the eye) the rule's remainder is that of a smooth factor
// (adaptive_count.cpp cuts the lines so that it stays near 1e-8). Integrating the line out leaves a function
// of the other two parametric coordinates that is continuous with its first derivatives across a
// transfer-function point (the kink of tau is integrated over), where a rule over the whole cube meets the
// kink itself (adaptive_count.h).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

#include <glm/vec4.hpp>

#include "compute/model/gauss_rules.h"
#include "compute/model/optical_depth_table.h"
#include "compute/model/tau_pieces.h"

namespace tessera {

// A cubic weight along a line: w(u) = p[0] + p[1] u + p[2] u^2 + p[3] u^3.
struct CubicWeight {
  std::array<double, 4> p;
  double operator()(double u) const { return p[0] + u * (p[1] + u * (p[2] + u * p[3])); }
  const std::array<double, 4>& coefficients() const { return p; }
};

// A weight that is a cubic polynomial in u and says so: its coefficients, of the type it returns (its
// own evaluation may round differently), for the closed form at an opaque end (below).
template <class W>
concept PolynomialWeight = requires(const W& w) {
  requires(std::tuple_size_v<std::remove_cvref_t<decltype(w.coefficients())>> == 4);
};

namespace detail {

// The integral over u in [0, h] of tau w on a piece g where alpha runs linearly to 1 at one end (not
// analytic): there 1 - alpha = k d with d the distance in s to the opaque end, so tau = -ln k - ln d,
// and along the line d = d0 + dd u. With t = d / d_far (d_far the line's far end), w a cubic in t and
// the integrals of t^i and -t^i ln t from t_near to 1 in closed form, exact for the exact tau (the
// table is within its tolerance of it, up to the sliver where 1 - alpha < 1e-9, whose volume is
// negligible; at d = 0 exactly the table says kOpaqueDepth, the exact tau is infinite, integrably).
// Taken where the line reaches within a quarter of its far end's distance, t_near <= 1/4: then the two
// terms are >= 0 (for w >= 0; no cancellation), and the table would walk its knots crowded towards the
// opaque end (some 300 of them for a ramp to 1 between s = 0.999 and 1). False otherwise (the walk is
// short there).
template <class W>
bool opaqueEndLine(const OpticalDepthTable::Segment& g, double s0, double s1, double h, const W& w,
                   decltype(w(0.0))& value) {
  using V = decltype(w(0.0));
  const bool rising = g.alpha1 > g.alpha0;  // opaque at g.s1
  const double k = (1.0 - (rising ? g.alpha0 : g.alpha1)) / (g.s1 - g.s0);
  const double d0 = rising ? g.s1 - s0 : s0 - g.s0, dd = rising ? -s1 : s1;
  const double dh = std::max(d0 + dd * h, 0.0);
  const double far = std::max(d0, dh), near = std::max(std::min(d0, dh), 0.0);
  if (!(far > 0) || !(near <= 0.25 * far)) return false;
  // u = a + b t, and w(u) = sum of q_i t^i (Horner's scheme on the polynomials).
  const double a = -d0 / dd, b = far / dd;
  const auto& p = w.coefficients();
  std::array<V, 4> q = {p[3], V(0), V(0), V(0)};
  for (int j = 2; j >= 0; --j) {
    for (int i = 3; i >= 1; --i) q[size_t(i)] = a * q[size_t(i)] + b * q[size_t(i - 1)];
    q[0] = a * q[0] + p[size_t(j)];
  }
  const double t0 = near / far, log_t0 = t0 > 0 ? std::log(t0) : 0.0;
  const double depth_far = std::max(-std::log(k * far), 0.0);  // tau at the far end (k d <= 1)
  V sum(0);
  double power = t0;  // t0^(i + 1)
  for (int i = 0; i < 4; ++i) {
    const double n = i + 1;
    const double integral = (1.0 - power) / n;                                         // of t^i
    const double log_integral = 1.0 / (n * n) + power * (log_t0 / n - 1.0 / (n * n));  // of -t^i ln t
    sum += (depth_far * integral + log_integral) * q[size_t(i)];
    power *= t0;
  }
  value = std::abs(b) * sum;
  return true;
}

// The integral a tolerance refers to: the value itself, or of several weights the first's.
inline double leading(double v) {
  return v;
}
inline double leading(const glm::dvec4& v) {
  return v.x;
}

// The 4-point rule for f(u) w(u) on [ua, ub] (either order), f given at the rule's points by `at`.
template <class F, class Weight>
auto gaussOn(double ua, double ub, F&& at, const Weight& w) {
  const double d = ub - ua;
  decltype(w(0.0)) sum(0);
  for (int q = 0; q < 4; ++q) sum += kGauss4.w[q] * at(q) * w(ua + kGauss4.x[q] * d);
  return std::abs(d) * sum;
}

// The table's min(tau, cap) walked piece by piece, a piece that crosses the cap cut there (exact for a
// cubic weight).
template <class Weight>
auto tableLine(const OpticalDepthTable& tau, double s0, double s1, double h, const Weight& w, double cap) {
  // f linear from fa at a to fb at b.
  auto linear = [&](double a, double b, double fa, double fb) {
    return gaussOn(
        a, b, [&](int q) { return fa + kGauss4.x[q] * (fb - fa); }, w);
  };
  auto capped = [&](double ua, double ub, double ta, double tb) {
    if (ta <= cap && tb <= cap) return linear(ua, ub, ta, tb);
    if (ta >= cap && tb >= cap) return linear(ua, ub, cap, cap);
    const double uc = ua + (cap - ta) / (tb - ta) * (ub - ua);
    return ta < cap ? linear(ua, uc, ta, cap) + linear(uc, ub, cap, cap)
                    : linear(ua, uc, cap, cap) + linear(uc, ub, cap, tb);
  };
  const double s_end = s0 + s1 * h;
  if (!(s_end != s0)) {
    const double t = std::min(tau.at(s0), cap);
    return linear(0.0, h, t, t);
  }
  const auto ks = tau.knots();
  const auto vs = tau.values();
  const auto ms = tau.slopes();
  const size_t n = ks.size();
  // The pieces in increasing s; u runs forwards (s1 > 0) or backwards.
  const bool forward = s1 > 0;
  const double lo = forward ? s0 : s_end, hi = forward ? s_end : s0;
  const double u_hi = forward ? h : 0.0, inv_s1 = 1.0 / s1;
  double sa = lo, ua = forward ? 0.0 : h;
  decltype(w(0.0)) total(0);
  for (size_t k = tau.upper(lo);; ++k) {
    const bool last = !(k < n && ks[k] < hi);
    const double sb = last ? hi : ks[k];
    // (Clamped: where s1 h is a few ulps of s0, rounding could put a knot's u outside the line.)
    const double ub = last ? u_hi : std::clamp((sb - s0) * inv_s1, 0.0, h);
    // tau on [sa, sb]: the piece from knot k - 1 (constant outside the knots), linear in u.
    double ta, tb;
    if (k == 0 || k == n) {
      ta = tb = vs[k == 0 ? 0 : n - 1];
    } else {
      ta = vs[k - 1] + (sa - ks[k - 1]) * ms[k - 1];
      tb = vs[k - 1] + (sb - ks[k - 1]) * ms[k - 1];
    }
    if (sb > sa) total += capped(ua, ub, ta, tb);
    if (last) break;
    sa = sb;
    ua = ub;
  }
  return total;
}

// The cubic through a weight's values at the 4 Chebyshev points of [0, h], for the closed form at an
// opaque end with a weight that is no polynomial (the view's own 1/(A dt) at each point of a line cut
// into parts along which the depth changes by at most a quarter: for z^-3 there the integral is within
// 1.1e-4 of the exact one, measured in line_integral_test, against the pieces' kPiecesRelative).
template <class W>
CubicWeight interpolatingCubic(const W& w, double h) {
  constexpr double kNodes[4] = {0.96193976625564337, 0.69134171618254489, 0.30865828381745511,
                                0.038060233744356631};  // (1 + cos((2i + 1) pi / 8)) / 2
  double u[4], f[4];
  for (int i = 0; i < 4; ++i) {
    u[i] = h * kNodes[i];
    f[i] = w(u[i]);
  }
  // Lagrange's basis polynomials expanded into monomials of u.
  std::array<double, 4> p = {0, 0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    double c[4] = {1, 0, 0, 0}, scale = f[i];  // the product of (u - u_j) over j != i
    for (int j = 0; j < 4; ++j) {
      if (j == i) continue;
      for (int k = 3; k >= 1; --k) c[k] = c[k - 1] - u[j] * c[k];
      c[0] = -u[j] * c[0];
      scale /= u[i] - u[j];
    }
    for (int k = 0; k < 4; ++k) p[size_t(k)] += scale * c[k];
  }
  return CubicWeight{p};
}

// The piecewise quartics: false where a piece makes no claim or their error bound (the largest piece
// error times the integral of w) exceeds kPiecesRelative of the value (of several weights: of the
// first's, which bounds the others' errors relative to it if |w_i| <= R w_0).
template <class Weight, class Value>
bool piecesLine(const TauPieces& pieces, double s0, double s1, double h, const Weight& w, Value& value) {
  const double s_end = s0 + s1 * h;
  const double lo = std::min(s0, s_end), hi = std::max(s0, s_end);
  const auto span = pieces.over(lo, hi);
  if (span.empty()) return false;
  const double inv_s1 = 1.0 / s1;
  double s = lo, error = 0;
  Value sum(0), w_integral(0);
  for (const TauPieces::Piece& piece : span) {
    if (!(piece.error < INFINITY)) return false;
    error = std::max(error, piece.error);
    const double end = std::min(piece.s1, hi);
    if (end > s) {
      // u and the polynomial's variable t are both linear along the piece; its coefficients past its
      // degree are zero (fitTau), so it is evaluated as a quartic.
      const TauPolynomial& p = piece.p;
      const double ua = std::clamp((s - s0) * inv_s1, 0.0, h), ub = std::clamp((end - s0) * inv_s1, 0.0, h);
      const double inv_half = 1.0 / p.half, ta = (s - p.mid) * inv_half, dt = (end - s) * inv_half;
      sum += gaussOn(
          ua, ub,
          [&](int q) {
            const double t = ta + dt * kGauss4.x[q];
            return p.c[0] + t * (p.c[1] + t * (p.c[2] + t * (p.c[3] + t * p.c[4])));
          },
          w);
      w_integral += gaussOn(
          ua, ub, [](int) { return 1.0; }, w);
    }
    s = end;
  }
  value = sum;
  return error * leading(w_integral) <= kPiecesRelative * leading(value);
}

}  // namespace detail

// The integral over u in [0, h] of min(tau(s0 + u s1), cap) w(u) for a weight w >= 0 there. Where the
// cap is reached, the table's (exact with a CubicWeight). Else across at most
// kWalkKnots knots the table's (right-continuous at a jump), exact to rounding with a CubicWeight;
// across more, on a piece reaching alpha = 1 with a PolynomialWeight, in closed form where the line
// comes near the opaque end (opaqueEndLine: exact for the exact tau); else from tau's piecewise quartics
// where their error bound is within kPiecesRelative of the value (then the bound against the exact tau,
// which the table approximates within its tolerance), else the table. Each piece is integrated on its own
// with positive weights, so a narrow spike keeps its relative precision. A weight may return several values
// (a glm::dvec4, the first >= 0): their integrals at once.
template <class Weight>
auto lineIntegral(const OpticalDepthTable& tau, double s0, double s1, double h, const Weight& w,
                  double cap = INFINITY) {
  const double s_end = s0 + s1 * h;
  const double lo = std::min(s0, s_end), hi = std::max(s0, s_end);
  if (cap < INFINITY && tau.maxOver(lo, hi) > cap) return detail::tableLine(tau, s0, s1, h, w, cap);
  decltype(w(0.0)) value(0);
  if (hi > lo && tau.upper(hi) - tau.upper(lo) > kWalkKnots) {
    const OpticalDepthTable::Segment* piece = tau.pieceOver(lo, hi);
    if (piece && !piece->analytic) {
      if constexpr (PolynomialWeight<Weight>) {
        if (detail::opaqueEndLine(*piece, s0, s1, h, w, value)) return value;
      } else if constexpr (std::is_same_v<decltype(w(0.0)), double>) {
        if (detail::opaqueEndLine(*piece, s0, s1, h, detail::interpolatingCubic(w, h), value)) return value;
      }
    }
    if (detail::piecesLine(tau.pieces(), s0, s1, h, w, value)) return value;
  }
  return detail::tableLine(tau, s0, s1, h, w, INFINITY);
}

}  // namespace tessera
