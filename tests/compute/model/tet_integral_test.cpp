#include "compute/model/tet_integral.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <vector>

#include "support/catch.h"

#include "common/base/counter_rng.h"
#include "compute/model/optical_depth_table.h"
#include "tests/support/test_tf.h"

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
  INFO("exact " << std::setprecision(17) << exact << " Monte Carlo " << e.mean << " +- " << e.sigma);
  // (plus the round-off of summing 10^6 terms, when the function is constant and sigma is 0)
  CHECK(std::abs(exact - e.mean) <= 5.0 * e.sigma + 1e-9 * std::abs(exact));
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

TEST_CASE("tetMean under a cap takes the table's pieces above it as one, near an opaque end") {
  // The table of a ramp to alpha = 1 crowds some 300 knots between s = 0.999 and 1; above a cap they
  // are one constant piece (levelPieces gives one piece per knot below the cap and a few more, not one
  // per knot: at cap 3, 26 pieces for 429 knots), and the mean agrees
  // with the Monte Carlo reference of min(table, cap) (5 standard errors per check: a false alarm has
  // probability below 6e-7 per check).
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {1.0, 1.0}}));
  const PiecewiseLinear g{tau.knots(), tau.values()};
  CellRandom rng(13, 0, 0);
  for (int trial = 0; trial < 12; ++trial) {
    double s[4];
    for (double& x : s) x = rng.uniform() < 0.4 ? 1.0 : 1.0 - 0.05 * rng.uniform();
    s[trial % 4] = 0.9;  // a range from 0.9 to 1 at most
    const double cap = trial % 3 == 0 ? 3.0 : trial % 3 == 1 ? 10.0 : 30.0;
    double a[4] = {s[0], s[1], s[2], s[3]};
    std::sort(a, a + 4);
    std::vector<LevelPiece> pieces;
    levelPieces(a, g, cap, pieces);
    // The knots in the range below the cap, each ending a piece; a few more pieces at a1, a2, the
    // cap's crossing and the range's ends.
    size_t below = 0;
    for (size_t k = tau.upper(a[0]); k < tau.upper(a[3]); ++k) below += tau.values()[k] < cap;
    INFO("trial " << trial << ", cap " << cap << ": " << pieces.size() << " pieces, "
                  << tau.upper(a[3]) - tau.upper(a[0]) << " knots in the range, " << below
                  << " below the cap");
    CHECK(pieces.size() <= below + 5);
    checkAgainst(tetMean(s, g, cap), monteCarloMean(
                                         s, [&](double v) { return evaluateCapped(g, v, cap); }, 400000));
  }
}

TEST_CASE("the level density integrates to one and is the derivative of the volume below") {
  const double cases[][4] = {{0.0, 1.0, 2.0, 4.0},
                             {0.1, 0.1, 0.8, 0.9},
                             {0.0, 1e-9, 1.0, 1.0 + 1e-9},
                             {0.3, 0.3, 0.3, 0.6},
                             {-2.0, 0.5, 0.5, 0.7}};
  for (const auto& a : cases) {
    INFO("values " << a[0] << " " << a[1] << " " << a[2] << " " << a[3]);
    // Composite midpoint rule with 200 000 cells: the density is piecewise quadratic, error ~1e-10.
    const int n = 200000;
    const double h = (a[3] - a[0]) / n;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += levelDensity(a, a[0] + (i + 0.5) * h) * h;
    CHECK(sum == Approx(1.0).margin(1e-6));
    // f = -d/dt P(s > t), by central differences away from the vertex values.
    for (double frac : {0.13, 0.37, 0.61, 0.89}) {
      const double t = a[0] + frac * (a[3] - a[0]), d = 1e-6 * (a[3] - a[0]);
      const double fd =
          (clipMoments(a, t - d).above_fraction - clipMoments(a, t + d).above_fraction) / (2 * d);
      CHECK(levelDensity(a, t) == Approx(fd).epsilon(1e-4).margin(1e-3));
    }
  }
}

