// Poisson variates by inversion and by PTRS (see poisson.h).
#include "compute/model/poisson.h"

#include <cmath>

namespace tessera {

namespace {

constexpr double kLogSqrt2Pi = 0.91893853320467274178;  // log(sqrt(2 pi))

// Loader's stirlerr(n) = log(n!) - log(sqrt(2 pi n) (n / e)^n), for n >= 1.
double stirlerr(double n) {
  if (n <= 15.0) return std::lgamma(n + 1.0) - (n + 0.5) * std::log(n) + n - kLogSqrt2Pi;
  constexpr double S0 = 1.0 / 12, S1 = 1.0 / 360, S2 = 1.0 / 1260, S3 = 1.0 / 1680, S4 = 1.0 / 1188;
  const double nn = n * n;
  return (S0 - (S1 - (S2 - (S3 - S4 / nn) / nn) / nn) / nn) / n;
}

// Loader's bd0(x, m) = x log(x / m) + m - x >= 0, given diff = x - m exactly (x and m themselves may
// be rounded: beyond 2^53 only diff carries the information).
double bd0(double x, double m, double diff) {
  if (std::abs(diff) < 0.1 * (x + m)) {
    // Series in v = diff / (x + m): bd0 = diff * v + 2 x sum_j v^(2j+1) / (2j + 1).
    double v = diff / (x + m);
    double s = diff * v;
    double ej = 2.0 * x * v;
    v *= v;
    for (int j = 1; j < 1000; ++j) {
      ej *= v;
      const double s1 = s + ej / double(2 * j + 1);
      if (s1 == s) return s1;
      s = s1;
    }
    return s;
  }
  return x * std::log(x / m) - diff;
}

// Inversion: the smallest k with P(K <= k) >= u. For means below 10 the terms stay far above
// underflow and the sum reaches u within 100 terms except for u within 1e-16 of 1.
uint64_t poissonByInversion(double mean, double u) {
  double p = std::exp(-mean), cdf = p;
  uint64_t k = 0;
  while (u > cdf && k < 100) {
    ++k;
    p *= mean / double(k);
    cdf += p;
  }
  return k;
}

// floor(mean) + offset as a count (offset >= -floor(mean)), saturating at UINT64_MAX.
uint64_t toCount(double base, int64_t offset) {
  if (base + double(offset) >= 1.8446744073709552e19) return UINT64_MAX;
  return uint64_t(base) + uint64_t(offset);  // modulo 2^64, exact since the sum is in range
}

}  // namespace

double poissonLogPmf(double mean, int64_t offset) {
  const double base = std::floor(mean);
  const double frac = mean - base;  // exact: Sterbenz
  if (double(offset) < -base) return -INFINITY;
  if (double(offset) == -base) return -mean;  // k = 0
  const double k = base + double(offset);     // only used where its rounding does not matter
  const double diff = double(offset) - frac;  // k - mean, exact while |offset| < 2^52
  return -stirlerr(k) - bd0(k, mean, diff) - 0.5 * std::log(k) - kLogSqrt2Pi;
}

uint64_t drawPoisson(double mean, CellRandom& rng) {
  if (!(mean > 0)) return 0;
  if (mean >= 1.8446744073709552e19) return UINT64_MAX;
  if (mean < 10.0) return poissonByInversion(mean, rng.uniform());

  // PTRS: a transformed-rejection hat around the mode; ~89 % of candidates are accepted by the
  // squeeze without evaluating the probability.
  const double slam = std::sqrt(mean);
  const double b = 0.931 + 2.53 * slam;
  const double a = -0.059 + 0.02483 * b;
  const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
  const double vr = 0.9277 - 3.6224 / (b - 2.0);
  const double base = std::floor(mean);
  const double frac = mean - base;
  for (;;) {
    const double u = rng.uniform() - 0.5;
    const double v = rng.uniform();
    const double us = 0.5 - std::abs(u);
    // k = floor((2a / us + b) u + mean + 0.43), written as base + offset so that offset is exact.
    const double offset_d = std::floor((2.0 * a / us + b) * u + frac + 0.43);
    if (offset_d < -base) continue;  // k < 0
    const int64_t offset = int64_t(offset_d);
    if (us >= 0.07 && v <= vr) return toCount(base, offset);
    if (us < 0.013 && v > us) continue;
    if (std::log(v) + std::log(inv_alpha) - std::log(a / (us * us) + b) <= poissonLogPmf(mean, offset))
      return toCount(base, offset);
  }
}

}  // namespace tessera
