// Counter-based random numbers (Philox4x64-10, Salmon et al., SC'11): every random number is a pure
// function of (seed, global cell id, repetition, stream kind, sample index, draw index), so an image does not
// depend on the order in which cells are processed, on the number of ranks or threads, on message
// arrival, or on how one cell's particles are split between threads.
//
// The 256-bit counter holds the cell id, the repetition (with the stream kind above it), the sample
// index and the draw index, each in its own 64-bit word, and the seed is the key: no two
// (seed, cell, repetition, kind, sample, draw) give the same block, and no stream ever wraps (a 32-bit
// draw counter repeated after 2^32 blocks, so a cell needing more than ~4e9 particles got duplicates).
// Three kinds: a sample's stream, the cell's own stream, and the blocks that serve the first candidates
// of a pair of samples (pairBlock).
#pragma once

#include <array>
#include <cstdint>

namespace tessera {

// The 64 x 64 -> 128-bit product Philox needs (a GCC/Clang extension, one instruction on x86-64).
__extension__ using Uint128 = unsigned __int128;

// One Philox4x64-10 block: 4 x 64 random bits from a 256-bit counter and a 128-bit key.
inline std::array<uint64_t, 4> philox4x64(std::array<uint64_t, 4> ctr, std::array<uint64_t, 2> key) {
  constexpr uint64_t kM0 = 0xD2E7470EE14C6C93ull, kM1 = 0xCA5A826395121157ull;
  constexpr uint64_t kW0 = 0x9E3779B97F4A7C15ull, kW1 = 0xBB67AE8584CAA73Bull;
  for (int round = 0; round < 10; ++round) {
    const Uint128 p0 = Uint128(kM0) * ctr[0];
    const Uint128 p1 = Uint128(kM1) * ctr[2];
    ctr = {uint64_t(p1 >> 64) ^ ctr[1] ^ key[0], uint64_t(p1), uint64_t(p0 >> 64) ^ ctr[3] ^ key[1],
           uint64_t(p0)};
    key[0] += kW0;
    key[1] += kW1;
  }
  return ctr;
}

// The random stream of one sample of one cell in one repetition. Sample k (k = 0, 1, ...) is the
// stream particle k of the cell draws from (all but its first candidate, which comes from its pair's
// block), so particles [k0, k1) of a cell can be drawn by any thread and come out the same; the cell's
// own draws (its particle count) use a stream of their own. Within a stream draws are numbered 0, 1,
// 2, ... with a 64-bit block counter.
class CellRandom {
 public:
  // The cell's own stream: counts and other per-cell decisions.
  CellRandom(uint64_t seed, uint64_t cell_id, uint32_t repetition)
      : ctr_{cell_id, uint64_t(repetition) | (kCellStream << 32), 0, 0}, key_{seed, 0} {}
  // The stream of sample (particle) `sample` of the cell.
  CellRandom(uint64_t seed, uint64_t cell_id, uint32_t repetition, uint64_t sample)
      : ctr_(sampleCounter(cell_id, repetition, sample)), key_{seed, 0} {}

  // Uniform in the open interval (0, 1) with 52 bits of resolution: (m + 1/2) 2^-52, m < 2^52, so both
  // ends are excluded exactly (1 - 2^-53 is representable).
  double uniform() {
    if (lane_ == 4) {
      block_ = philox4x64(ctr_, key_);
      ++ctr_[3];
      lane_ = 0;
      high_ = false;  // the block's high halves are not uniforms32's
    }
    return toUniform(block_[lane_++]);
  }
  // The uniform a lane of a block gives.
  // (m < 2^52 converts exactly through int64_t, one instruction; an unsigned conversion is several.)
  static double toUniform(uint64_t bits) {
    return (double(int64_t(bits >> 12)) + 0.5) * (1.0 / 4503599627370496.0);
  }
  // A uniform from 32 random bits: (m + 1/2) 2^-32, in the open interval (0, 1) (exact in a double).
  // The sampler's candidates take these: a block then serves two candidates.
  static double toUniform32(uint32_t bits) { return (double(bits) + 0.5) * 0x1p-32; }
  // The block that holds the first candidates of samples 2 j and 2 j + 1 (`pair` = j): four uniforms
  // for each by toUniform32, sample 2 j's from the lanes' low halves and sample 2 j + 1's from their
  // high halves. A stream kind of its own, so it is no block of any sample's stream.
  static std::array<uint64_t, 4> pairBlock(uint64_t seed, uint64_t cell_id, uint32_t repetition,
                                           uint64_t pair) {
    return philox4x64({cell_id, uint64_t(repetition) | (kPairStream << 32), pair, 0}, {seed, 0});
  }
  // Four uniforms of 32 bits (toUniform32): the low halves of a new block, then the high halves of the
  // same block. A stream drawn this way serves the sampler's later candidates, two per block; it is not
  // mixed with uniform().
  std::array<double, 4> uniforms32() {
    if (!high_) {
      block_ = philox4x64(ctr_, key_);
      ++ctr_[3];
      lane_ = 4;
    }
    high_ = !high_;
    return uniforms32Of(block_, !high_);
  }
  // The four uniforms (toUniform32) of a block's low or high halves.
  static std::array<double, 4> uniforms32Of(const std::array<uint64_t, 4>& block, bool high) {
    const int shift = high ? 32 : 0;
    return {toUniform32(uint32_t(block[0] >> shift)), toUniform32(uint32_t(block[1] >> shift)),
            toUniform32(uint32_t(block[2] >> shift)), toUniform32(uint32_t(block[3] >> shift))};
  }
  // Back to the stream's start: the block held kept if it is the first (a count's random number tested
  // before the count is drawn from the same stream is not computed twice). The block held is the first
  // exactly when one block has been computed by uniform() since the start or a seek (lane_ < 4) and
  // the counter stands after block 0; after seekBlock(1) with nothing drawn, or after uniforms32(), it
  // is not (the stream restarts from block 0, low halves first).
  void rewind() {
    if (ctr_[3] == 1 && lane_ < 4) {
      lane_ = 0;
    } else {
      ctr_[3] = 0;
      lane_ = 4;
      high_ = false;
    }
  }
  // Number of 4-lane blocks drawn so far from this stream.
  uint64_t blocksDrawn() const { return ctr_[3]; }
  // Continues the stream at block `block` (draw 4 * block, or 2 * block by uniforms32): a random access
  // that the counter design makes free (the tests use it and blocksDrawn to check that a stream never
  // repeats).
  void seekBlock(uint64_t block) {
    ctr_[3] = block;
    lane_ = 4;
    high_ = false;
  }

 private:
  static constexpr uint64_t kSampleStream = 0, kCellStream = 1, kPairStream = 2;
  // The counter of a sample stream's first block.
  static std::array<uint64_t, 4> sampleCounter(uint64_t cell_id, uint32_t repetition, uint64_t sample) {
    return {cell_id, uint64_t(repetition) | (kSampleStream << 32), sample, 0};
  }
  std::array<uint64_t, 4> ctr_;
  std::array<uint64_t, 2> key_;
  std::array<uint64_t, 4> block_{};
  int lane_ = 4;
  bool high_ = false;  // uniforms32: the held block's high halves are next
};

}  // namespace tessera
