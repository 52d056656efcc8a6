// Counter-based random numbers (Philox4x32-10, Salmon et al., SC'11): every random number is a pure
// function of (seed, global cell id, repetition, sample index), so an image does not depend on the
// order in which cells are processed, on the number of ranks or threads, or on message arrival.
#pragma once

#include <array>
#include <cstdint>

namespace tessera {

// One Philox4x32-10 block: 4 x 32 random bits from a 128-bit counter and a 64-bit key.
inline std::array<uint32_t, 4> philox4x32(std::array<uint32_t, 4> ctr, std::array<uint32_t, 2> key) {
  constexpr uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    const uint64_t p0 = uint64_t(kM0) * ctr[0];
    const uint64_t p1 = uint64_t(kM1) * ctr[2];
    ctr = {uint32_t(p1 >> 32) ^ ctr[1] ^ key[0], uint32_t(p1), uint32_t(p0 >> 32) ^ ctr[3] ^ key[1],
           uint32_t(p0)};
    key[0] += kW0;
    key[1] += kW1;
  }
  return ctr;
}

// The random stream of one cell in one repetition. Draws are numbered 0, 1, 2, ... (the sample
// index); draw k is the same number whoever computes it, whenever.
class CellRandom {
 public:
  CellRandom(uint64_t seed, uint64_t cell_id, uint32_t repetition)
      : key_{uint32_t(seed), uint32_t(seed >> 32)},
        cell_lo_(uint32_t(cell_id)),
        cell_hi_(uint32_t(cell_id >> 32)),
        repetition_(repetition) {}

  // Uniform in the open interval (0, 1), 32 bits of resolution.
  double uniform() {
    if (lane_ == 4) {
      block_ = philox4x32({cell_lo_, cell_hi_, repetition_, counter_++}, key_);
      lane_ = 0;
    }
    return (double(block_[lane_++]) + 0.5) * (1.0 / 4294967296.0);
  }
  // Number of 4-lane blocks drawn so far (the next sample index is 4 * blocks - unused lanes).
  uint32_t blocksDrawn() const { return counter_; }

 private:
  std::array<uint32_t, 2> key_;
  uint32_t cell_lo_, cell_hi_, repetition_;
  uint32_t counter_ = 0;
  std::array<uint32_t, 4> block_{};
  int lane_ = 4;
};

}  // namespace tessera
