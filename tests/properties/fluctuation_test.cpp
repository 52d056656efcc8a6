// The paper's fluctuation analysis (section 3.2, eqs. 12-18, Fig. 3) checked on rendered images: a slab
// of constant density seen head-on renders with per-pixel mean alpha and standard deviation
// sqrt(alpha (1 - alpha)) / L, and sub-pixel level L is statistically equivalent to repetition L^2.
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/model/camera.h"
#include "compute/model/optical_depth_table.h"
#include "compute/projection/projector.h"
#include "compute/sampling/particle_generator.h"
#include "display/compositing/pixel_accumulator.h"
#include "tests/support/box_mesh.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

constexpr double kSlabDepth = 0.1;
constexpr double kAlpha = 0.5;  // opacity of the whole slab (dt = its depth)

// Per-pixel values (red channel, white particles on black) of a slab rendered at level L, R repetitions.
std::vector<double> renderSlab(const Partition& slab, int pixels, double view_height, int level,
                               int repetitions) {
  Camera cam;
  cam.eye = {0.5, 0.5, 2.0};
  cam.center = {0.5, 0.5, 0.0};
  cam.up = {0, 1, 0};
  cam.orthographic = true;
  cam.ortho_height = view_height;
  const View view(cam, pixels, pixels, slab.bounds());
  const TransferFunction tf = test::makeTf({{0.0, kAlpha}, {1.0, kAlpha}});
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = level;
  gs.dt = kSlabDepth;
  gs.seed = 2024;
  const ParticleGenerator gen(tau, view, gs);
  const Projector proj(view, level, tf);
  PixelAccumulator acc(0, 0, pixels, pixels, level);
  for (int r = 0; r < repetitions; ++r) {
    SubpixelBuffer buf(0, 0, int64_t(pixels) * level, int64_t(pixels) * level);
    GenerationStats stats;
    for (size_t c = 0; c < slab.cellCount(); ++c)
      gen.generate(slab, c, uint32_t(r), stats, [&](const Particle& p) { proj.project(p, buf); });
    acc.add(buf);
  }
  const std::vector<double> rgb = acc.mean(0x000000);
  std::vector<double> red;
  for (size_t i = 0; i < rgb.size(); i += 3) red.push_back(rgb[i]);
  return red;
}

struct Moments {
  double mean, var, m4;
  size_t n;
};
Moments moments(const std::vector<double>& x) {
  Moments m{0, 0, 0, x.size()};
  for (double v : x) m.mean += v;
  m.mean /= double(x.size());
  for (double v : x) {
    const double d = v - m.mean;
    m.var += d * d;
    m.m4 += d * d * d * d;
  }
  m.var /= double(x.size() - 1);
  m.m4 /= double(x.size());
  return m;
}

// Checks mean and variance against eq. 18. A pixel averages m = L^2 R independent Bernoulli(alpha)
// sub-pixels (eqs. 12-17), so its value is Binomial(m, alpha) / m with known central moments; the
// bounds are 5 standard errors of the sample mean and of the sample variance (normal approximation):
// a false-alarm rate below 6e-7 per check.
void checkEq18(const Moments& m, double samples_per_pixel) {
  const double pq = kAlpha * (1 - kAlpha), k = samples_per_pixel;
  const double var = pq / k;                                             // eq. 18 squared
  const double mu4 = k * pq * (1 + 3 * (k - 2) * pq) / (k * k * k * k);  // binomial 4th central moment / k^4
  const double n = double(m.n);
  const double mean_tol = 5 * std::sqrt(var / n);
  const double var_tol = 5 * std::sqrt((mu4 - var * var * (n - 3) / (n - 1)) / n);
  INFO("mean " << m.mean << " expected " << kAlpha << " +- " << mean_tol);
  INFO("variance " << m.var << " expected " << var << " +- " << var_tol);
  CHECK(std::abs(m.mean - kAlpha) < mean_tol);
  CHECK(std::abs(m.var - var) < var_tol);
}

}  // namespace

TEST_CASE("a constant slab has per-pixel mean alpha and deviation sqrt(alpha(1-alpha))/L (eq. 18)") {
  const Partition slab = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, kSlabDepth}, {4, 4, 1},
                                       [](const glm::dvec3&) { return 0.5; });
  for (int level : {1, 2, 4, 8}) {
    INFO("L = " << level);
    checkEq18(moments(renderSlab(slab, 64, 0.5, level, 1)), double(level * level));
  }
}

