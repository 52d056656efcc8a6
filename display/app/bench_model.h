// `tessera bench --model`: the paper's performance model (section 5.2, eqs. 19-31) extended to walls
// whose tiles are owned by D display ranks. Measures per-unit costs and counts over compute-rank
// counts n in one process, fits T(n, D) by least squares, and predicts the optimal rank count.
#pragma once

#include "display/app/args.h"

namespace tessera::cli {

// Returns the exit status.
int runBenchModel(const Args& args);

}  // namespace tessera::cli
