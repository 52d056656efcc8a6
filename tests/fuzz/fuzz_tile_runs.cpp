// Fuzz target for the tile runs a display rank merges (kTagTileData): peekTileRunsHeader and
// mergeTileRuns into a tile's sub-pixel buffer whose size the header's tile and repetition fields pick
// (1 to 97 by 1 to 61 sub-pixels, so runs fall inside, across and outside it). A rejected message is a
// RuntimeError saying "malformed" and leaves the buffer as it was; an accepted one merges exactly the
// sub-pixels its header counts, each kept only where it is nearer than what was there.
#include <algorithm>
#include <cstdint>
#include <span>
#include <tuple>
#include <vector>

#include "common/model/subpixel_buffer.h"
#include "common/protocol/tile_runs.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {
using Content = std::vector<std::tuple<int64_t, int64_t, float, uint32_t>>;
Content content(const SubpixelBuffer& b) {
  Content c;
  b.forEachActiveRowMajor(
      [&](int64_t x, int64_t y, const Subpixel& s) { c.emplace_back(x, y, s.depth, s.rgb); });
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> message(data, size);
  TileRunsHeader header;
  if (!fuzz::expectMalformed([&] { header = peekTileRunsHeader(message); })) return 0;

  SubpixelBuffer buffer(3 * 64, 5 * 64, 1 + header.tile % 97, 1 + header.repetition % 61);
  // Something already there, as from another compute rank: a diagonal at depth 0.5.
  for (int64_t i = 0; i < std::min(buffer.width(), buffer.height()); ++i) buffer.splat(i, i, 0.5f, 0xabcdef);
  const Content before = content(buffer);

  uint64_t merged = 0;
  if (!fuzz::expectMalformed([&] { merged = mergeTileRuns(message, buffer); })) {
    if (content(buffer) != before) fuzz::finding("a rejected message changed the buffer");
    return 0;
  }
  if (merged != header.subpixels) fuzz::finding("merged a count other than the header's");
  for (const auto& [x, y, depth, rgb] : before)
    if (buffer.at(x, y).depth > depth) fuzz::finding("a merge made a sub-pixel farther");
  return 0;
}
