#include "compute/model/particle_count.h"

#include <cmath>
#include <random>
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

namespace {

// Fine reference for eq. 8 over any cell type with one density: the midpoint rule on m^3 parametric
// sub-cubes of the unit cube, folded onto the wedge's triangle (u + v > 1 maps to 1 - u, 1 - v:
// the fold is measure-preserving, so the triangle gets every sub-cube twice with half the weight).
double referenceCountAny(CellType type, std::span<const glm::dvec3> x, std::span<const double> s,
                         const OpticalDepthTable& tau, const DensityParams& d, int m) {
  double sum = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m);
        double w = 1.0;
        if (type == CellType::Wedge) {
          if (p.x + p.y > 1) p = {1 - p.x, 1 - p.y, p.z};
          w = 0.5;
        }
        const double j = std::abs(glm::determinant(geom::jacobian(type, x, p)));
        sum += w * std::min(tau(geom::interpolate(type, s, p)), d.tau_cap) * j;
      }
  return sum / (double(m) * m * m) / (d.cross_section * d.dt);
}

}  // namespace

TEST_CASE(
    "wedges and pyramids with non-linear fields are counted like hexahedra, against a fine quadrature") {
  // Distorted cells, random node values (the wedge's field has u w and v w terms, the pyramid's the
  // collapsed map's), and transfer functions with curvature, a step and a spike about 10 % of the
  // cell's scalar range wide. One fixed tetrahedral split of the linearised field (no refinement) was
  // off by up to 54 % on these cells (43 % on the spike); the refinement of hexahedra brings smooth
  // and stepped densities within 1 %. A spike narrower than the split's scalar steps converges
  // more slowly (the linearised gradient, hence the shell's thickness, is first-order accurate):
  // within 2.5 % at level 8, as for hexahedra.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15), value(0.0, 1.0);
  const std::vector<glm::dvec3> wedge = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}};
  const std::vector<glm::dvec3> pyramid = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  const TransferFunction tfs[] = {
      test::makeTf({{0.0, 0.0}, {1.0, 0.9}}),
      test::makeTf({{0.0, 0.05}, {0.5, 0.05}, {0.5, 0.6}, {1.0, 0.6}}),
      test::makeTf({{0.0, 0.0}, {0.47, 0.0}, {0.5, 0.8}, {0.53, 0.0}, {1.0, 0.0}})};
  const DensityParams d = params(0.01, 2, 0.1);
  double worst_smooth = 0, worst_spike = 0;
  for (CellType type : {CellType::Wedge, CellType::Pyramid})
    for (int trial = 0; trial < 6; ++trial) {
      std::vector<glm::dvec3> x = type == CellType::Wedge ? wedge : pyramid;
      for (auto& p : x) p += glm::dvec3(jitter(rng), jitter(rng), jitter(rng));
      std::vector<double> s(x.size());
      for (double& v : s) v = value(rng);
      const double volume = geom::volume(type, x);
      REQUIRE(geom::isValid(type, x));
      for (int t = 0; t < 3; ++t) {
        const OpticalDepthTable tau(tfs[t]);
        // The reference's own error (midpoint rule, m = 100): below 2e-4 (m = 160 and 320 agree to 1e-5).
        const double ref = referenceCountAny(type, x, s, tau, d, 100);
        if (ref < 1.0) continue;  // the cell misses the spike
        const double n = expectedParticleCount(type, x, s, volume, tau, d);
        INFO(cellTypeName(type) << " trial " << trial << " tf " << t << ": count " << n << " reference "
                                << ref);
        const double error = std::abs(n / ref - 1);
        CHECK(error < (t == 2 ? 0.025 : 0.01));
        (t == 2 ? worst_spike : worst_smooth) = std::max(t == 2 ? worst_spike : worst_smooth, error);
      }
    }
  // Measured 0.5 % (smooth and step) and 1.4 % (spike) at worst.
  INFO("worst relative error: smooth and step " << worst_smooth << ", spike " << worst_spike);
  CHECK(worst_smooth < 0.01);
}
