#include "compute/model/tet_integral.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/base/counter_rng.h"

using namespace tessera;

namespace {

// Monte Carlo reference for E[f(s)] over a tetrahedron with vertex values s: uniform barycentric
// points (spacings of sorted uniforms). Returns the mean and its standard error.
struct Estimate {
  double mean, sigma;
};
template <class F>
Estimate monteCarloMean(const double s[4], F&& f, int n = 2000000) {
  CellRandom rng(99, uint64_t(s[0] * 1e9) ^ uint64_t(s[3] * 1e7), 0);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    double a = rng.uniform(), b = rng.uniform(), c = rng.uniform();
    if (a > b) std::swap(a, b);
    if (b > c) std::swap(b, c);
    if (a > b) std::swap(a, b);
    const double u = a, v = b - a, w = c - b;
    const double x = f(s[0] * (1 - u - v - w) + s[1] * u + s[2] * v + s[3] * w);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  return {mean, std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n)};
}

// |exact - estimate| within 5 standard errors: a false alarm has probability below 6e-7 per check.
void checkAgainst(double exact, const Estimate& e) {
  INFO("exact " << exact << " Monte Carlo " << e.mean << " +- " << e.sigma);
  CHECK(std::abs(exact - e.mean) <= 5.0 * e.sigma + 1e-12);
}

}  // namespace

TEST_CASE("clip moments match the closed forms at the ends and are continuous") {
  const double a[4] = {0.0, 1.0, 2.0, 4.0};
  CHECK(clipMoments(a, -1.0).above_fraction == 1.0);
  CHECK(clipMoments(a, -1.0).mean_excess == Approx(1.75 + 1.0));
  CHECK(clipMoments(a, 5.0).above_fraction == 0.0);
  // Continuity across the vertex values (where the clipping case changes).
  for (double t : {1.0, 2.0}) {
    const ClipMoments lo = clipMoments(a, t - 1e-9), hi = clipMoments(a, t + 1e-9);
    CHECK(lo.above_fraction == Approx(hi.above_fraction).margin(1e-7));
    CHECK(lo.mean_excess == Approx(hi.mean_excess).margin(1e-7));
  }
  // dE[(s - t)_+]/dt = -P(s > t).
  for (double t : {0.5, 1.5, 3.0}) {
    const double h = 1e-5;
    const double slope = (clipMoments(a, t + h).mean_excess - clipMoments(a, t - h).mean_excess) / (2 * h);
    CHECK(slope == Approx(-clipMoments(a, t).above_fraction).epsilon(1e-6));
  }
}

TEST_CASE("tetMean is exact for linear, stepped and spiked functions") {
  const double s[4] = {0.1, 0.35, 0.6, 0.9};
  SECTION("a linear function gives its value at the mean") {
    const std::vector<double> xs = {0.0, 1.0}, gs = {1.0, 3.0};
    CHECK(tetMean(s, {xs, gs}, 1e9) == Approx(1.0 + 2.0 * 0.4875).epsilon(1e-12));
  }
  SECTION("a step is weighted by the volume fraction above it") {
    const std::vector<double> xs = {0.0, 0.5, 0.5, 1.0}, gs = {0.0, 0.0, 2.0, 2.0};
    checkAgainst(tetMean(s, {xs, gs}, 1e9), monteCarloMean(s, [](double v) { return v >= 0.5 ? 2.0 : 0.0; }));
  }
  SECTION("a narrow spike inside the range is counted from its width") {
    const std::vector<double> xs = {0.0, 0.49, 0.5, 0.51, 1.0}, gs = {0.0, 0.0, 5.0, 0.0, 0.0};
    auto f = [](double v) { return std::max(0.0, 5.0 * (1.0 - std::abs(v - 0.5) / 0.01)); };
    checkAgainst(tetMean(s, {xs, gs}, 1e9), monteCarloMean(s, f));
    // The mean-value shortcut that existing implementations use misses it completely.
    CHECK(f(0.4875) == 0.0);
  }
  SECTION("the cap clips the function") {
    const std::vector<double> xs = {0.0, 1.0}, gs = {0.0, 10.0};
    checkAgainst(tetMean(s, {xs, gs}, 4.0),
                 monteCarloMean(s, [](double v) { return std::min(10.0 * v, 4.0); }));
  }
}

TEST_CASE("tetMean is stable for equal and nearly equal vertex values") {
  const std::vector<double> xs = {0.0, 0.5, 1.0}, gs = {0.0, 1.0, 0.0};
  const double equal[4] = {0.3, 0.3, 0.3, 0.3};
  CHECK(tetMean(equal, {xs, gs}, 1e9) == Approx(0.6));
  const double pairs[4] = {0.2, 0.2, 0.8, 0.8};
  checkAgainst(tetMean(pairs, {xs, gs}, 1e9),
               monteCarloMean(pairs, [](double v) { return v < 0.5 ? 2 * v : 2 - 2 * v; }));
  // Values 1e-15 apart must not blow up (divided differences would).
  const double close[4] = {0.4, 0.4 + 1e-15, 0.4 + 2e-15, 0.6};
  const double v = tetMean(close, {xs, gs}, 1e9);
  CHECK(std::isfinite(v));
  checkAgainst(v, monteCarloMean(close, [](double x) { return x < 0.5 ? 2 * x : 2 - 2 * x; }));
}

TEST_CASE("tetMean agrees with a fine reference on random tetrahedra and functions") {
  CellRandom rng(11, 0, 0);
  for (int trial = 0; trial < 20; ++trial) {
    double s[4];
    for (double& x : s) x = rng.uniform();
    std::vector<double> xs = {0.0}, gs = {rng.uniform()};
    for (int k = 1; k <= 6; ++k) {
      xs.push_back(k / 6.0);
      gs.push_back(rng.uniform() * 3);
    }
    const double cap = 0.5 + 2.5 * rng.uniform();
    const PiecewiseLinear g{xs, gs};
    checkAgainst(tetMean(s, g, cap), monteCarloMean(
                                         s, [&](double v) { return evaluateCapped(g, v, cap); }, 400000));
  }
}
