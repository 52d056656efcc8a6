// The view-dependent particle density (see view_density.h).
#include "compute/model/view_density.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "common/base/error.h"
#include "compute/model/density.h"

namespace tessera {

namespace {
// Bounds are widened by this relative amount so that round-off in `at` never exceeds them.
constexpr double kRoundOff = 1e-12;
}  // namespace

ViewDensity::ViewDensity(const View& view, int level, double dt)
    : eye_(view.eye()),
      forward_(view.forward()),
      near_(view.nearDistance()),
      dt_(dt),
      level_(level),
      orthographic_(view.orthographic()) {
  TESSERA_CHECK(level >= 1 && dt > 0);
  // pixelLength(z) = z / k in perspective, 1 / k in orthographic views.
  k_ = 1.0 / view.pixelLength(1.0);
  const double lk = double(level) * k_;
  inv_scale_ = lk * lk / dt;
  rho_scale_ = lk * lk * lk;
  if (orthographic_) {
    // A = l^2 / L^2 with l = 1 / k; rho_max = (L / l)^3 (eqs. 5-7 with the sub-pixel cross-section).
    const double l = 1.0 / k_;
    const double area = particleCrossSection(l, level);
    ortho_ = {1.0 / (area * dt), maxDensity(particleRadius(l, level))};
  }
}

DensityBounds ViewDensity::over(std::span<const glm::dvec3> points) const {
  DensityBounds b;
  // Depth is linear: its range over the hull is the corners' range. The distance from the view axis
  // is convex: its maximum over the hull is a corner's; its minimum is at least the centroid's minus
  // the largest distance of a corner from the centroid (the distance is 1-Lipschitz).
  glm::dvec3 centroid(0);
  double z_lo = INFINITY, z_hi = -INFINITY;
  for (const glm::dvec3& p : points) {
    centroid += p;
    const double z = glm::dot(p - eye_, forward_);
    z_lo = std::min(z_lo, z);
    z_hi = std::max(z_hi, z);
  }
  centroid /= double(points.size());
  if (orthographic_) {
    b.inv_lo = b.inv_hi = ortho_.inv_area_dt;
    b.rho_max_lo = b.rho_max_hi = ortho_.rho_max;
    b.cap_lo = b.cap_hi = ortho_.cap();
    b.depth_lo = z_lo;
    b.depth_hi = z_hi;
    return b;
  }
  auto lateral = [&](const glm::dvec3& p) {
    const glm::dvec3 d = p - eye_;
    const double z = glm::dot(d, forward_);
    return std::sqrt(std::max(0.0, glm::dot(d, d) - z * z));
  };
  double lat_hi = 0, radius = 0;
  for (const glm::dvec3& p : points) {
    lat_hi = std::max(lat_hi, lateral(p));
    radius = std::max(radius, glm::length(p - centroid));
  }
  const double lat_lo = std::max(0.0, lateral(centroid) - radius);
  return perspectiveBounds(std::max(z_lo, near_), std::max(z_hi, near_), lat_lo, lat_hi);
}

DensityBounds ViewDensity::overBall(const glm::dvec3& center, double radius) const {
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

DensityBounds ViewDensity::perspectiveBounds(double ze_lo, double ze_hi, double lat_lo, double lat_hi) const {
  // 1/(A dt) = (L k)^2 |d| / (z^3 dt), rho_max = (L k / z)^3, cap = L k dt / |d| (view_density.h), at
  // their worst over the depth range [ze_lo, ze_hi] and the distances from the view axis [lat_lo,
  // lat_hi]; widened by a few rounding errors so that they stay bounds.
  DensityBounds b;
  const double dist_lo = std::sqrt(lat_lo * lat_lo + ze_lo * ze_lo);
  const double dist_hi = std::sqrt(lat_hi * lat_hi + ze_hi * ze_hi);
  const double lk = double(level_) * k_;
  const double lo = 1.0 - kRoundOff, hi = 1.0 + kRoundOff;
  const double z3_lo = ze_lo * ze_lo * ze_lo, z3_hi = ze_hi * ze_hi * ze_hi;
  b.inv_lo = lo * lk * lk * dist_lo / (z3_hi * dt_);
  b.inv_hi = hi * lk * lk * dist_hi / (z3_lo * dt_);
  b.rho_max_lo = lo * rho_scale_ / z3_hi;
  b.rho_max_hi = hi * rho_scale_ / z3_lo;
  b.cap_lo = lo * lk * dt_ / dist_hi;
  b.cap_hi = hi * lk * dt_ / dist_lo;
  b.depth_lo = ze_lo;
  b.depth_hi = ze_hi;
  return b;
}

bool ViewDensity::expand(const glm::dvec3& center, double radius, Expansion& out) const {
  const glm::dvec3 d = center - eye_;
  const double z = glm::dot(d, forward_);
  const double z_lo = z - radius;
  if (orthographic_ || !(z_lo > near_)) return false;
  const double dist = glm::length(d);
  const double inv_z = 1.0 / z, inv_z3 = inv_z * inv_z * inv_z;
  out.value = inv_scale_ * dist * inv_z3;
  out.gradient = inv_scale_ * inv_z3 * (d / dist - (3.0 * dist * inv_z) * forward_);
  const double dist_lo = std::max(z_lo, dist - radius), dist_hi = dist + radius;
  const double iz = 1.0 / z_lo, iz3 = iz * iz * iz;
  out.hessian = (1.0 + 1e-9) * inv_scale_ * iz3 * (1.0 / dist_lo + 6.0 * iz + 12.0 * dist_hi * iz * iz);
  return true;
}

}  // namespace tessera
