#include "compute/model/particle_count.h"

#include <cmath>
#include <vector>

#include <glm/glm.hpp>
#include "support/catch.h"

#include "common/base/counter_rng.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/density.h"
#include "tests/support/box_mesh.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

// Fine reference for eq. 8: midpoint rule over m^3 parametric sub-cubes of a hexahedron, with the
// trilinear field and |det J|, of min(tau(s), cap) / (A dt).
double referenceCount(std::span<const glm::dvec3> x, std::span<const double> s, const OpticalDepthTable& tau,
                      const DensityParams& d, int m) {
  double sum = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m);
        const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, p)));
        sum += std::min(tau(geom::interpolate(CellType::Hexahedron, s, p)), d.tau_cap) * j;
      }
  return sum / (double(m) * m * m) / (d.cross_section * d.dt);
}

// A distorted hexahedron (non-planar faces) with a trilinear field that has strong bilinear terms.
struct DistortedHex {
  std::vector<glm::dvec3> x = {{0, 0, 0},     {1.2, 0.1, 0},    {1.0, 1.1, 0.2}, {-0.1, 0.9, 0},
                               {0.1, 0, 1.0}, {1.0, -0.1, 1.2}, {1.3, 1.2, 1.1}, {0, 1, 0.9}};
  std::vector<double> s = {0.0, 0.9, 0.2, 0.7, 0.4, 1.0, 0.1, 0.6};
};

DensityParams params(double l, int level, double dt) {
  DensityParams d;
  d.cross_section = particleCrossSection(l, level);
  d.dt = dt;
  d.tau_cap = d.cross_section * maxDensity(particleRadius(l, level)) * dt;
  return d;
}

}  // namespace

TEST_CASE("the count of a tetrahedron with a constant field is rho times volume") {
  const TransferFunction tf = test::makeTf({{0.0, 0.3}, {1.0, 0.3}});
  const OpticalDepthTable tau(tf);
  const std::vector<glm::dvec3> x = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<double> s = {0.5, 0.5, 0.5, 0.5};
  const DensityParams d = params(0.01, 2, 0.05);
  const double n = expectedParticleCount(CellType::Tetra, x, s, 1.0 / 6.0, tau, d);
  CHECK(n == Approx(particleDensity(0.3, d.cross_section, d.dt, 1e300) / 6.0).epsilon(1e-4));
}

TEST_CASE("steps and spikes narrower than a hexahedron's scalar range are counted within 1%") {
  const DistortedHex cell;
  const double volume = geom::volume(CellType::Hexahedron, cell.x);
  REQUIRE(volume > 0);
  const DensityParams d = params(0.01, 2, 0.1);
  SECTION("a smooth ramp") {
    const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {1.0, 0.8}}));
    const double ref = referenceCount(cell.x, cell.s, tau, d, 96);
    CHECK(expectedParticleCount(CellType::Hexahedron, cell.x, cell.s, volume, tau, d) ==
          Approx(ref).epsilon(0.01));
  }
  SECTION("a step") {
    const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {0.45, 0.0}, {0.45, 0.5}, {1.0, 0.5}}));
    const double ref = referenceCount(cell.x, cell.s, tau, d, 160);
    CHECK(expectedParticleCount(CellType::Hexahedron, cell.x, cell.s, volume, tau, d) ==
          Approx(ref).epsilon(0.01));
  }
  SECTION("a spike 4% of the cell's range wide") {
    const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {0.48, 0.0}, {0.5, 0.9}, {0.52, 0.0}, {1.0, 0.0}}));
    const double ref = referenceCount(cell.x, cell.s, tau, d, 200);
    const double n = expectedParticleCount(CellType::Hexahedron, cell.x, cell.s, volume, tau, d);
    CHECK(n == Approx(ref).epsilon(0.01));
    // The cell-average shortcut (opacity at the mean scalar times volume) is far off.
    const double mean_s = 0.4375;
    const double shortcut = volume * std::min(tau(mean_s), d.tau_cap) / (d.cross_section * d.dt);
    CHECK(std::abs(shortcut - ref) > 0.5 * ref);
  }
}

