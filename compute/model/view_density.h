// The particle density at a point of space for one view (eqs. 4-7 with each point's own pixel):
//   rho(x, s) = min(tau(s) / (A(x) dt), rho_max(x)),
// with A(x) the area one particle covers when projected (one sub-pixel of the pixel's footprint across
// the ray, View::pixelFootprint / L^2; density.h) and rho_max(x) = 1 / (8 r(x)^3), r = l(x) / (2L)
// (eqs. 5, 7). In optical-depth form rho = min(tau(s), cap(x)) / (A(x) dt) with cap = A dt rho_max.
//
// In an orthographic view both are constants. In perspective, with z the depth (at least the near
// plane's) and |d| the distance from the eye of the point seen on that depth:
//   1 / (A dt) = L^2 k^2 |d| / (z^3 dt),   rho_max = (L k / z)^3,   cap = L k dt / |d|
// (k = pixels per unit of view-plane coordinate / depth). The count integrates rho, the sampler
// follows it, and both need bounds over a cell: the closed forms give rigorous ones from the depth and
// distance ranges of the cell's corners.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/model/camera.h"

namespace tessera {

// rho at one point as a function of the optical depth tau.
struct PointDensity {
  double inv_area_dt = 0;  // 1 / (A dt): particles per unit volume per unit of tau
  double rho_max = 0;      // eq. 7
  double operator()(double tau) const { return std::min(tau * inv_area_dt, rho_max); }
  double cap() const { return rho_max / inv_area_dt; }  // tau_cap = A dt rho_max
};

// Bounds over a convex set (a cell inside the convex hull of its corners): lo <= value <= hi.
struct DensityBounds {
  double inv_lo = 0, inv_hi = 0;  // 1 / (A dt)
  double rho_max_lo = 0, rho_max_hi = 0;
  double cap_lo = 0, cap_hi = 0;      // tau_cap
  double depth_lo = 0, depth_hi = 0;  // z, at least the near plane's
  // The largest density any tau <= tau_max gives in the set.
  double maxDensity(double tau_max) const { return std::min(tau_max * inv_hi, rho_max_hi); }
};

class ViewDensity {
 public:
  ViewDensity(const View& view, int level, double dt);

  // Forced inline: the sampler calls it per candidate, and GCC kept it out of line.
  __attribute__((always_inline)) PointDensity at(const glm::dvec3& x) const {
    if (orthographic_) return ortho_;
    const glm::dvec3 d = x - eye_;
    const double z = glm::dot(d, forward_);
    // Behind the near plane the point is seen as on it (View::pixelFootprint): depth near, the same
    // distance from the view axis.
    const double lateral2 = std::max(0.0, glm::dot(d, d) - z * z);
    const double ze = std::max(z, near_);
    const double dist = std::sqrt(lateral2 + ze * ze);
    const double inv_z = 1.0 / ze, inv_z3 = inv_z * inv_z * inv_z;
    return {inv_scale_ * dist * inv_z3, rho_scale_ * inv_z3};
  }
  // Rigorous bounds over the convex hull of `points` (absolute coordinates).
  DensityBounds over(std::span<const glm::dvec3> points) const;
  // Only inv_hi and rho_max_hi of over(points), the same bits (the rejection sampler's bound needs no
  // more; the others cost the centroid, its radius, three roots and seven divisions): the other
  // members are left zero.
  DensityBounds overUpper(std::span<const glm::dvec3> points) const;
  // Rigorous bounds over the ball |x - center| <= radius (a cell inside its bounding sphere).
  DensityBounds overBall(const glm::dvec3& center, double radius) const;

  // Perspective: 1/(A dt) = K |x - eye| / z^3 at `center`, its gradient, and a bound on the spectral
  // norm of its Hessian over the ball (K = (L k)^2 / dt). With d = x - eye, n = d / |d|, F the view
  // axis: H = K [ (I - n n^T) / (|d| z^3) - 3 (n F^T + F n^T) / z^4 + 12 |d| F F^T / z^5 ], so
  // |H| <= K (1 / (z^3 |d|) + 6 / z^4 + 12 |d| / z^5), each term at its worst over the ball.
  // False if the ball reaches the near plane (where the weight has a kink).
  struct Expansion {
    double value = 0;
    glm::dvec3 gradient{0};
    double hessian = 0;
  };
  bool expand(const glm::dvec3& center, double radius, Expansion& out) const;
  // Orthographic: the density is the same function of tau everywhere (`at` of any point).
  bool uniform() const { return orthographic_; }
  int level() const { return level_; }
  double nearDistance() const { return near_; }
  double dt() const { return dt_; }

