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
      // Alpha reaches 1 at an end: tau is analytic on [open0, open1], the rest has no claim.
      if (!(seg.open0 <= seg.open1)) {
        addUnclaimed(seg, seg.s0, seg.s1);
        continue;
      }
      if (seg.open0 > seg.s0) addUnclaimed(seg, seg.s0, seg.open0);
      if (seg.open1 > seg.open0) addSegment(seg, seg.open0, seg.open1, 0);
      if (seg.open1 < seg.s1) addUnclaimed(seg, seg.open1, seg.s1);
      continue;
    }
    if (!std::isfinite(seg.s0) || !std::isfinite(seg.s1) || seg.alpha0 == seg.alpha1) {
      // Constant: exact.
      TauPolynomial p;
      p.c[0] = OpticalDepthTable::exactTau(seg, std::isfinite(seg.s0) ? seg.s0 : seg.s1);
      pieces_.push_back({seg.s0, seg.s1, p, 0.0, p.c[0], p.c[0], seg});
      continue;
    }
    addSegment(seg, seg.s0, seg.s1, 0);
  }
}

void TauPieces::addSegment(const OpticalDepthTable::Segment& seg, double lo, double hi, int depth) {
  const TauPolynomial p = fitTau(seg, lo, hi, TauPolynomial::kMaxDegree);
  const double tau0 = OpticalDepthTable::exactTau(seg, lo), tau1 = OpticalDepthTable::exactTau(seg, hi);
  const double tau_hi = std::max(tau0, tau1);
  if (p.cheb_error <= kRelativeError * tau_hi || depth >= kMaxDepth) {
    pieces_.push_back({lo, hi, p, p.cheb_error <= kRelativeError * tau_hi ? p.cheb_error : INFINITY,
                       std::min(tau0, tau1), tau_hi, seg});
    return;
  }
  const double mid = 0.5 * (lo + hi);
  addSegment(seg, lo, mid, depth + 1);
  addSegment(seg, mid, hi, depth + 1);
}

void TauPieces::addUnclaimed(const OpticalDepthTable::Segment& seg, double lo, double hi) {
  const double tau_lo = OpticalDepthTable::exactTau(seg, seg.alpha0 < seg.alpha1 ? lo : hi);
  pieces_.push_back({lo, hi, TauPolynomial{}, INFINITY, tau_lo, OpticalDepthTable::kOpaqueDepth, seg});
}

TauPieces::Mean TauPieces::tetMean(const double values[4], double cap) const {
  double a[4] = {values[0], values[1], values[2], values[3]};
  std::sort(a, a + 4);
  // The first piece reaching a[0] (pieces are sorted and contiguous).
  auto it = std::lower_bound(pieces_.begin(), pieces_.end(), a[0],
                             [](const Piece& p, double s) { return p.s1 < s; });
  Mean m;
  if (it == pieces_.end()) return {0.0, INFINITY};
  if (!(a[3] > a[0])) {
    if (it->tau_lo >= cap) return {cap, 0.0};
    m.value = std::min(it->p(a[0]), cap);
    m.error = it->error;
    return m;
  }
  // Intervals between the pieces' ends, the inner vertex values a1, a2 and the cap's crossing: on each,
  // one polynomial (or the cap) and one quadratic of the level density.
  const LevelQuadratics f = levelQuadratics(a);
  int part = 0;  // the level density's interval: [a[part], a[part + 1]]
  auto integrate = [&](double s, double end, auto&& value) {
    while (s < end) {
      while (part < 2 && !(s < a[part + 1])) ++part;
      const double e = std::min(end, a[part + 1]);
      const double w = e - s;
      double sum = 0;
      for (int q = 0; q < 4; ++q) {
        // 4 points: exact for the degree-6 product of a quartic and the quadratic level density.
        const double t = s + w * kGauss4.x[q];
        sum += kGauss4.w[q] * value(t) * f.at(part, t - a[part]);
      }
      m.value += w * sum;
      s = e;
    }
  };
  // Consecutive parts at or above the cap are integrated as one (a ramp to alpha = 1 grades its pieces
  // towards the opaque end, all of them above a cap there): `run` is where the open one starts.
  double run = NAN;
  auto flushRun = [&](double to) {
    if (!std::isnan(run)) integrate(run, to, [cap](double) { return cap; });
    run = NAN;
  };
  auto atCap = [&](double from, double to) {
    if (to > from && std::isnan(run)) run = from;
  };
  double s = a[0];
  for (; it != pieces_.end() && s < a[3]; ++it) {
    const double end = std::min(it->s1, a[3]);
    if (!(end > s)) continue;  // a piece ending where the range starts
    if (it->tau_lo >= cap) {   // at or above the cap throughout: exact
      atCap(s, end);
      s = end;
      continue;
    }
    if (!(it->error < INFINITY)) return {0.0, INFINITY};
    const Piece& piece = *it;
    // The part below the cap, [below0, below1]: its polynomial's error counts (the rest is exact).
    double below0 = s, below1 = end;
    if (it->tau_hi > cap) {
      // Crossed inside: tau = cap where alpha = 1 - e^-cap (alpha is linear on the segment).
      const OpticalDepthTable::Segment& g = it->segment;
      const double alpha_cap = -std::expm1(-cap);
      const double sc =
          std::clamp(g.s0 + (alpha_cap - g.alpha0) / (g.alpha1 - g.alpha0) * (g.s1 - g.s0), s, end);
      (g.alpha1 > g.alpha0 ? below1 : below0) = sc;
    }
    atCap(s, below0);
    if (below1 > below0) {
      flushRun(below0);
      m.error = std::max(m.error, it->error);
      integrate(below0, below1, [&piece](double t) { return piece.p(t); });
    }
    atCap(below1, end);
    s = end;
  }
  flushRun(s);
  // The mean of P is within the largest piece error of the mean of tau (the density integrates to 1),
  // and min(., cap) does not increase the difference.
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
  if (hi > lo && tau.upper(hi) - tau.upper(lo) > kWalkKnots) {
    const TauPieces::Mean m = tau.pieces().tetMean(values, cap);
    if (m.error <= relative * m.value) return m.value;
  }
  return tetMean(values, PiecewiseLinear{tau.knots(), tau.values()}, cap);
}

}  // namespace tessera
