// The blocked sub-pixel buffer: memory follows the covered area (two-level directory), the running byte
// count of several buffers, and the depth test's order independence.
#include "common/model/subpixel_buffer.h"

#include "common/base/chunk_pool.h"

#include "support/catch.h"

#include <algorithm>
#include <iterator>
#include <random>
#include <utility>
#include <vector>

using namespace tessera;

TEST_CASE("a huge tile costs a small directory until particles land, then a block and a group each") {
  // A 4096^2 tile at L = 16: 65536^2 sub-pixels, 4 M blocks. A dense block directory would be 32 MiB.
  size_t counted = 0;
  SubpixelBuffer b = SubpixelBuffer::forPixels(0, 0, 4096, 4096, 16, &counted);
  const size_t empty = b.memoryBytes();
  CHECK(empty <= 256 * 1024);
  CHECK(counted == 0);                        // the directory is the owner's to count
  b.splat(70000 - 1, 65535, 1.0f, 0x123456);  // outside: ignored
  b.splat(65535, 65535, 1.0f, 0x123456);
  b.splat(0, 0, 2.0f, 0x654321);
  CHECK(b.allocatedBlocks() == 2);
  const size_t block = SubpixelBuffer::kBlock * SubpixelBuffer::kBlock * sizeof(Subpixel);
  CHECK(counted == b.memoryBytes() - empty);
  CHECK(counted >= 2 * block);
  // Both blocks come from the first pooled chunk; two groups of 256 block pointers.
  CHECK(counted <= chunk_pool::kChunkBytes + 2 * 8 * 1024);
  CHECK(b.activeCount() == 2);
  CHECK(b.at(65535, 65535).rgb == 0x123456);
  b.clear();
  CHECK(counted == 0);
  CHECK(b.memoryBytes() == empty);
  CHECK(b.at(0, 0).depth == SubpixelBuffer::kEmpty);
}

TEST_CASE("the running count follows allocations and releases across buffers, moves included") {
  size_t counted = 0;
  {
    SubpixelBuffer a(0, 0, 100, 100, &counted), b(0, 0, 100, 100, &counted);
    a.splat(5, 5, 1, 1);
    b.splat(99, 99, 1, 1);
    b.splat(40, 40, 1, 1);
    const size_t after = counted;
    CHECK(after > 0);
    SubpixelBuffer moved(std::move(b));
    CHECK(counted == after);
    a.mergeFrom(moved);
    CHECK(a.activeCount() == 3);
    CHECK(a.allocatedBlocks() == 3);
    // Everything the two buffers hold but their directories (which their owner counts).
    const size_t directory = SubpixelBuffer(0, 0, 100, 100).memoryBytes();
    CHECK(counted == a.memoryBytes() + moved.memoryBytes() - 2 * directory);
  }
  CHECK(counted == 0);  // destroyed buffers give their bytes back
}

TEST_CASE("blocks fill pooled chunks in turn, and a refilled buffer reuses the chunks it released") {
  // 1024^2 sub-pixels: 32 x 32 = 1024 blocks of 8 KiB, four chunks of 256 blocks.
  size_t counted = 0;
  SubpixelBuffer b(0, 0, 1024, 1024, &counted);
  const size_t chunk = chunk_pool::kChunkBytes;
  auto fill = [&](int dx) {  // one sub-pixel in every block, dx from its corner
    for (int y = 0; y < 1024; y += SubpixelBuffer::kBlock)
      for (int x = 0; x < 1024; x += SubpixelBuffer::kBlock)
        b.splat(x + dx, y + 5, float(x + y), uint32_t(x));
  };
  fill(4);
  CHECK(b.allocatedBlocks() == 1024);
  const size_t groups = counted - 4 * chunk;
  CHECK(counted >= 4 * chunk);
  CHECK(groups <= 4 * 8 * 1024);  // four groups of 256 block pointers
  CHECK(b.at(1024 - 32 + 4, 1024 - 32 + 5).rgb == uint32_t(1024 - 32));
  b.clear();
  CHECK(counted == 0);
  const size_t idle = chunk_pool::idleBytes();
  CHECK(idle >= 4 * chunk);
  fill(3);
  CHECK(chunk_pool::idleBytes() == idle - 4 * chunk);  // the same four chunks, no new memory
  CHECK(b.activeCount() == 1024);
  CHECK(b.at(3, 5).depth == 0.0f);
  for (int y = 0; y < 1024; y += SubpixelBuffer::kBlock)  // reused chunks' blocks start empty
    for (int x = 0; x < 1024; x += SubpixelBuffer::kBlock)
      REQUIRE(b.at(x + 4, y + 5).depth == SubpixelBuffer::kEmpty);
}