 private:
  DensityBounds perspectiveBounds(double ze_lo, double ze_hi, double lat_lo, double lat_hi) const;
  // Its upper bounds of 1/(A dt) and rho_max, into b, from the least depth and the largest distance
  // from the eye (distance(lat_hi, ze_hi)).
  void perspectiveUpper(double ze_lo, double dist_hi, DensityBounds& b) const;
  // The distance from the eye of a point at depth ze and distance lat from the view axis.
  static double distance(double lat, double ze) { return std::sqrt(lat * lat + ze * ze); }
  // The corners' sum (for their centroid), range of depths and largest squared distance from the view
  // axis.
  struct CornerRange {
    glm::dvec3 sum{0};
    double z_lo = INFINITY, z_hi = -INFINITY, lateral2_hi = 0;
  };
  CornerRange cornerRange(std::span<const glm::dvec3> points) const;
  // Bounds are widened by this relative amount so that round-off in `at` never exceeds them.
  static constexpr double kRoundOff = 1e-12;

  glm::dvec3 eye_, forward_;
  double k_ = 1;  // pixels per unit of view-plane coordinate / depth (per object unit, orthographic)
  double near_ = 0, dt_ = 1;
  double inv_scale_ = 1, rho_scale_ = 1;  // (L k)^2 / dt and (L k)^3, the perspective constants
  int level_ = 1;
  bool orthographic_ = false;
  PointDensity ortho_{};
};

// Inline: the frame's per-cell check uses three of the bounds, and the compiler drops the others' work.
inline DensityBounds ViewDensity::overBall(const glm::dvec3& center, double radius) const {
  DensityBounds b;
  const glm::dvec3 d = center - eye_;
  const double z = glm::dot(d, forward_);
  if (orthographic_) {
    b.inv_lo = b.inv_hi = ortho_.inv_area_dt;
    b.rho_max_lo = b.rho_max_hi = ortho_.rho_max;
    b.cap_lo = b.cap_hi = ortho_.cap();
    b.depth_lo = z - radius;
    b.depth_hi = z + radius;
    return b;
  }
  // Depth and the distance from the view axis are 1-Lipschitz: each within radius of the centre's.
  const double lateral = std::sqrt(std::max(0.0, glm::dot(d, d) - z * z));
  return perspectiveBounds(std::max(z - radius, near_), std::max(z + radius, near_),
                           std::max(0.0, lateral - radius), lateral + radius);
}

inline DensityBounds ViewDensity::perspectiveBounds(double ze_lo, double ze_hi, double lat_lo,
                                                    double lat_hi) const {
  // 1/(A dt) = (L k)^2 |d| / (z^3 dt), rho_max = (L k / z)^3, cap = L k dt / |d| (view_density.h), at
  // their worst over the depth range [ze_lo, ze_hi] and the distances from the view axis [lat_lo,
  // lat_hi]; widened by a few rounding errors so that they stay bounds.
  DensityBounds b;
  const double dist_lo = distance(lat_lo, ze_lo), dist_hi = distance(lat_hi, ze_hi);
  perspectiveUpper(ze_lo, dist_hi, b);
  const double lk = double(level_) * k_;
  const double lo = 1.0 - kRoundOff, hi = 1.0 + kRoundOff;
  const double z3_hi = ze_hi * ze_hi * ze_hi;
  b.inv_lo = lo * lk * lk * dist_lo / (z3_hi * dt_);
  b.rho_max_lo = lo * rho_scale_ / z3_hi;
  b.cap_lo = lo * lk * dt_ / dist_hi;
  b.cap_hi = hi * lk * dt_ / dist_lo;
  b.depth_lo = ze_lo;
  b.depth_hi = ze_hi;
  return b;
}

inline void ViewDensity::perspectiveUpper(double ze_lo, double dist_hi, DensityBounds& b) const {
  const double lk = double(level_) * k_;
  const double hi = 1.0 + kRoundOff;
  const double z3_lo = ze_lo * ze_lo * ze_lo;
  b.inv_hi = hi * lk * lk * dist_hi / (z3_lo * dt_);
  b.rho_max_hi = hi * rho_scale_ / z3_lo;
}

}  // namespace tessera
