// When the hard-core clamp (eq. 7) matters: the density it caps cannot reach the opacity the TF asks
// for, so the image cannot converge to the reference there however many repetitions are averaged.
#pragma once

#include <cstdint>
#include <string>

namespace tessera {

// The fraction of expected particles above which the clamp is worth a warning.
inline constexpr double kClampWarningFraction = 0.01;

// A one-line warning when clamped cells hold at least kClampWarningFraction of the expected particles,
// else empty: how many, how much, and the L that lifts the clamp (UINT32_MAX: alpha = 1 somewhere,
// which no L lifts).
std::string clampWarning(uint64_t cells_clamped, double expected_clamped, double expected, int level,
                         uint32_t level_unclamped);

}  // namespace tessera
