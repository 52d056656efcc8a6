#include "compute/model/line_integral.h"

#include <cmath>

#include "compute/model/gauss_rules.h"
#include "compute/model/tau_pieces.h"

namespace tessera {

double tableLineIntegral(const OpticalDepthTable& tau, double s0, double s1, double h,
                         const std::array<double, 4>& p) {
  auto weight = [&](double u) { return p[0] + u * (p[1] + u * (p[2] + u * p[3])); };
  // The 3-point rule on [ua, ub] for tau linear from ta to tb there (exact for degree 5).
  auto piece = [&](double ua, double ub, double ta, double tb) {
    const double d = ub - ua;
    double sum = 0;
    for (int i = 0; i < 3; ++i)
      sum += kGauss3.w[i] * (ta + kGauss3.x[i] * (tb - ta)) * weight(ua + kGauss3.x[i] * d);
    return std::abs(d) * sum;
  };
  const double s_end = s0 + s1 * h;
  if (!(s_end != s0)) return piece(0.0, h, tau.at(s0), tau.at(s0));
  const auto ks = tau.knots();
  const auto vs = tau.values();
  const auto ms = tau.slopes();
  const size_t n = ks.size();
  // The pieces in increasing s; u runs forwards (s1 > 0) or backwards.
  const bool forward = s1 > 0;
  const double lo = forward ? s0 : s_end, hi = forward ? s_end : s0;
  const double u_hi = forward ? h : 0.0, inv_s1 = 1.0 / s1;
  double sa = lo, ua = forward ? 0.0 : h;
  double total = 0;
  for (size_t k = tau.upper(lo);; ++k) {
    const bool last = !(k < n && ks[k] < hi);
    const double sb = last ? hi : ks[k];
    const double ub = last ? u_hi : (sb - s0) * inv_s1;
    // tau on [sa, sb]: the piece from knot k - 1 (constant outside the knots).
    double ta, tb;
    if (k == 0 || k == n) {
      ta = tb = vs[k == 0 ? 0 : n - 1];
    } else {
      ta = vs[k - 1] + (sa - ks[k - 1]) * ms[k - 1];
      tb = vs[k - 1] + (sb - ks[k - 1]) * ms[k - 1];
    }
    if (sb > sa) total += piece(ua, ub, ta, tb);
    if (last) break;
    sa = sb;
    ua = ub;
  }
  return total;
}

double lineIntegral(const OpticalDepthTable& tau, double s0, double s1, double h,
                    const std::array<double, 4>& p) {
  // Across more than a few knots the pieces are cheaper, where their error is small enough.
  const double s_end = s0 + s1 * h;
  const double lo = std::min(s0, s_end), hi = std::max(s0, s_end);
  if (tau.upper(hi) - tau.upper(lo) > kWalkKnots) {
    const TauPieces::Mean m = tau.pieces().lineIntegral(s0, s1, h, p);
    if (m.error <= kPiecesRelative * m.value) return m.value;
  }
  return tableLineIntegral(tau, s0, s1, h, p);
}

}  // namespace tessera