TEST_CASE("tetMean keeps full precision for spikes down to 1e-10 of the scalar range") {
  // A triangular spike of height 7 and half-width w at c: E[g] = 7 w f(c) (1 + O(w^2)), with f the
  // level density at c (checked above). The old sum of slope changes times clipped moments lost
  // 0.4 % at w = 1e-7 and 9.5 % at 1e-8.
  const double s[4] = {0.12, 0.35, 0.62, 0.93};
  double sorted[4] = {0.12, 0.35, 0.62, 0.93};
  for (double c : {0.3, 0.5, 0.8})
    for (double w : {1e-3, 1e-5, 1e-7, 1e-8, 1e-10}) {
      const std::vector<double> xs = {0.0, c - w, c, c + w, 1.0}, gs = {0.0, 0.0, 7.0, 0.0, 0.0};
      // The knots as stored (c - w rounds to a multiple of ulp(c), a relative 1e-6 of w = 1e-10).
      const double exact = 7.0 * 0.5 * (xs[3] - xs[1]) * levelDensity(sorted, c);
      INFO("centre " << c << " half-width " << w);
      // The O(w^2) term is below 1e-5 relative at w = 1e-3 (f'' / f ~ 10 here).
      CHECK(tetMean(s, {xs, gs}, 1e9) == Approx(exact).epsilon(w > 1e-4 ? 1e-4 : 1e-9));
    }
}

TEST_CASE("levels drawn from the weighted level distribution follow it (chi-square) and invert it exactly") {
  const double a[4] = {0.1, 0.35, 0.6, 0.9};
  struct Tf {
    std::vector<double> xs, gs;
    double cap;
  };
  for (const Tf& tf :
       {Tf{{0.0, 1.0}, {0.2, 3.0}, 1e9}, Tf{{0.0, 0.5 - 1e-5, 0.5, 0.5 + 1e-5, 1.0}, {0, 0, 5, 0, 0}, 1e9},
        Tf{{0.0, 0.3, 0.3, 1.0}, {0.0, 0.0, 2.0, 9.0}, 4.0}}) {
    const PiecewiseLinear g{tf.xs, tf.gs};
    std::vector<LevelPiece> pieces;
    const double total = levelPieces(a, g, tf.cap, pieces);
    REQUIRE(!pieces.empty());
    CHECK(total == Approx(tetMean(a, g, tf.cap)).epsilon(1e-14));
    // Inversion: the mass below the drawn level is u times the total.
    for (double u : {1e-9, 0.01, 0.25, 0.5, 0.77, 0.999999}) {
      const double t = sampleLevel(a, pieces, u);
      // Mass below t: the pieces of the distribution cut at t.
      const std::vector<double> cut_xs = [&] {
        std::vector<double> x = tf.xs;
        return x;
      }();
      double below = 0;
      for (const LevelPiece& p : pieces) {
        if (p.s1 <= t) {
          below = p.cumulative;
          continue;
        }
        if (p.s0 < t) {
          // Fine midpoint rule over [s0, t] (the integrand is a cubic: 2000 cells, error ~1e-12).
          const int n = 2000;
          const double h = (t - p.s0) / n;
          for (int i = 0; i < n; ++i) {
            const double x = p.s0 + (i + 0.5) * h;
            below += (p.v0 + (p.v1 - p.v0) * (x - p.s0) / (p.s1 - p.s0)) * levelDensity(a, x) * h;
          }
        }
        break;
      }
      CHECK(below / total == Approx(u).margin(1e-9));
    }
    // Sampling: 20 equal-mass bins found by inversion must each receive n / 20 draws.
    std::vector<double> edges;
    for (int b = 1; b < 20; ++b) edges.push_back(sampleLevel(a, pieces, b / 20.0));
    std::vector<double> hits(20, 0);
    CellRandom rng(4, 4, 4);
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
      const double t = sampleLevel(a, pieces, rng.uniform());
      hits[size_t(std::upper_bound(edges.begin(), edges.end(), t) - edges.begin())] += 1;
    }
    double chi2 = 0;
    for (double h : hits) chi2 += (h - n / 20.0) * (h - n / 20.0) / (n / 20.0);
    // 19 degrees of freedom, false-alarm rate 1e-4: 48.6 (Wilson-Hilferty).
    CHECK(chi2 < 48.6);
  }
}

TEST_CASE("the level density's quadratics equal levelDensity inside each interval") {
  CellRandom rng(11, 2, 0);
  for (int trial = 0; trial < 2000; ++trial) {
    double a[4];
    for (double& x : a) x = rng.uniform();
    if (trial % 4 == 1) a[1] = a[0] + 1e-9 * a[0];  // nearly equal values
    if (trial % 4 == 2) a[3] = a[2];                // two equal values
    std::sort(a, a + 4);
    if (!(a[3] > a[0])) continue;
    const LevelQuadratics q = levelQuadratics(a);
    for (int part = 0; part < 3; ++part) {
      if (!(a[part + 1] > a[part])) continue;
      for (const double f : {0.1, 0.5, 0.9}) {
        const double t = a[part] + f * (a[part + 1] - a[part]);
        const double want = levelDensity(a, t);
        CHECK(std::abs(q.at(part, t - a[part]) - want) <= 1e-9 * (1.0 + want));
      }
    }
  }
}
