#include "compute/model/optical_depth_table.h"

#include <algorithm>
#include <cmath>

#include "common/base/error.h"
#include "compute/model/density.h"

namespace tessera {

namespace {

double depthOf(double alpha) {
  return std::min(opticalDepth(alpha), OpticalDepthTable::kOpaqueDepth);
}

// Appends the knots of one linear-opacity segment (a, alpha_a) -> (b, alpha_b), excluding a, including b,
// splitting until linear interpolation of tau is within tolerance (tau is convex in alpha).
void refine(double a, double alpha_a, double b, double alpha_b, double tol, int depth, std::vector<double>& s,
            std::vector<double>& tau) {
  const double m = 0.5 * (a + b), alpha_m = 0.5 * (alpha_a + alpha_b);
  const double exact = depthOf(alpha_m);
  const double linear = 0.5 * (depthOf(alpha_a) + depthOf(alpha_b));
  if (depth < 14 && std::abs(linear - exact) > tol * std::max(exact, 1e-3)) {
    refine(a, alpha_a, m, alpha_m, tol, depth + 1, s, tau);
    refine(m, alpha_m, b, alpha_b, tol, depth + 1, s, tau);
    return;
  }
  s.push_back(b);
  tau.push_back(depthOf(alpha_b));
}

}  // namespace

OpticalDepthTable::OpticalDepthTable(const TransferFunction& tf, double relative_tolerance) {
  const auto& pts = tf.opacity;
  TESSERA_CHECK(!pts.empty());
  s_.push_back(pts[0].s);
  tau_.push_back(depthOf(pts[0].alpha));
  for (size_t i = 1; i < pts.size(); ++i) {
    if (pts[i].s == pts[i - 1].s) {  // a jump: a second knot at the same s
      s_.push_back(pts[i].s);
      tau_.push_back(depthOf(pts[i].alpha));
    } else {
      refine(pts[i - 1].s, pts[i - 1].alpha, pts[i].s, pts[i].alpha, relative_tolerance, 0, s_, tau_);
    }
  }
}

size_t OpticalDepthTable::upper(double s) const {
  return size_t(std::upper_bound(s_.begin(), s_.end(), s) - s_.begin());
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

double OpticalDepthTable::maxOver(double lo, double hi) const {
  double m = std::max((*this)(lo), (*this)(hi));
  for (size_t k = upper(lo); k < s_.size() && s_[k] < hi; ++k) m = std::max(m, tau_[k]);
  // A jump exactly at lo contributes its left value too (the cell touches it).
  return m;
}

double OpticalDepthTable::minOver(double lo, double hi) const {
  double m = std::min((*this)(lo), (*this)(hi));
  for (size_t k = upper(lo); k < s_.size() && s_[k] < hi; ++k) m = std::min(m, tau_[k]);
  return m;
}

}  // namespace tessera
