#include "compute/model/optical_depth_table.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/base/error.h"
#include "compute/model/density.h"
#include "compute/model/tau_pieces.h"

namespace tessera {

namespace {

// The analytic part of a piece rising to full opacity ends where 1 - alpha = kOpaqueGap: there alpha's
// rounding (1e-16) is 1e-7 of 1 - alpha, so exact and tabled tau keep 8 digits (tau <= 20.8).
constexpr double kOpaqueGap = 1e-9;

double depthOf(double alpha) {
  return std::min(opticalDepth(alpha), OpticalDepthTable::kOpaqueDepth);
}

// A proven bound on |chord - tau| / tau over a piece where alpha runs linearly between a and b
// (alpha < 1). tau = -log1p(-alpha) is convex and increasing in alpha, and the chord in s is the
// chord in alpha. With lo < hi the alpha range: the chord's largest excess over tau is at
// alpha* = 1 - 1 / m (tau' = m, the chord's slope), and tau >= tau(lo) > 0 on the piece; for lo = 0,
// chord / tau = m alpha / tau(alpha) decreases in alpha (tau(alpha) / alpha increases), so its
// supremum is its limit m as alpha -> 0 (tau'(0) = 1). A factor 1.01 covers the rounding here.
double chordRelativeError(double a, double b) {
  const double lo = std::min(a, b), hi = std::max(a, b);
  if (!(hi > lo)) return 0.0;
  const double tlo = opticalDepth(lo), thi = opticalDepth(hi);
  const double m = (thi - tlo) / (hi - lo);
  if (lo <= 0.0) return 1.01 * std::max(0.0, m - 1.0) + 1e-15;
  const double at = std::clamp(1.0 - 1.0 / m, lo, hi);
  const double excess = tlo + m * (at - lo) - opticalDepth(at);
  return 1.01 * std::max(0.0, excess) / tlo + 1e-15;
}

// The bounds of a piece's sub-pieces: the largest within the tolerance, and the span of those above it
// (where alpha reaches 1: the last sub-pieces before that end, cut at the depth limit), if any.
struct Refined {
  double within_max = 0.0;
  double above_lo = INFINITY, above_hi = -INFINITY;
};

// Appends the knots of one linear-opacity piece (a, alpha_a) -> (b, alpha_b), excluding a, including
// b, bisecting until the chord's proven relative error is within `tol` (or the depth limit, where
// alpha reaches 1). Returns the largest bound of the sub-pieces; `out` collects them.
double refine(const OpticalDepthTable::Segment& piece, double a, double alpha_a, double b, double alpha_b,
              double tol, int depth, std::vector<double>& s, std::vector<double>& tau, Refined& out) {
  const bool finite = alpha_a < 1.0 && alpha_b < 1.0;
  // Opaque at both ends (alpha linear, so all through): tau is the constant kOpaqueDepth, exactly the
  // chord. Bisecting it would double the knots at every level.
  if (alpha_a >= 1.0 && alpha_b >= 1.0) {
    s.push_back(b);
    tau.push_back(depthOf(alpha_b));
    return 0.0;
  }
  const double err = finite ? chordRelativeError(alpha_a, alpha_b) : INFINITY;
  const double m = 0.5 * (a + b);
  if (err > tol && depth < 48 && m > a && m < b) {
    // Alpha at the knot as stored (m rounded), as exactTau takes it: the knot's value is then exactTau's,
    // whatever the piece's offset (the mean of the ends' alphas is alpha at the unrounded midpoint, up
    // to ulp(m) |d alpha / ds| off: 30 times the tolerance on a ramp of width 1e-6 at s = 1).
    const double alpha_m = piece.alphaAt(m);
    const double e1 = refine(piece, a, alpha_a, m, alpha_m, tol, depth + 1, s, tau, out);
    const double e2 = refine(piece, m, alpha_m, b, alpha_b, tol, depth + 1, s, tau, out);
    return std::max(e1, e2);
  }
  s.push_back(b);
  tau.push_back(depthOf(alpha_b));
  if (err <= tol) {
    out.within_max = std::max(out.within_max, err);
  } else {
    out.above_lo = std::min(out.above_lo, a);
    out.above_hi = std::max(out.above_hi, b);
  }
  return err;
}

}  // namespace

OpticalDepthTable::OpticalDepthTable(const TransferFunction& tf, double relative_tolerance) {
  const auto& pts = tf.opacity;
  TESSERA_CHECK(!pts.empty());
  constexpr double inf = std::numeric_limits<double>::infinity();
  auto constant = [&](double s0, double s1, double alpha) {
    return Segment{s0, s1, alpha, alpha, 0.0, true, s0, s1};
  };
  s_.push_back(pts[0].s);
  tau_.push_back(depthOf(pts[0].alpha));
  point_knots_.push_back(0);
  segments_.push_back(constant(-inf, pts[0].s, pts[0].alpha));
  for (size_t i = 1; i < pts.size(); ++i) {
    if (pts[i].s == pts[i - 1].s) {  // a jump: a second knot at the same s
      s_.push_back(pts[i].s);
      tau_.push_back(depthOf(pts[i].alpha));
    } else {
      const double s0 = pts[i - 1].s, s1 = pts[i].s, a0 = pts[i - 1].alpha, a1 = pts[i].alpha;
      Refined r;
      const Segment line{s0, s1, a0, a1, 0.0, false, s0, s1};  // the piece's alpha, for refine
      const double err = refine(line, s0, a0, s1, a1, relative_tolerance, 0, s_, tau_, r);
      const bool analytic = a0 < 1.0 && a1 < 1.0;
      if (analytic) {
        segments_.push_back({s0, s1, a0, a1, err, true, s0, s1});
      } else if (a0 == 1.0 && a1 == 1.0) {
        segments_.push_back(constant(s0, s1, 1.0));
      } else {
        // Alpha reaches 1 at one end: the tolerance holds from the other end up to the first sub-piece
        // above it (those at the opaque end, cut at the depth limit; the last one has no bound at all),
        // and tau in double precision only where 1 - alpha keeps its digits: up to 1 - kOpaqueGap.
        Segment g{s0, s1, a0, a1, r.within_max, false, INFINITY, -INFINITY};
        const double gap = (s1 - s0) * (kOpaqueGap / std::abs(a1 - a0));  // s from where alpha >= 1 - gap
        if (a1 == 1.0 && r.above_lo > s0) g.open0 = s0, g.open1 = std::min(r.above_lo, s1 - gap);
        if (a0 == 1.0 && r.above_hi < s1) g.open0 = std::max(r.above_hi, s0 + gap), g.open1 = s1;
        segments_.push_back(g);
      }
    }
    point_knots_.push_back(uint32_t(s_.size() - 1));
  }
  segments_.push_back(constant(pts.back().s, inf, pts.back().alpha));
  slope_.assign(s_.size(), 0.0);
  for (size_t k = 0; k + 1 < s_.size(); ++k)
    if (s_[k + 1] > s_[k]) slope_[k] = (tau_[k + 1] - tau_[k]) / (s_[k + 1] - s_[k]);
  // The lookup grid: 4 cells per knot over [first, last] knot; each holds upper() of its left end, so
  // a lookup scans at most a few knots (upperFast corrects in both directions, so rounding in the
  // cell index cannot give a wrong answer).
  const double first = s_.front(), last = s_.back();
  const size_t cells = std::max<size_t>(1, 4 * s_.size());
  grid_lo_ = first;
  grid_inv_ = last > first ? double(cells) / (last - first) : 0.0;
  grid_max_ = double(cells - 1);
  grid_.resize(cells + 1);
  grid_[cells] = uint32_t(s_.size());
  for (size_t b = 0; b < cells; ++b) {
    const double at = last > first ? first + double(b) / grid_inv_ : first;
    grid_[b] = uint32_t(std::upper_bound(s_.begin(), s_.end(), at) - s_.begin());
  }
  pieces_ = std::make_shared<const TauPieces>(segments_);
}

double OpticalDepthTable::operator()(double s) const {
  const size_t k = upper(s);
  if (k == 0) return tau_.front();
  if (k == s_.size()) return tau_.back();
  const double s0 = s_[k - 1], s1 = s_[k];
  // s0 < s1 here: at a jump (equal knots) upper() skips past both, giving the right-hand value.
  const double t = (s - s0) / (s1 - s0);
  return tau_[k - 1] + t * (tau_[k] - tau_[k - 1]);
}

std::span<const uint32_t> OpticalDepthTable::pointsInside(double lo, double hi) const {
  // The transfer-function points strictly inside (lo, hi): point_knots_ is ordered by s.
  auto below = [this](uint32_t k, double s) { return s_[k] <= s; };
  const auto first = std::lower_bound(point_knots_.begin(), point_knots_.end(), lo, below);
  auto last = first;
  while (last != point_knots_.end() && s_[*last] < hi) ++last;
  return {point_knots_.data() + (first - point_knots_.begin()), size_t(last - first)};
}

double OpticalDepthTable::maxOver(double lo, double hi) const {
  double m = std::max((*this)(lo), (*this)(hi));
  for (const uint32_t k : pointsInside(lo, hi)) {
    m = std::max(m, tau_[k]);
    if (k > 0 && s_[k - 1] == s_[k]) m = std::max(m, tau_[k - 1]);  // the jump's other value
  }
  return m;
}

double OpticalDepthTable::minOver(double lo, double hi) const {
  double m = std::min((*this)(lo), (*this)(hi));
  for (const uint32_t k : pointsInside(lo, hi)) {
    m = std::min(m, tau_[k]);
    if (k > 0 && s_[k - 1] == s_[k]) m = std::min(m, tau_[k - 1]);
  }
  return m;
}

const OpticalDepthTable::Segment* OpticalDepthTable::segmentOver(double lo, double hi) const {
  // A constant range is left to the table itself: on a step point the table takes the right-hand
  // value, which a piece ending there does not describe (for lo < hi that point has no volume).
  const Segment* piece = pieceOver(lo, hi);
  return piece && lo >= piece->open0 && hi <= piece->open1 ? piece : nullptr;
}

const OpticalDepthTable::Segment* OpticalDepthTable::pieceOver(double lo, double hi) const {
  if (!(lo < hi)) return nullptr;
  // The first piece ending at or after hi; [lo, hi] must start inside it too.
  const auto it = std::lower_bound(segments_.begin(), segments_.end(), hi,
                                   [](const Segment& g, double s) { return g.s1 < s; });
  if (it == segments_.end() || !(lo >= it->s0)) return nullptr;
  return &*it;
}

double OpticalDepthTable::exactTau(const Segment& g, double s) {
  if (g.alpha0 == g.alpha1 || !(g.s1 > g.s0) || !std::isfinite(g.s0) || !std::isfinite(g.s1))
    return depthOf(g.alpha0);
  return depthOf(g.alphaAt(s));
}

}  // namespace tessera