TEST_CASE("splats in any order leave the same content, and row-major order visits every active sub-pixel") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(0, 299), colour(0, 3);
  std::uniform_real_distribution<float> depth(0, 1);
  struct Splat {
    int x, y;
    float depth;
    uint32_t rgb;
  };
  std::vector<Splat> splats;
  for (int i = 0; i < 5000; ++i)
    splats.push_back({coord(rng), coord(rng) / 3, float(int(depth(rng) * 8)) / 8, uint32_t(colour(rng))});
  SubpixelBuffer forward(10, 20, 300, 100), backward(10, 20, 300, 100);
  for (const Splat& s : splats) forward.splat(10 + s.x, 20 + s.y, s.depth, s.rgb);
  for (auto it = splats.rbegin(); it != splats.rend(); ++it)
    backward.splat(10 + it->x, 20 + it->y, it->depth, it->rgb);
  uint64_t active = 0, previous = 0;
  bool ordered = true;
  forward.forEachActiveRowMajor([&](int64_t x, int64_t y, const Subpixel& s) {
    const uint64_t index = uint64_t(y) * 300 + uint64_t(x);
    ordered = ordered && (active == 0 || index > previous);
    previous = index;
    ++active;
    const Subpixel o = backward.at(x, y);
    CHECK((o.depth == s.depth && o.rgb == s.rgb));
  });
  CHECK(ordered);
  CHECK(active == forward.activeCount());
  CHECK(active == backward.activeCount());
}

TEST_CASE("both visits find exactly the active sub-pixels, whatever the depths and the row's pattern") {
  // The visits skip empty slots by a mask of each block row: compared with a test of every slot.
  const float depths[] = {0.0f, -0.0f, 1e-40f, -1.0f, 3.0e38f, -SubpixelBuffer::kEmpty, 0.25f};
  std::mt19937 rng(11);
  for (const double density : {0.01, 0.3, 0.97}) {
    SubpixelBuffer b(3, 5, 301, 77);  // partial blocks on the right and at the bottom
    std::bernoulli_distribution on(density);
    std::uniform_int_distribution<size_t> pick(0, std::size(depths) - 1);
    for (int y = 0; y < 77; ++y)
      for (int x = 0; x < 301; ++x)
        if (on(rng)) b.splat(3 + x, 5 + y, depths[pick(rng)], uint32_t(x));
    std::vector<std::pair<int64_t, int64_t>> expected, row_major, any_order;
    for (int64_t y = 0; y < 77; ++y)
      for (int64_t x = 0; x < 301; ++x)
        if (b.at(x, y).depth != SubpixelBuffer::kEmpty) expected.emplace_back(y, x);
    b.forEachActiveRowMajor([&](int64_t x, int64_t y, const Subpixel& s) {
      CHECK(s.rgb == uint32_t(x));
      row_major.emplace_back(y, x);
    });
    b.forEachActive([&](int64_t x, int64_t y, const Subpixel&) { any_order.emplace_back(y, x); });
    std::sort(any_order.begin(), any_order.end());
    CHECK(!expected.empty());
    CHECK(row_major == expected);  // and in row-major order
    CHECK(any_order == expected);
  }
  // The mask itself, lane by lane, against the scalar test.
  Subpixel row[SubpixelBuffer::kBlock];
  for (int trial = 0; trial < 200; ++trial) {
    uint32_t want = 0;
    for (int i = 0; i < SubpixelBuffer::kBlock; ++i) {
      const bool active = rng() % 3 == 0;
      row[i] = {active ? depths[rng() % std::size(depths)] : SubpixelBuffer::kEmpty, uint32_t(rng())};
      want |= uint32_t(active) << i;
    }
    REQUIRE(SubpixelBuffer::activeMask(row) == want);
  }
}
