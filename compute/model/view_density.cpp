// The view-dependent particle density (see view_density.h).
#include "compute/model/view_density.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "common/base/error.h"
#include "compute/model/density.h"

namespace tessera {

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

ViewDensity::CornerRange ViewDensity::cornerRange(std::span<const glm::dvec3> points) const {
  CornerRange r;
  for (const glm::dvec3& p : points) {
    r.sum += p;
    const glm::dvec3 d = p - eye_;
    const double z = glm::dot(d, forward_);
    r.z_lo = std::min(r.z_lo, z);
    r.z_hi = std::max(r.z_hi, z);
    r.lateral2_hi = std::max(r.lateral2_hi, std::max(0.0, glm::dot(d, d) - z * z));
  }
  return r;
}

DensityBounds ViewDensity::over(std::span<const glm::dvec3> points) const {
  DensityBounds b;
  // Depth is linear: its range over the hull is the corners' range. The distance from the view axis
  // is convex: its maximum over the hull is a corner's; its minimum is at least the centroid's minus
  // the largest distance of a corner from the centroid (the distance is 1-Lipschitz). Squared
  // distances, and one root of each largest: the root is correctly rounded and monotonic, so the root
  // of the maximum is the maximum of the roots, bit for bit (two roots instead of 2n + 1).
  const CornerRange r = cornerRange(points);
  if (orthographic_) {
    b.inv_lo = b.inv_hi = ortho_.inv_area_dt;
    b.rho_max_lo = b.rho_max_hi = ortho_.rho_max;
    b.cap_lo = b.cap_hi = ortho_.cap();
    b.depth_lo = r.z_lo;
    b.depth_hi = r.z_hi;
    return b;
  }
  const glm::dvec3 centroid = r.sum / double(points.size());
  double radius2 = 0;
  for (const glm::dvec3& p : points) {
    const glm::dvec3 e = p - centroid;
    radius2 = std::max(radius2, glm::dot(e, e));
  }
  const glm::dvec3 dc = centroid - eye_;
  const double zc = glm::dot(dc, forward_);
  const double lat_hi = std::sqrt(r.lateral2_hi), radius = std::sqrt(radius2);
  const double lat_lo = std::max(0.0, std::sqrt(std::max(0.0, glm::dot(dc, dc) - zc * zc)) - radius);
  return perspectiveBounds(std::max(r.z_lo, near_), std::max(r.z_hi, near_), lat_lo, lat_hi);
}

DensityBounds ViewDensity::overUpper(std::span<const glm::dvec3> points) const {
  DensityBounds b;
  if (orthographic_) {
    b.inv_hi = ortho_.inv_area_dt;
    b.rho_max_hi = ortho_.rho_max;
    return b;
  }
  const CornerRange r = cornerRange(points);
  perspectiveUpper(std::max(r.z_lo, near_), distance(std::sqrt(r.lateral2_hi), std::max(r.z_hi, near_)), b);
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
