// Fuzz target for wall configurations: an InputError naming the source, or a configuration the whole
// pipeline can trust (wall_config.h): its tile layout, poster layout, window placements and rank
// layout are built without any internal check failing.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/wall_config.h"
#include "wallconfig/window_layout.h"

using namespace tessera;
using namespace tessera::wall;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz-wall.json";
  WallConfig config;
  if (!fuzz::expectInputError(source, [&] { config = parseWallConfig(fuzz::text(data, size), source); }))
    return 0;
  try {
    const TileLayout layout(config);
    posterLayout(layout, config.poster_bezels);
    windowPlacements(config, layout);
    const RankLayout ranks = RankLayout::forJob(config, minimumWorldSize(config.displayCount()) + 1);
    for (int r = 0; r < ranks.worldSize(); ++r) ranks.rolesOf(Rank{r});
    for (int t = 0; t < config.tileCount(); ++t) config.displays.ownerOf(TileId{t});
  } catch (const std::exception& e) {
    fuzz::finding(std::string("a configuration that parsed fails later: ") + e.what());
  }
  return 0;
}
