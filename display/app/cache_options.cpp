#include "display/app/cache_options.h"

#include <string>

#include "common/base/error.h"
#include "compute/sampling/plan_cache.h"

namespace tessera::cli {

namespace {
constexpr long long kMaxCacheMb = 1ll << 20;  // 1 TiB
}  // namespace

void addCacheOption(Args& args) {
  args.option("cache-mb", "N",
              "memory for cell summaries kept across frames, per process or compute rank (MiB; 0: none); the "
              "image is the same with any value",
              std::to_string(kDefaultCacheBytes >> 20));
}

size_t cacheBytes(const Args& args) {
  const long long mb = args.getInt("cache-mb");
  if (mb < 0 || mb > kMaxCacheMb)
    throw InputError("option '--cache-mb' expects an integer in [0, " + std::to_string(kMaxCacheMb) +
                     "], found " + args.get("cache-mb"));
  return size_t(mb) << 20;
}

}  // namespace tessera::cli
