// The run-length encoding of tile sub-pixels: exact round trips, the size bound, order-independent
// merging, splitting, and rejection of malformed messages (common/tile_runs.cpp).
#include "common/protocol/tile_runs.h"

#include "support/catch.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "common/protocol/wire.h"

using namespace tessera;

namespace {

// Every position of the rectangle, so a difference anywhere (also an extra active sub-pixel) fails.
bool sameContent(const SubpixelBuffer& a, const SubpixelBuffer& b) {
  if (a.x0() != b.x0() || a.y0() != b.y0() || a.width() != b.width() || a.height() != b.height())
    return false;
  for (int64_t y = 0; y < a.height(); ++y)
    for (int64_t x = 0; x < a.width(); ++x) {
      const Subpixel p = a.at(x, y), q = b.at(x, y);
      if (p.depth != q.depth || p.rgb != q.rgb) return false;
    }
  return true;
}

// Splats about `density` x area particles at random positions; depths come from a small set so that
// depth ties (broken by colour) happen often.
void fillRandom(SubpixelBuffer& b, double density, uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int64_t> ux(0, b.width() - 1), uy(0, b.height() - 1);
  std::uniform_int_distribution<int> udepth(1, 16);
  std::uniform_int_distribution<uint32_t> urgb(0, 7);
  const int64_t n = std::max<int64_t>(1, int64_t(density * double(b.width() * b.height())));
  for (int64_t i = 0; i < n; ++i)
    b.splat(b.x0() + ux(rng), b.y0() + uy(rng), 0.25f * float(udepth(rng)), urgb(rng) * 0x00202020u);
}

void fillDense(SubpixelBuffer& b) {
  for (int64_t y = 0; y < b.height(); ++y)
    for (int64_t x = 0; x < b.width(); ++x)
      b.splat(b.x0() + x, b.y0() + y, float(x + y) + 0.5f, uint32_t(x * 7 + y));
}

void fillCheckerboard(SubpixelBuffer& b) {
  for (int64_t y = 0; y < b.height(); ++y)
    for (int64_t x = (y & 1); x < b.width(); x += 2)
      b.splat(b.x0() + x, b.y0() + y, 1.0f + float(x), uint32_t(y));
}

SubpixelBuffer emptyLike(const SubpixelBuffer& b) {
  return SubpixelBuffer(b.x0(), b.y0(), b.width(), b.height());
}

SubpixelBuffer roundTrip(const SubpixelBuffer& b, uint32_t max_subpixels = 1u << 22) {
  SubpixelBuffer out = emptyLike(b);
  for (const auto& m : encodeTileRuns(b, 5, 2, 9, max_subpixels)) mergeTileRuns(m, out);
  return out;
}

// A tile-runs message written by hand, for malformed cases.
std::vector<uint8_t> craft(const std::vector<std::pair<uint64_t, uint32_t>>& runs,
                           const std::vector<Subpixel>& subpixels, uint32_t header_subpixels) {
  WireWriter w;
  w.u8(uint8_t(MessageKind::TileRuns));
  w.u64(1);
  w.u32(0);
  w.u32(3);
  w.u32(uint32_t(runs.size()));
  w.u32(header_subpixels);
  for (const auto& [start, length] : runs) {
    w.u64(start);
    w.u32(length);
  }
  for (const Subpixel& s : subpixels) {
    w.f32(s.depth);
    w.u32(s.rgb);
  }
  return w.take();
}

struct Size {
  int64_t w, h;
};
// Odd sizes that are not multiples of the 32-sub-pixel block, block-aligned sizes, single rows/columns.
const std::vector<Size> kSizes = {{1, 1},   {1, 77},  {77, 1},  {31, 33},  {32, 32},
                                  {33, 31}, {64, 96}, {100, 7}, {257, 129}};

}  // namespace

TEST_CASE("Row-major iteration visits exactly the active sub-pixels in increasing index order") {
  for (const Size s : kSizes) {
    SubpixelBuffer b(-40, 13, s.w, s.h);
    fillRandom(b, 0.2, uint32_t(s.w * 1000 + s.h));
    uint64_t visited = 0;
    int64_t last = -1;
    bool ordered = true, consistent = true;
    b.forEachActiveRowMajor([&](int64_t x, int64_t y, const Subpixel& p) {
      const int64_t index = y * b.width() + x;
      ordered = ordered && index > last;
      last = index;
      const Subpixel q = b.at(x, y);
      consistent = consistent && p.depth == q.depth && p.rgb == q.rgb && p.depth != SubpixelBuffer::kEmpty;
      ++visited;
    });
    CHECK(ordered);
    CHECK(consistent);
    CHECK(visited == b.activeCount());
  }
}

