// Poisson-distributed particle counts (DESIGN.md section 2): the opacity law of eq. 4,
// 1 - exp(-rho A dt), is the probability that a Poisson process puts at least one particle into a
// ray segment, so the count drawn for a cell must be Poisson with the cell's expected count N (eq. 8)
// as its mean. Exact for every mean up to 64-bit counts, and a pure function of the random stream.
#pragma once

#include <cstdint>

#include "common/base/counter_rng.h"

namespace tessera {

// A Poisson(mean) variate from `rng`. Means below 10: inversion of the distribution function (one
// uniform). Larger means: Hoermann's transformed rejection with squeeze (PTRS, 1993; about 2.3
// uniforms on average), whose acceptance test uses the log-probability in Loader's form (stirlerr and
// bd0, 2000), computed relative to floor(mean) so that it stays exact where mean, k and lgamma(k + 1)
// are far beyond 2^53. Non-positive or NaN means give 0; means beyond 2^64 saturate at UINT64_MAX.
uint64_t drawPoisson(double mean, CellRandom& rng);

// log P(K = floor(mean) + offset) for K ~ Poisson(mean), accurate to a few ulps for every mean
// (exposed for the tests: the distribution the sampler is checked against).
double poissonLogPmf(double mean, int64_t offset);

}  // namespace tessera
