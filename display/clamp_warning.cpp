#include "display/clamp_warning.h"

#include <cstdio>

namespace tessera {

std::string clampWarning(uint64_t cells_clamped, double expected_clamped, double expected, int level,
                         uint32_t level_unclamped) {
  if (cells_clamped == 0 || !(expected > 0) || expected_clamped < kClampWarningFraction * expected) return "";
  char text[320];
  if (level_unclamped == UINT32_MAX)
    std::snprintf(
        text, sizeof text,
        "warning: the hard-core clamp (eq. 7) limits %llu cells holding %.1f %% of the particles; the TF "
        "reaches opacity 1 there, which no L lifts (the image stays more transparent than the reference)",
        (unsigned long long)cells_clamped, 100.0 * expected_clamped / expected);
  else
    std::snprintf(
        text, sizeof text,
        "warning: the hard-core clamp (eq. 7) limits %llu cells holding %.1f %% of the particles at L = %d; "
        "--level %u lifts it (docs/USER_GUIDE.md, the hard-core clamp)",
        (unsigned long long)cells_clamped, 100.0 * expected_clamped / expected, level, level_unclamped);
  return text;
}

}  // namespace tessera
