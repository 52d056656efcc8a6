#include "display/app/bench_model.h"

#include "common/base/error.h"

namespace tessera::cli {

int runBenchModel(const Args&) { throw InputError("--model: not yet"); }

}  // namespace tessera::cli