TEST_CASE("counts are exact for tetrahedra under steps, spikes and the clamp") {
  // alpha = 1 above s = 0.5: the hard-core clamp (eq. 7) sets the density there.
  const std::vector<glm::dvec3> x = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<double> s = {0.0, 1.0, 0.3, 0.6};
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {0.5, 0.0}, {0.5, 1.0}, {1.0, 1.0}}));
  const DensityParams d = params(0.02, 1, 0.05);
  const double n = expectedParticleCount(CellType::Tetra, x, s, 1.0 / 6.0, tau, d);
  // Monte Carlo reference: uniform barycentric points; 5 standard errors (false-alarm rate < 6e-7).
  CellRandom rng(3, 0, 0);
  const int trials = 2000000;
  double sum = 0, sum2 = 0;
  for (int t = 0; t < trials; ++t) {
    double p = rng.uniform(), q = rng.uniform(), r = rng.uniform();
    if (p > q) std::swap(p, q);
    if (q > r) std::swap(q, r);
    if (p > q) std::swap(p, q);
    const double u = p, v = q - p, w = r - q;
    const double g = std::min(tau(s[0] * (1 - u - v - w) + s[1] * u + s[2] * v + s[3] * w), d.tau_cap);
    sum += g;
    sum2 += g * g;
  }
  const double mean = sum / trials, sigma = std::sqrt((sum2 / trials - mean * mean) / trials);
  const double scale = 1.0 / 6.0 / (d.cross_section * d.dt);
  CHECK(std::abs(n - mean * scale) <= 5 * sigma * scale);
  CHECK(std::isfinite(n));
}

TEST_CASE("stochastic rounding (eq. 9) has the exact expectation") {
  const double n = 1234.37;
  const int trials = 200000;
  double sum = 0;
  for (int t = 0; t < trials; ++t) {
    CellRandom rng(5, uint64_t(t), 0);
    const uint64_t k = roundStochastically(n, rng.uniform());
    REQUIRE((k == 1234 || k == 1235));
    sum += double(k);
  }
  // Var = f (1 - f) per trial; 5 sigma bound: false-alarm rate below 6e-7.
  const double f = 0.37, sigma = std::sqrt(f * (1 - f) / trials);
  CHECK(std::abs(sum / trials - n) < 5 * sigma);
  CHECK(roundStochastically(0.0, 0.5) == 0);
  CHECK(roundStochastically(-3.0, 0.5) == 0);
  CHECK(roundStochastically(std::nan(""), 0.5) == 0);
}

TEST_CASE("a huge cell at alpha near 1 with L = 16 is counted in 64 bits without overflow") {
  // A unit cube seen with pixels of 1e-4: r = l / 32, rho_max = 1 / (8 r^3) ~ 3.3e13 per unit volume.
  const Partition box = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {1, 1, 1},
                                      [](const glm::dvec3&) { return 0.5; });
  const OpticalDepthTable tau(test::makeTf({{0.0, 1.0 - 1e-12}, {1.0, 1.0 - 1e-12}}));
  const DensityParams d = params(1e-4, 16, 0.01);
  std::vector<glm::dvec3> x(box.points.begin(), box.points.end());
  std::vector<double> s(8, 0.5);
  const double n = expectedParticleCount(CellType::Hexahedron, x, s, 1.0, tau, d);
  const double expected = std::min(-std::log1p(-(1.0 - 1e-12)), d.tau_cap) / (d.cross_section * d.dt);
  CHECK(n == Approx(expected).epsilon(1e-9));
  REQUIRE(n > 4.0 * 2147483648.0);
  const uint64_t k = roundStochastically(n, 0.5);
  CHECK(double(k) == Approx(n).epsilon(1e-12));
  CHECK(k > (uint64_t(1) << 32));
}
