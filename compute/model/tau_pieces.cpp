// Piecewise-quartic optical depth (see tau_pieces.h).
#include "compute/model/tau_pieces.h"

#include <algorithm>
#include <cmath>

#include "compute/model/gauss_rules.h"
#include "compute/model/tet_integral.h"

namespace tessera {

namespace {

// Bisection stops here: an interval this deep that still misses the tolerance makes no claim (the
// table's own walk is used there).
constexpr int kMaxDepth = 24;

}  // namespace

TauPieces::TauPieces(std::span<const OpticalDepthTable::Segment> segments) {
  for (const OpticalDepthTable::Segment& seg : segments) {
    if (!(seg.s1 > seg.s0)) continue;  // a step's zero-width piece
    if (!seg.analytic) {
      pieces_.push_back({seg.s0, seg.s1, TauPolynomial{}, INFINITY});
      continue;
    }
    if (!std::isfinite(seg.s0) || !std::isfinite(seg.s1) || seg.alpha0 == seg.alpha1) {
      // Constant: exact.
      TauPolynomial p;
      p.c[0] = OpticalDepthTable::exactTau(seg, std::isfinite(seg.s0) ? seg.s0 : seg.s1);
      pieces_.push_back({seg.s0, seg.s1, p, 0.0});
      continue;
    }
    addSegment(seg, seg.s0, seg.s1, 0);
  }
}

void TauPieces::addSegment(const OpticalDepthTable::Segment& seg, double lo, double hi, int depth) {
  const TauPolynomial p = fitTau(seg, lo, hi, TauPolynomial::kMaxDegree);
  const double tau_hi = std::max(OpticalDepthTable::exactTau(seg, lo), OpticalDepthTable::exactTau(seg, hi));
  if (p.cheb_error <= kRelativeError * tau_hi || depth >= kMaxDepth) {
    pieces_.push_back({lo, hi, p, p.cheb_error <= kRelativeError * tau_hi ? p.cheb_error : INFINITY});
    return;
  }
  const double mid = 0.5 * (lo + hi);
  addSegment(seg, lo, mid, depth + 1);
  addSegment(seg, mid, hi, depth + 1);
}

TauPieces::Mean TauPieces::tetMean(const double values[4]) const {
  double a[4] = {values[0], values[1], values[2], values[3]};
  std::sort(a, a + 4);
  // The first piece reaching a[0] (pieces are sorted and contiguous).
  auto it = std::lower_bound(pieces_.begin(), pieces_.end(), a[0],
                             [](const Piece& p, double s) { return p.s1 < s; });
  Mean m;
  if (it == pieces_.end()) return {0.0, INFINITY};
  if (!(a[3] > a[0])) {
    m.value = it->p(a[0]);
    m.error = it->error;
    return m;
  }
  // Intervals between the pieces' ends and the inner vertex values a1, a2: on each, one polynomial
  // and one quadratic of the level density.
  const LevelQuadratics f = levelQuadratics(a);
  double s = a[0];
  int part = 0;  // the level density's interval: [a[part], a[part + 1]]
  for (; it != pieces_.end() && s < a[3]; ++it) {
    if (!(it->error < INFINITY)) return {0.0, INFINITY};
    m.error = std::max(m.error, it->error);
    const double end = std::min(it->s1, a[3]);
    while (s < end) {
      while (part < 2 && !(s < a[part + 1])) ++part;
      const double e = std::min(end, a[part + 1]);
      const double w = e - s;
      double sum = 0;
      for (int q = 0; q < 4; ++q) {
        // 4 points: exact for the degree-6 product of a quartic and the quadratic level density.
        const double t = s + w * kGauss4.x[q];
        sum += kGauss4.w[q] * it->p(t) * f.at(part, t - a[part]);
      }
      m.value += w * sum;
      s = e;
    }
  }
  // The mean of P is within the largest piece error of the mean of tau (the density integrates to 1).
  m.value = std::max(m.value, 0.0);
  return m;
}

std::span<const TauPieces::Piece> TauPieces::over(double lo, double hi) const {
  const auto first =
      std::lower_bound(pieces_.begin(), pieces_.end(), lo, [](const Piece& p, double s) { return p.s1 < s; });
  auto last = first;
  while (last != pieces_.end() && (last->s0 < hi || last == first)) ++last;
  return {first, last};
}

double cappedTetMean(const OpticalDepthTable& tau, const double values[4], double cap, double relative) {
  const double lo = std::min({values[0], values[1], values[2], values[3]});
  const double hi = std::max({values[0], values[1], values[2], values[3]});
  // With few knots inside, the walk is as cheap as the pieces.
  if (hi > lo && tau.upper(hi) - tau.upper(lo) > kWalkKnots && tau.maxOver(lo, hi) <= cap) {
    const TauPieces::Mean m = tau.pieces().tetMean(values);
    if (m.error <= relative * m.value) return m.value;
  }
  return tetMean(values, PiecewiseLinear{tau.knots(), tau.values()}, cap);
}

}  // namespace tessera
