// The particle model's density (paper section 3.1, eqs. 4-7), in double precision.
//
// A particle written into one sub-pixel covers one sub-pixel, so the cross-section in eq. 4 is the
// projected sub-pixel area (l/L)^2, not the inscribed disc pi r^2 (DESIGN.md section 2): with the disc
// every image comes out too opaque, the exponent growing by 4/pi.
#pragma once

#include <cmath>

namespace tessera {

// Eq. 5 with the pixel's object-space length l: r = l / (2 L).
inline double particleRadius(double pixel_length, int level) {
  return pixel_length / (2.0 * level);
}

// The area one particle covers when projected: one sub-pixel, (l / L)^2 = (2 r)^2.
inline double particleCrossSection(double pixel_length, int level) {
  const double side = pixel_length / level;
  return side * side;
}

// Eq. 7: the hard-core limit rho_max = 1 / (8 r^3) (one particle per enclosing cube).
inline double maxDensity(double radius) {
  return 1.0 / (8.0 * radius * radius * radius);
}

// Optical depth of a segment of reference length dt with opacity alpha: -ln(1 - alpha) (eq. 4 inverted),
// computed with log1p so that it is accurate for small alpha and +infinity at alpha = 1.
inline double opticalDepth(double alpha) {
  return alpha >= 1.0 ? INFINITY : -std::log1p(-alpha);
}

// Eq. 6 clamped by eq. 7: rho = min(-ln(1 - alpha) / (A dt), rho_max) with A the cross-section.
// Continuous in alpha (a min of continuous functions) and finite for alpha -> 1 and alpha = 1.
inline double particleDensity(double alpha, double cross_section, double dt, double rho_max) {
  if (!(alpha > 0.0)) return 0.0;  // also maps NaN to 0
  const double rho = opticalDepth(alpha) / (cross_section * dt);
  return rho < rho_max ? rho : rho_max;
}

// The opacity at which the clamp starts: alpha_max = 1 - exp(-A rho_max dt).
inline double clampOpacity(double cross_section, double dt, double rho_max) {
  return -std::expm1(-cross_section * rho_max * dt);
}

}  // namespace tessera
