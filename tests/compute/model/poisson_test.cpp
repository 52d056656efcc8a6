// The count distribution: Poisson variates checked against the exact law (chi-square goodness of fit)
// and, for means beyond 2^53, against their moments; the log-probability against long double.
#include "compute/model/poisson.h"

#include <cmath>
#include <vector>

#include "support/catch.h"

using namespace tessera;

namespace {

// Upper quantile of chi-square with k degrees of freedom at false-alarm rate 1e-4 (Wilson-Hilferty,
// z = 3.719).
double chiSquareCritical(int k) {
  const double z = 3.719, a = 2.0 / (9.0 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

// Pearson chi-square of n draws against the exact probabilities, integer bins merged from the centre
// outwards until each expects at least 20 draws (so the chi-square approximation holds).
struct Fit {
  double chi2 = 0;
  int dof = 0;
};
Fit fitPoisson(double mean, int n, uint64_t seed) {
  std::vector<double> counts;
  const uint64_t base = uint64_t(std::floor(mean));
  const int64_t half_width = int64_t(12 * std::sqrt(mean) + 12);
  const int64_t lo = -std::min<int64_t>(int64_t(base), half_width), hi = half_width;
  counts.assign(size_t(hi - lo + 1), 0.0);
  uint64_t outside = 0;
  for (int i = 0; i < n; ++i) {
    CellRandom rng(seed, uint64_t(i), 0);
    const int64_t off = int64_t(drawPoisson(mean, rng) - base);
    if (off < lo || off > hi)
      ++outside;
    else
      counts[size_t(off - lo)] += 1;
  }
  CHECK(outside == 0);  // beyond 12 sigma: probability below 1e-30
  // Merge bins: walk from the low end, closing a bin once it expects 20 draws; the remainder joins
  // the last bin.
  Fit fit;
  double obs = 0, exp_ = 0;
  std::vector<std::pair<double, double>> bins;
  for (int64_t off = lo; off <= hi; ++off) {
    obs += counts[size_t(off - lo)];
    exp_ += n * std::exp(poissonLogPmf(mean, off));
    if (exp_ >= 20) {
      bins.push_back({obs, exp_});
      obs = exp_ = 0;
    }
  }
  if (!bins.empty()) {
    bins.back().first += obs;
    bins.back().second += exp_;
  }
  for (auto [o, e] : bins) fit.chi2 += (o - e) * (o - e) / e;
  fit.dof = int(bins.size()) - 1;
  return fit;
}

}  // namespace

TEST_CASE("the Poisson log-probability matches long double evaluation and sums to one") {
  for (double mean : {0.3, 3.7, 9.999, 10.0, 25.25, 1000.5, 1e6 + 0.3, 1e10 + 0.75}) {
    INFO("mean " << mean);
    const long double m = mean;
    const int64_t base = int64_t(std::floor(mean));
    const int64_t spread = int64_t(8 * std::sqrt(mean)) + 8;
    double worst = 0, sum = 0;
    for (int64_t off = -std::min(base, spread); off <= spread; ++off) {
      const long double k = (long double)(base + off);
      const long double direct = -m + k * std::log(m) - std::lgamma(k + 1.0L);
      const double ours = poissonLogPmf(mean, off);
      // long double has 64-bit mantissas: its own error is about 1e-19 times the largest term.
      const double tolerance = 1e-12 + 4e-19 * double(k * std::log(m) + m + 1);
      worst = std::max(worst, std::abs(double(direct) - ours) - tolerance);
      sum += std::exp(ours);
    }
    CHECK(worst <= 0);
    CHECK(sum == Approx(1.0).margin(1e-12));
  }
  // Far beyond 2^53 the offset form still sums to one (k, mean and lgamma(k+1) are not representable).
  for (double mean : {1e17 + 64, 9.3e18, 1.8e19}) {
    double sum = 0;
    const int64_t spread = int64_t(10 * std::sqrt(mean));
    const int64_t step = spread / 20000 + 1;
    for (int64_t off = -spread; off <= spread; off += step)
      sum += double(step) * std::exp(poissonLogPmf(mean, off));
    // A Riemann sum with a step of 1e-4 sigma: accurate to about 1e-8.
    CHECK(sum == Approx(1.0).margin(1e-6));
  }
  CHECK(poissonLogPmf(4.5, -4) == Approx(-4.5));  // P(0) = e^-mean
  CHECK(poissonLogPmf(4.5, -5) == -INFINITY);
}

TEST_CASE("Poisson counts follow the Poisson law for small and large means (chi-square)") {
  // One draw per stream (cell id i): the counts of different cells are what must be independent.
  for (double mean : {0.05, 0.69, 3.0, 9.99, 10.0, 10.5, 37.2, 400.0, 123456.7}) {
    INFO("mean " << mean);
    const Fit fit = fitPoisson(mean, 200000, 17);
    INFO("chi-square " << fit.chi2 << " with " << fit.dof << " degrees of freedom");
    REQUIRE(fit.dof >= 1);
    // False-alarm rate 1e-4 per mean.
    CHECK(fit.chi2 < chiSquareCritical(fit.dof));
  }
}

TEST_CASE("the test above has power: the paper's rounding (eq. 9) is not Poisson") {
  // floor(N) + Bernoulli(frac N) has the right mean but variance frac (1 - frac) <= 1/4.
  const double mean = 3.0;
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    CellRandom rng(5, uint64_t(i), 0);
    const double k = double(drawPoisson(mean, rng));
    sum += k;
    sum2 += k * k;
  }
  const double var = sum2 / n - (sum / n) * (sum / n);
  // Var = mean for Poisson; its sample variance has standard error sqrt((mu4 - sigma^4) / n) with
  // mu4 = mean (1 + 3 mean): 5 standard errors, false-alarm rate below 6e-7.
  CHECK(std::abs(var - mean) < 5 * std::sqrt((mean * (1 + 3 * mean) - mean * mean) / n));
  CHECK(var > 10 * 0.25);
}

TEST_CASE("means beyond 2^53 give counts with the Poisson mean and variance, up to 64 bits") {
  for (double mean : {1e12 + 0.5, 9007199254740993.0 /* 2^53 + 1 rounds to 2^53 */, 1e17, 1e19}) {
    INFO("mean " << mean);
    const uint64_t base = uint64_t(mean);
    const double sd = std::sqrt(mean);
    const int n = 100000;
    double sum = 0, sum2 = 0, sum3 = 0;
    for (int i = 0; i < n; ++i) {
      CellRandom rng(23, uint64_t(i), 1);
      const uint64_t k = drawPoisson(mean, rng);
      const double z = (k >= base ? double(k - base) : -double(base - k)) / sd - (mean - double(base)) / sd;
      sum += z;
      sum2 += z * z;
      sum3 += z * z * z;
    }
    const double m1 = sum / n, m2 = sum2 / n - m1 * m1;
    // Standardised: mean 0 (standard error 1/sqrt n), variance 1 (standard error sqrt(2/n)), third
    // moment 1/sqrt(mean) ~ 0 (standard error sqrt(15/n)); 5 standard errors each.
    CHECK(std::abs(m1) < 5 / std::sqrt(double(n)));
    CHECK(std::abs(m2 - 1) < 5 * std::sqrt(2.0 / n));
    CHECK(std::abs(sum3 / n) < 5 * std::sqrt(15.0 / n));
  }
  CellRandom rng(1, 1, 1);
  CHECK(drawPoisson(1.9e19, rng) == UINT64_MAX);
  CHECK(drawPoisson(0.0, rng) == 0);
  CHECK(drawPoisson(-2.0, rng) == 0);
  CHECK(drawPoisson(std::nan(""), rng) == 0);
}

TEST_CASE("a Poisson count is a pure function of its random stream") {
  for (double mean : {0.4, 55.5, 3e9}) {
    CellRandom a(9, 1234, 7), b(9, 1234, 7);
    CHECK(drawPoisson(mean, a) == drawPoisson(mean, b));
  }
}