TEST_CASE("Encoding then merging into an empty buffer reproduces the buffer exactly") {
  SECTION("random sparse buffers of several sizes") {
    for (const Size s : kSizes)
      for (const double density : {0.01, 0.2, 0.9}) {
        SubpixelBuffer b(1000, 37, s.w, s.h);
        fillRandom(b, density, uint32_t(s.w * 31 + s.h * 7) + uint32_t(density * 100));
        const SubpixelBuffer out = roundTrip(b);
        INFO(s.w << " x " << s.h << " at density " << density);
        CHECK(sameContent(b, out));
        // Only the blocks that hold active sub-pixels are allocated at the receiver.
        CHECK(out.allocatedBlocks() == b.allocatedBlocks());
      }
  }
  SECTION("fully dense buffers") {
    for (const Size s : kSizes) {
      SubpixelBuffer b(0, 0, s.w, s.h);
      fillDense(b);
      CHECK(sameContent(b, roundTrip(b)));
    }
  }
  SECTION("checkerboards") {
    for (const Size s : kSizes) {
      SubpixelBuffer b(3, 5, s.w, s.h);
      fillCheckerboard(b);
      CHECK(sameContent(b, roundTrip(b)));
    }
  }
}

TEST_CASE("A fully dense tile is one run per row, because runs never wrap to the next row") {
  SubpixelBuffer b(0, 0, 45, 19);
  fillDense(b);
  const auto messages = encodeTileRuns(b, 0, 0, 0);
  REQUIRE(messages.size() == 1);
  const TileRunsHeader h = peekTileRunsHeader(messages[0]);
  CHECK(h.runs == 19);
  CHECK(h.subpixels == 45 * 19);
  CHECK(messages[0].size() == kTileRunsHeaderBytes + 19 * kRunBytes + 45 * 19 * kSubpixelBytes);
}

TEST_CASE("An encoded tile never exceeds the worst-case size, and a checkerboard reaches it") {
  for (const Size s : kSizes) {
    SubpixelBuffer random(0, 0, s.w, s.h);
    fillRandom(random, 0.3, uint32_t(s.w + s.h));
    for (const auto& m : encodeTileRuns(random, 0, 0, 0)) {
      const TileRunsHeader h = peekTileRunsHeader(m);
      CHECK(m.size() <= worstCaseEncodedBytes(h.subpixels));
    }
    SubpixelBuffer checker(0, 0, s.w, s.h);
    fillCheckerboard(checker);
    const auto messages = encodeTileRuns(checker, 0, 0, 0);
    REQUIRE(messages.size() == 1);
    CHECK(messages[0].size() == worstCaseEncodedBytes(checker.activeCount()));
  }
}

TEST_CASE("An empty tile produces no message") {
  SubpixelBuffer b(0, 0, 300, 200);
  CHECK(encodeTileRuns(b, 1, 0, 0).empty());
  b.splat(10, 10, 1.0f, 0xff);
  CHECK(encodeTileRuns(b, 1, 0, 0).size() == 1);
  b.clear();
  CHECK(encodeTileRuns(b, 1, 0, 0).empty());
}

TEST_CASE("The header carries the frame, repetition, tile and counts") {
  SubpixelBuffer b(0, 0, 10, 10);
  b.splat(2, 3, 1.0f, 1);
  b.splat(3, 3, 1.0f, 2);
  b.splat(9, 9, 1.0f, 3);
  const auto messages = encodeTileRuns(b, 0x123456789abcull, 77, 4000000000u);
  REQUIRE(messages.size() == 1);
  CHECK(messages[0][0] == uint8_t(MessageKind::TileRuns));
  const TileRunsHeader h = peekTileRunsHeader(messages[0]);
  CHECK(h.frame_id == 0x123456789abcull);
  CHECK(h.repetition == 77);
  CHECK(h.tile == 4000000000u);
  CHECK(h.runs == 2);
  CHECK(h.subpixels == 3);
  SubpixelBuffer out(0, 0, 10, 10);
  CHECK(mergeTileRuns(messages[0], out) == 3);
}

TEST_CASE("Merging two messages in either order gives identical buffers") {
  for (const Size s : kSizes) {
    SubpixelBuffer a(7, 7, s.w, s.h), b(7, 7, s.w, s.h);
    // Same depth levels in both, so many positions tie in depth and are decided by colour.
    fillRandom(a, 0.5, 11);
    fillRandom(b, 0.5, 12);
    const auto ma = encodeTileRuns(a, 0, 0, 0), mb = encodeTileRuns(b, 0, 0, 0);
    SubpixelBuffer ab = emptyLike(a), ba = emptyLike(a);
    for (const auto& m : ma) mergeTileRuns(m, ab);
    for (const auto& m : mb) mergeTileRuns(m, ab);
    for (const auto& m : mb) mergeTileRuns(m, ba);
    for (const auto& m : ma) mergeTileRuns(m, ba);
    CHECK(sameContent(ab, ba));
    // ... and the same as the in-memory depth merge.
    SubpixelBuffer direct = emptyLike(a);
    direct.mergeFrom(a);
    direct.mergeFrom(b);
    CHECK(sameContent(ab, direct));
  }
}

