#include "common/base/counter_rng.h"

#include <cmath>
#include <set>

#include "support/catch.h"

using namespace tessera;

TEST_CASE("Philox4x64-10 matches the Random123 known-answer vectors") {
  // Known-answer tests from Random123's kat_vectors (philox4x64, 10 rounds).
  CHECK(philox4x64({0, 0, 0, 0}, {0, 0}) ==
        std::array<uint64_t, 4>{0x16554d9eca36314cull, 0xdb20fe9d672d0fdcull, 0xd7e772cee186176bull,
                                0x7e68b68aec7ba23bull});
  const uint64_t ones = ~uint64_t(0);
  CHECK(philox4x64({ones, ones, ones, ones}, {ones, ones}) ==
        std::array<uint64_t, 4>{0x87b092c3013fe90bull, 0x438c3c67be8d0224ull, 0x9cc7d7c69cd777b6ull,
                                0xa09caebf594f0ba0ull});
  CHECK(
      philox4x64({0x243f6a8885a308d3ull, 0x13198a2e03707344ull, 0xa4093822299f31d0ull, 0x082efa98ec4e6c89ull},
                 {0x452821e638d01377ull, 0xbe5466cf34e90c6cull}) ==
      std::array<uint64_t, 4>{0xa528f45403e61d95ull, 0x38c72dbd566e9788ull, 0xa5a1610e72fd18b5ull,
                              0x57bd43b5e52b7fe6ull});
}

TEST_CASE("a cell's random stream depends only on seed, cell, repetition and sample") {
  CellRandom a(7, 123456789012ull, 3), b(7, 123456789012ull, 3);
  for (int i = 0; i < 100; ++i) CHECK(a.uniform() == b.uniform());
  CellRandom other_cell(7, 123456789013ull, 3), other_rep(7, 123456789012ull, 4),
      other_seed(8, 123456789012ull, 3), sample0(7, 123456789012ull, 3, 0);
  CellRandom ref(7, 123456789012ull, 3);
  const double r = ref.uniform();
  CHECK(other_cell.uniform() != r);
  CHECK(other_rep.uniform() != r);
  CHECK(other_seed.uniform() != r);
  // The cell's own stream is not the stream of any of its samples.
  CHECK(sample0.uniform() != r);
  // Samples are independent streams, whatever their index: 5 and 2^32 + 5 differ (a 32-bit sample
  // index would alias them).
  CellRandom s5(7, 1, 0, 5), s5_high(7, 1, 0, (uint64_t(1) << 32) + 5), s5_again(7, 1, 0, 5);
  const double v5 = s5.uniform();
  CHECK(s5_high.uniform() != v5);
  CHECK(s5_again.uniform() == v5);
}

TEST_CASE("a stream does not repeat after 2^32 blocks (64-bit draw counter)") {
  // With a 32-bit counter, block 2^32 is block 0 again: a cell drawing more than 2^34 numbers would
  // repeat its particles exactly.
  for (uint64_t start : {uint64_t(1) << 32, (uint64_t(1) << 32) + 1, uint64_t(1) << 63}) {
    CellRandom first(3, 9, 1, 77), later(3, 9, 1, 77);
    later.seekBlock(start);
    const uint64_t back = start % 4096;
    first.seekBlock(back);
    int same = 0;
    for (int i = 0; i < 8; ++i) {
      const double a = first.uniform(), b = later.uniform();
      same += a == b;
    }
    CHECK(same < 8);
    CHECK(later.blocksDrawn() == start + 2);
  }
  // Seeking reproduces the stream: block b read directly equals block b read in sequence.
  CellRandom seq(3, 9, 1, 77), direct(3, 9, 1, 77);
  for (int i = 0; i < 4 * 10; ++i) seq.uniform();
  direct.seekBlock(10);
  for (int i = 0; i < 4; ++i) CHECK(seq.uniform() == direct.uniform());
}

