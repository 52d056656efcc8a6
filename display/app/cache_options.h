// --cache-mb: the budget of the cell summaries a process or compute rank keeps across frames
// (compute/sampling/plan_cache.h). It changes no particle, only the time of frames after the first.
#pragma once

#include <cstddef>

#include "display/app/args.h"

namespace tessera::cli {

// Declares --cache-mb (default kDefaultCacheBytes in MiB).
void addCacheOption(Args& args);
// The budget in bytes (0: no cache). Throws InputError unless it is an integer in [0, 2^20] MiB.
size_t cacheBytes(const Args& args);

}  // namespace tessera::cli