TEST_CASE("sub-pixel level L matches repetition level L^2 (Fig. 3)") {
  const Partition slab = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, kSlabDepth}, {4, 4, 1},
                                       [](const glm::dvec3&) { return 0.5; });
  for (int level : {2, 4}) {
    INFO("L = " << level << " against L = 1, R = " << level * level);
    const Moments sub = moments(renderSlab(slab, 64, 0.5, level, 1));
    const Moments rep = moments(renderSlab(slab, 64, 0.5, 1, level * level));
    checkEq18(sub, double(level * level));
    checkEq18(rep, double(level * level));
    // And against each other: two independent variance estimates, each with the standard error above.
    const double pq = kAlpha * (1 - kAlpha), k = double(level * level), n = double(sub.n);
    const double var = pq / k, mu4 = k * pq * (1 + 3 * (k - 2) * pq) / (k * k * k * k);
    CHECK(std::abs(sub.var - rep.var) < 5 * std::sqrt(2 * (mu4 - var * var * (n - 3) / (n - 1)) / n));
  }
}

TEST_CASE("the ensemble average keeps converging up to R = 10^4 (no 8-bit ensemble buffer)") {
  // One cell, a 16 x 16 pixel view: 256 pixels, each the mean of R Bernoulli(alpha) coverages.
  const Partition slab = test::boxMesh(test::BrickSplit::Hexahedron, {0.4, 0.4, 0}, {0.6, 0.6, kSlabDepth},
                                       {1, 1, 1}, [](const glm::dvec3&) { return 0.5; });
  const int pixels = 16;
  const double view_height = 0.5 / 64 * pixels;  // the same pixel size as above
  for (int repetitions : {1, 100, 10000}) {
    INFO("R = " << repetitions);
    const std::vector<double> v = renderSlab(slab, pixels, view_height, 1, repetitions);
    double ss = 0;
    for (double x : v) ss += (x - kAlpha) * (x - kAlpha);
    const double sigma2 = kAlpha * (1 - kAlpha) / repetitions;
    // sum of squared deviations / sigma^2 ~ chi-square with 256 degrees of freedom; two-sided 1e-4
    // quantiles by Wilson-Hilferty (z = 3.719): about 176 and 354.
    const double k = double(v.size()), a = 2.0 / (9.0 * k), z = 3.719;
    const double lo = k * std::pow(1 - a - z * std::sqrt(a), 3),
                 hi = k * std::pow(1 - a + z * std::sqrt(a), 3);
    INFO("chi-square " << ss / sigma2 << " in [" << lo << ", " << hi << "]");
    CHECK(ss / sigma2 > lo);
    CHECK(ss / sigma2 < hi);
  }
}

TEST_CASE(
    "on a fine mesh (cells of one sub-pixel at L = 4) sub-pixel level L still matches R = L^2 (Fig. 3)") {
  // The viewed square meshed with 256^2 cells: one sub-pixel each at L = 4, 16 per pixel at L = 1.
  // With the paper's rounding a cell's particles all fall into its one sub-pixel column and cover it
  // with probability N = ln 2 instead of 1/2, so the mean and the variance of eq. 18 were both off;
  // with Poisson counts each sub-pixel is Bernoulli(alpha) again and L is equivalent to R = L^2.
  const Partition slab =
      test::boxMesh(test::BrickSplit::Hexahedron, {0.25, 0.25, 0}, {0.75, 0.75, kSlabDepth}, {256, 256, 1},
                    [](const glm::dvec3&) { return 0.5; });
  for (int level : {2, 4}) {
    INFO("fine mesh, L = " << level << " against L = 1, R = " << level * level);
    const Moments sub = moments(renderSlab(slab, 64, 0.5, level, 1));
    const Moments rep = moments(renderSlab(slab, 64, 0.5, 1, level * level));
    checkEq18(sub, double(level * level));
    checkEq18(rep, double(level * level));
    const double pq = kAlpha * (1 - kAlpha), k = double(level * level), n = double(sub.n);
    const double var = pq / k, mu4 = k * pq * (1 + 3 * (k - 2) * pq) / (k * k * k * k);
    CHECK(std::abs(sub.var - rep.var) < 5 * std::sqrt(2 * (mu4 - var * var * (n - 3) / (n - 1)) / n));
  }
}
