#include "compute/model/density.h"

#include <cmath>

#include "support/catch.h"

using namespace tessera;

TEST_CASE("density follows eq. 6 below the clamp and the clamp of eq. 7 above it") {
  const double l = 0.01;
  for (int level : {1, 2, 4, 8}) {
    const double r = particleRadius(l, level);
    CHECK(r == Approx(l / (2.0 * level)));
    const double area = particleCrossSection(l, level);
    CHECK(area == Approx(4.0 * r * r));  // one sub-pixel, not pi r^2
    const double rho_max = maxDensity(r);
    CHECK(rho_max == Approx(1.0 / (8.0 * r * r * r)));
    const double dt = 0.05;
    for (double alpha : {1e-9, 1e-3, 0.1, 0.5}) {
      const double rho = particleDensity(alpha, area, dt, rho_max);
      // Closed form in extended precision (the double expression loses digits for small alpha).
      const double closed = double(-std::log(1.0L - static_cast<long double>(alpha)) / (area * dt));
      if (closed < rho_max)
        CHECK(rho == Approx(closed).epsilon(1e-9));
      else
        CHECK(rho == rho_max);
    }
  }
}

TEST_CASE("density is finite and continuous as alpha goes to 1") {
  const double l = 0.01, dt = 0.05;
  const int level = 2;
  const double area = particleCrossSection(l, level), rho_max = maxDensity(particleRadius(l, level));
  const double near_one = particleDensity(1.0 - 1e-12, area, dt, rho_max);
  const double one = particleDensity(1.0, area, dt, rho_max);
  CHECK(std::isfinite(near_one));
  CHECK(std::isfinite(one));
  CHECK(one == rho_max);
  CHECK(near_one == rho_max);  // -ln(1e-12) = 27.6 per dt is far beyond the clamp here
  CHECK(particleDensity(0.0, area, dt, rho_max) == 0.0);
  CHECK(particleDensity(std::nan(""), area, dt, rho_max) == 0.0);

  // No jump at the clamp opacity alpha_max: approach it from both sides.
  const double alpha_max = clampOpacity(area, dt, rho_max);
  REQUIRE(alpha_max > 0.0);
  REQUIRE(alpha_max < 1.0);
  // Steps of 1e-9 in optical depth on either side (alpha_max is close to 1, so step in 1 - alpha).
  const double below = particleDensity(alpha_max - 1e-9 * (1 - alpha_max), area, dt, rho_max);
  const double above = particleDensity(alpha_max + 1e-9 * (1 - alpha_max), area, dt, rho_max);
  CHECK(below == Approx(rho_max).epsilon(1e-6));
  CHECK(above == rho_max);
}

TEST_CASE("log1p keeps tiny opacities accurate") {
  // -ln(1 - 1e-17) computed naively is 0; with log1p it is 1e-17.
  CHECK(opticalDepth(1e-17) == Approx(1e-17).epsilon(1e-12));
  CHECK(std::isinf(opticalDepth(1.0)));
}