TEST_CASE("uniforms lie in the open unit interval and have mean one half") {
  CellRandom rng(1, 2, 0);
  double sum = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    REQUIRE(u > 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  // Standard error of the mean is sqrt(1/12 / n); 5 sigma: false-alarm rate below 1e-6.
  CHECK(std::abs(sum / n - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
  // The extremes of the mapping stay inside (0, 1).
  CHECK((double(0) + 0.5) * (1.0 / 4503599627370496.0) > 0.0);
  CHECK((double((uint64_t(1) << 52) - 1) + 0.5) * (1.0 / 4503599627370496.0) < 1.0);
}

TEST_CASE("rewind restarts a stream, keeping its first block") {
  // After any number of draws (within the first block, across several) the stream gives its first
  // values again, as a new stream of the same cell and repetition does.
  for (int drawn : {0, 1, 3, 4, 5, 11}) {
    CellRandom fresh(7, 42, 3), used(7, 42, 3);
    for (int i = 0; i < drawn; ++i) (void)used.uniform();
    used.rewind();
    INFO(drawn << " drawn before the rewind");
    for (int i = 0; i < 10; ++i) CHECK(used.uniform() == fresh.uniform());
    CHECK(used.blocksDrawn() == fresh.blocksDrawn());
  }
  // After a seek with nothing drawn there is no first block to keep.
  CellRandom fresh(7, 42, 3), sought(7, 42, 3);
  sought.seekBlock(1);
  sought.rewind();
  for (int i = 0; i < 6; ++i) CHECK(sought.uniform() == fresh.uniform());
}

TEST_CASE("uniforms32 serves a stream's blocks two candidates each: low halves, then high halves") {
  // uniform() gives the top 52 bits of each lane: all of a lane's high half and bits 12-31 of its low
  // half, so the two views of the same stream can be compared bit for bit where they overlap.
  CellRandom wide(7, 42, 3, 11), narrow(7, 42, 3, 11);
  auto bits32 = [](double u) { return uint64_t(u * 0x1p32 - 0.5); };
  for (int block = 0; block < 5; ++block) {
    uint64_t top52[4];
    for (uint64_t& t : top52) t = uint64_t(wide.uniform() * 0x1p52 - 0.5);
    const auto low = narrow.uniforms32(), high = narrow.uniforms32();
    for (size_t lane = 0; lane < 4; ++lane) {
      INFO("block " << block << " lane " << lane);
      CHECK(bits32(high[lane]) == top52[lane] >> 20);
      CHECK(bits32(low[lane]) >> 12 == (top52[lane] & 0xfffff));
    }
  }
  CHECK(narrow.blocksDrawn() == 5);
}

TEST_CASE("32-bit uniforms lie in the open unit interval and have mean one half") {
  CHECK(CellRandom::toUniform32(0) > 0.0);
  CHECK(CellRandom::toUniform32(UINT32_MAX) < 1.0);
  CellRandom rng(1, 2, 0, 9);
  double sum = 0;
  const int n = 400000;
  for (int i = 0; i < n / 4; ++i)
    for (double u : rng.uniforms32()) {
      REQUIRE(u > 0.0);
      REQUIRE(u < 1.0);
      sum += u;
    }
  // Standard error of the mean is sqrt(1/12 / n); 5 sigma: false-alarm rate below 1e-6.
  CHECK(std::abs(sum / n - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
}

TEST_CASE("a pair's block is no block of a sample's or the cell's stream") {
  // The first candidates of samples 2 j and 2 j + 1 come from pairBlock(j), their later ones from
  // their own streams: a pair's block equal to a stream's block would repeat a candidate.
  std::set<uint64_t> lanes;
  size_t expected = 0;
  for (uint64_t j = 0; j < 8; ++j) {
    for (uint64_t b : CellRandom::pairBlock(7, 42, 3, j)) lanes.insert(b >> 12);
    expected += 4;
  }
  for (uint64_t k = 0; k < 16; ++k) {
    CellRandom sample(7, 42, 3, k);
    for (int i = 0; i < 8; ++i) lanes.insert(uint64_t(sample.uniform() * 0x1p52 - 0.5));
    expected += 8;
  }
  CellRandom cell(7, 42, 3);
  for (int i = 0; i < 8; ++i) lanes.insert(uint64_t(cell.uniform() * 0x1p52 - 0.5));
  expected += 8;
  // 52-bit values: a chance collision among these 168 has probability below 1e-11.
  CHECK(lanes.size() == expected);
  // The pair's block depends on seed, cell, repetition and pair alone.
  CHECK(CellRandom::pairBlock(7, 42, 3, 5) == CellRandom::pairBlock(7, 42, 3, 5));
  CHECK(CellRandom::pairBlock(7, 42, 3, 5) != CellRandom::pairBlock(8, 42, 3, 5));
  CHECK(CellRandom::pairBlock(7, 42, 3, 5) != CellRandom::pairBlock(7, 43, 3, 5));
  CHECK(CellRandom::pairBlock(7, 42, 3, 5) != CellRandom::pairBlock(7, 42, 4, 5));
  // The pair index is a whole 64-bit word: pairs j and j + 2^32 differ (a 32-bit index would alias
  // samples k and k + 2^33).
  CHECK(CellRandom::pairBlock(7, 42, 3, 5) != CellRandom::pairBlock(7, 42, 3, (uint64_t(1) << 32) + 5));
}

TEST_CASE("uniforms32 restarts with a stream and never reuses a block's halves") {
  // rewind and seekBlock restart a stream drawn by uniforms32 at a block's low halves; uniform() after
  // uniforms32 takes a new block, and uniforms32 after uniform() too.
  CellRandom fresh(7, 42, 3, 11);
  const auto low0 = fresh.uniforms32(), high0 = fresh.uniforms32(), low1 = fresh.uniforms32();
  for (int drawn : {1, 2, 3}) {
    INFO(drawn << " drawn before the rewind");
    CellRandom used(7, 42, 3, 11), sought(7, 42, 3, 11);
    for (int i = 0; i < drawn; ++i) (void)used.uniforms32(), (void)sought.uniforms32();
    used.rewind();
    sought.seekBlock(0);
    CHECK(used.uniforms32() == low0);
    CHECK(used.uniforms32() == high0);
    CHECK(used.uniforms32() == low1);
    CHECK(sought.uniforms32() == low0);
    CHECK(sought.uniforms32() == high0);
  }
  CellRandom mixed(7, 42, 3, 11), wide(7, 42, 3, 11), narrow(7, 42, 3, 11);
  (void)mixed.uniforms32();          // block 0's low halves
  const double u = mixed.uniform();  // block 1's lane 0, not block 0's
  for (int i = 0; i < 4; ++i) (void)wide.uniform();
  CHECK(u == wide.uniform());
  for (int i = 0; i < 4; ++i) (void)narrow.uniforms32();  // blocks 0 and 1
  CHECK(mixed.uniforms32() == narrow.uniforms32());       // block 2's low halves, not block 1's high
}