TEST_CASE("Splitting by max_subpixels gives messages that merge to the same buffer") {
  SubpixelBuffer b(100, 200, 257, 129);
  fillRandom(b, 0.4, 99);
  const uint64_t active = b.activeCount();
  for (const uint32_t max : {1u, 7u, 1000u, uint32_t(active - 1), uint32_t(active)}) {
    const auto messages = encodeTileRuns(b, 0, 0, 0, max);
    CHECK(messages.size() == (active + max - 1) / max);
    uint64_t total = 0;
    for (const auto& m : messages) {
      const TileRunsHeader h = peekTileRunsHeader(m);
      CHECK(h.subpixels <= max);
      CHECK(m.size() <= worstCaseEncodedBytes(h.subpixels));
      total += h.subpixels;
    }
    CHECK(total == active);
    CHECK(sameContent(b, roundTrip(b, max)));
  }
}

TEST_CASE("Run starts beyond 2^32 survive the round trip") {
  // 70000^2 sub-pixels (a 4375^2-pixel tile at L = 16) index past 32 bits.
  SubpixelBuffer b(0, 0, 70000, 70000);
  b.splat(69990, 69999, 2.0f, 0x112233);
  b.splat(69991, 69999, 2.5f, 0x445566);
  b.splat(5, 0, 1.0f, 7);
  const auto messages = encodeTileRuns(b, 0, 0, 0);
  REQUIRE(messages.size() == 1);
  CHECK(peekTileRunsHeader(messages[0]).runs == 2);
  SubpixelBuffer out(0, 0, 70000, 70000);
  mergeTileRuns(messages[0], out);
  CHECK(out.activeCount() == 3);
  CHECK(out.at(69991, 69999).rgb == 0x445566);
  CHECK(out.at(69990, 69999).depth == 2.0f);
  CHECK(out.at(5, 0).rgb == 7);
}

TEST_CASE("Malformed tile-runs messages are rejected and leave the buffer unchanged") {
  SubpixelBuffer target(0, 0, 10, 4);
  target.splat(0, 0, 3.0f, 1);
  const SubpixelBuffer before = [&] {
    SubpixelBuffer copy(0, 0, 10, 4);
    copy.mergeFrom(target);
    return copy;
  }();
  const Subpixel p{1.0f, 2};

  SECTION("a run starting outside the buffer") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{40, 1}}, {p}, 1), target), Catch::Contains("outside"));
  }
  SECTION("a run wrapping to the next row") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{8, 3}}, {p, p, p}, 3), target), Catch::Contains("wraps a row"));
  }
  SECTION("a valid run followed by one past the last row") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 2}, {39, 2}}, {p, p, p, p}, 4), target),
                      Catch::Contains("run 1"));
  }
  SECTION("a zero-length run") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 0}, {1, 2}}, {p, p}, 2), target), Catch::Contains("length 0"));
  }
  SECTION("more runs than sub-pixels") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 1}, {2, 1}}, {p}, 1), target),
                      Catch::Contains("2 runs for 1"));
  }
  SECTION("run lengths that do not sum to the sub-pixel count") {
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 1}, {3, 1}}, {p, p, p}, 3), target),
                      Catch::Contains("sum to 2"));
  }
  SECTION("counts that do not match the message size") {
    auto m = craft({{0, 2}}, {p, p}, 2);
    auto truncated = m;
    truncated.pop_back();
    CHECK_THROWS_WITH(mergeTileRuns(truncated, target),
                      Catch::Contains("tile runs") && Catch::Contains("bytes"));
    auto trailing = m;
    trailing.push_back(0);
    CHECK_THROWS_WITH(mergeTileRuns(trailing, target),
                      Catch::Contains("tile runs") && Catch::Contains("bytes"));
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 2}}, {p, p}, 3), target), Catch::Contains("need"));
  }
  SECTION("a truncated header") {
    const auto m = craft({{0, 1}}, {p}, 1);
    for (size_t n = 0; n < kTileRunsHeaderBytes; ++n) {
      const std::span<const uint8_t> prefix(m.data(), n);
      CHECK_THROWS_WITH(mergeTileRuns(prefix, target), Catch::Contains("malformed tile runs message"));
      CHECK_THROWS_WITH(peekTileRunsHeader(prefix), Catch::Contains("malformed tile runs message"));
    }
  }
  SECTION("another message kind") {
    auto m = craft({{0, 1}}, {p}, 1);
    m[0] = uint8_t(MessageKind::EndOfRepetition);
    CHECK_THROWS_WITH(mergeTileRuns(m, target), Catch::Contains("end-of-repetition"));
  }
  SECTION("non-finite depths") {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 2}}, {p, {nan, 1}}, 2), target),
                      Catch::Contains("non-finite"));
    CHECK_THROWS_WITH(mergeTileRuns(craft({{0, 1}}, {{inf, 1}}, 1), target), Catch::Contains("non-finite"));
  }
  SECTION("a message from a larger tile") {
    SubpixelBuffer big(0, 0, 20, 4);
    big.splat(15, 3, 1.0f, 1);  // index 75: past the 40 sub-pixels of the target
    CHECK_THROWS_WITH(mergeTileRuns(encodeTileRuns(big, 0, 0, 0)[0], target), Catch::Contains("outside"));
  }
  CHECK(sameContent(target, before));
  CHECK(target.allocatedBlocks() == before.allocatedBlocks());
}
