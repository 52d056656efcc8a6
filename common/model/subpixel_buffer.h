// A depth buffer at sub-pixel resolution over a rectangle of the canvas, stored in 32 x 32 blocks that
// are allocated when the first particle lands in them: memory follows the area particles cover, not the
// canvas size x L^2 (DESIGN.md sections 3 and 9).
//
// The depth test keeps the smaller (depth, colour) pair: a total order on what is stored, so the result
// does not depend on the order in which particles arrive (ties in depth are broken by colour, and a tie
// in both leaves the same content whichever particle wins).
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace tessera {

struct Subpixel {
  float depth;
  uint32_t rgb;  // 0x00RRGGBB
};

// A colour with components in [0, 1] as 0x00RRGGBB, each rounded to 8 bits (the colour a particle
// stores, and the background the resolve fills in).
inline uint32_t packRgb(const glm::dvec3& rgb) {
  auto q = [](double c) { return uint32_t(std::clamp(c, 0.0, 1.0) * 255.0 + 0.5); };
  return (q(rgb.x) << 16) | (q(rgb.y) << 8) | q(rgb.z);
}

inline bool closer(const Subpixel& a, const Subpixel& b) {
  return a.depth < b.depth || (a.depth == b.depth && a.rgb < b.rgb);
}

class SubpixelBuffer {
 public:
  static constexpr int kBlockShift = 5;
  static constexpr int kBlock = 1 << kBlockShift;  // block side in sub-pixels
  static constexpr float kEmpty = __builtin_inff();
  // Blocks are found through a two-level directory: a dense grid of groups of 16 x 16 blocks, each
  // group's table of block pointers allocated with its first block. A 4096^2 tile at L = 16 then costs
  // 128 KiB of directory, not 32 MiB, and memory still follows the covered area.
  static constexpr int kGroupShift = 4;
  static constexpr int kGroup = 1 << kGroupShift;  // group side in blocks

  // The rectangle [x0, x0 + width) x [y0, y0 + height) of canvas sub-pixel coordinates. If
  // `allocated_bytes` is given, the bytes of blocks and groups this buffer allocates are added to it
  // and subtracted when they are released (a running total over several buffers).
  SubpixelBuffer(int64_t x0, int64_t y0, int64_t width, int64_t height, size_t* allocated_bytes = nullptr);
  // The sub-pixels of canvas pixels [x, x + width) x [y, y + height) at sub-pixel level `level` (a tile's
  // buffer, on both sides of the wire).
  static SubpixelBuffer forPixels(int x, int y, int width, int height, int level,
                                  size_t* allocated_bytes = nullptr) {
    return SubpixelBuffer(int64_t(x) * level, int64_t(y) * level, int64_t(width) * level,
                          int64_t(height) * level, allocated_bytes);
  }
  ~SubpixelBuffer();
  SubpixelBuffer(SubpixelBuffer&& other) noexcept;
  SubpixelBuffer& operator=(SubpixelBuffer&&) = delete;
  SubpixelBuffer(const SubpixelBuffer&) = delete;

  int64_t x0() const { return x0_; }
  int64_t y0() const { return y0_; }
  int64_t width() const { return width_; }
  int64_t height() const { return height_; }

  // Depth test at canvas sub-pixel (sx, sy); ignored outside the rectangle.
  void splat(int64_t sx, int64_t sy, float depth, uint32_t rgb) {
    const int64_t x = sx - x0_, y = sy - y0_;
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    depthTest(slotLocal(x, y), {depth, rgb});
  }
  // The same for a sub-pixel the caller knows is inside the rectangle (the projection checked it).
  void splatInside(int64_t sx, int64_t sy, float depth, uint32_t rgb) {
    depthTest(slotLocal(sx - x0_, sy - y0_), {depth, rgb});
  }
  // The storage of canvas sub-pixel (sx, sy), inside the rectangle (its block allocated if need be): a
  // batch can look its slots up, prefetch them, and depth-test them once they are in cache.
  Subpixel& slotInside(int64_t sx, int64_t sy) { return slotLocal(sx - x0_, sy - y0_); }
  // The depth test at one slot.
  static void depthTest(Subpixel& s, const Subpixel& candidate) {
    if (closer(candidate, s)) s = candidate;
  }

  // Depth-tests the n sub-pixels src[0, n) against local coordinates (x, y) .. (x + n - 1, y), which the
  // caller guarantees lie inside the rectangle (one row): the result of n splat() calls, with one block
  // lookup per block the row segment crosses instead of one per sub-pixel (the display's merge of runs).
  void mergeRow(int64_t x, int64_t y, const Subpixel* src, int64_t n) {
    const int64_t row_offset = (y & (kBlock - 1)) << kBlockShift;
    while (n > 0) {
      const int64_t in_block = x & (kBlock - 1);
      const int64_t m = std::min<int64_t>(n, kBlock - in_block);
      Subpixel* dst = blockFor(x, y) + row_offset + in_block;
      for (int64_t i = 0; i < m; ++i)
        if (closer(src[i], dst[i])) dst[i] = src[i];
      x += m;
      src += m;
      n -= m;
    }
  }
  // Keeps the closer of this and `other` at every sub-pixel (same rectangle required).
  void mergeFrom(const SubpixelBuffer& other);
  // The sub-pixel at local coordinates (x, y); depth kEmpty if nothing landed there.
  Subpixel at(int64_t x, int64_t y) const {
    const Subpixel* b = block(x >> kBlockShift, y >> kBlockShift);
    if (!b) return {kEmpty, 0};
    return b[((y & (kBlock - 1)) << kBlockShift) | (x & (kBlock - 1))];
  }
  // Calls f(local_x, local_y, const Subpixel&) for every active sub-pixel, visiting only allocated
  // blocks: groups in row-major order, their blocks in row-major order, the sub-pixels of a block in
  // row-major order (a deterministic order).
  template <class F>
  void forEachActive(F&& f) const {
    for (int64_t gi = 0; gi < int64_t(groups_.size()); ++gi) {
      const Group* g = groups_[size_t(gi)].get();
      if (!g) continue;
      const int64_t gx = gi % groups_x_, gy = gi / groups_x_;
      for (int k = 0; k < kGroup * kGroup; ++k) {
        const Subpixel* b = g->blocks[k];
        if (!b) continue;
        const int64_t bx = (gx << kGroupShift) + (k & (kGroup - 1)),
                      by = (gy << kGroupShift) + (k >> kGroupShift);
        for (int ry = 0; ry < kBlock; ++ry)
          forEachInRow(b + (ry << kBlockShift),
                       [&](int rx, const Subpixel& s) { f(bx * kBlock + rx, by * kBlock + ry, s); });
      }
    }
  }
  // Calls f(local_x, local_y, const Subpixel&) for every active sub-pixel in row-major order of the
  // whole rectangle (index y * width + x increasing), the order the run-length encoder needs. Only
  // allocated blocks are visited: per row of blocks, the allocated ones are listed once, so an empty
  // region costs one pointer test per group or block, not one per sub-pixel.
  template <class F>
  void forEachActiveRowMajor(F&& f) const {
    std::vector<const Subpixel*> row_blocks;
    std::vector<int64_t> row_bx;
    for (int64_t by = 0; by < blocks_y_; ++by) {
      row_blocks.clear();
      row_bx.clear();
      const int64_t gy = by >> kGroupShift;
      for (int64_t gx = 0; gx < groups_x_; ++gx) {
        const Group* g = groups_[size_t(gy * groups_x_ + gx)].get();
        if (!g) continue;
        for (int i = 0; i < kGroup; ++i) {
          const Subpixel* b = g->blocks[((by & (kGroup - 1)) << kGroupShift) | i];
          if (b) row_blocks.push_back(b), row_bx.push_back((gx << kGroupShift) + i);
        }
      }
      if (row_blocks.empty()) continue;
      const int64_t rows = std::min<int64_t>(kBlock, height_ - by * kBlock);
      // A block row is 4 cache lines 8 KiB from the next block's: too short a stream for the hardware
      // prefetcher, so without help every row waits for memory. The row kAhead visits ahead is
      // prefetched (wrapping to the next row of sub-pixels).
      constexpr size_t kAhead = 8;
      const size_t n = row_blocks.size();
      for (int64_t ry = 0; ry < rows; ++ry) {
        const int64_t y = by * kBlock + ry;
        for (size_t k = 0; k < n; ++k) {
          const size_t ahead = k + kAhead;
          const int64_t ahead_ry = ry + int64_t(ahead / n);
          if (ahead_ry < rows) prefetchRow(row_blocks[ahead % n] + (ahead_ry << kBlockShift));
          const int64_t x0 = row_bx[k] * kBlock;
          forEachInRow(row_blocks[k] + (ry << kBlockShift),
                       [&](int rx, const Subpixel& s) { f(x0 + rx, y, s); });
        }
      }
    }
  }
  // Bit i set where the block row's sub-pixel i is active (depth not kEmpty; slots outside the rectangle
  // are never written, so they stay empty). Branch-free: rows are mostly empty and their active
  // sub-pixels scattered, so a test per slot mispredicts (it was most of the encoder's time).
  static uint32_t activeMask(const Subpixel* row) {
    static_assert(kBlock == 32, "a block row's mask is 32 bits");
    uint32_t mask = 0;
#if defined(__SSE2__)
    const __m128 empty = _mm_set1_ps(kEmpty);
    for (int i = 0; i < kBlock; i += 4) {
      // Four sub-pixels {depth, rgb}: their depths are the even lanes of two loads.
      const __m128 a = _mm_loadu_ps(&row[i].depth), b = _mm_loadu_ps(&row[i + 2].depth);
      const __m128 depths = _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0));
      mask |= uint32_t(_mm_movemask_ps(_mm_cmpneq_ps(depths, empty))) << i;
    }
#else
    for (int i = 0; i < kBlock; ++i) mask |= uint32_t(row[i].depth != kEmpty) << i;
#endif
    return mask;
  }
  void clear();  // releases all blocks
  uint64_t activeCount() const;
  size_t allocatedBlocks() const {
    return allocated_;
  }
  // Bytes held: the directory, the groups' tables and the blocks.
  size_t memoryBytes() const;

 private:
  struct Group {
    Subpixel* blocks[kGroup * kGroup] = {};  // in chunks_
  };
  Subpixel& slotLocal(int64_t x, int64_t y) {
    // Particles come cell by cell, so most land in the block of the one before: try it first.
    const int64_t key = ((y >> kBlockShift) << 32) | (x >> kBlockShift);
    Subpixel* block = key == last_key_ ? last_block_ : blockFor(x, y);
    last_key_ = key;
    last_block_ = block;
    return block[((y & (kBlock - 1)) << kBlockShift) | (x & (kBlock - 1))];
  }

  const Subpixel* block(int64_t bx, int64_t by) const {
    const Group* g = groups_[size_t((by >> kGroupShift) * groups_x_ + (bx >> kGroupShift))].get();
    return g ? g->blocks[((by & (kGroup - 1)) << kGroupShift) | (bx & (kGroup - 1))] : nullptr;
  }
  Subpixel* blockFor(int64_t x, int64_t y) {
    const int64_t bx = x >> kBlockShift, by = y >> kBlockShift;
    auto& g = groups_[size_t((by >> kGroupShift) * groups_x_ + (bx >> kGroupShift))];
    if (!g) allocateGroup(g);
    auto& b = g->blocks[((by & (kGroup - 1)) << kGroupShift) | (bx & (kGroup - 1))];
    if (!b) b = allocate();
    return b;
  }
  static void prefetchRow(const Subpixel* row) {
    for (int line = 0; line < kBlock * int(sizeof(Subpixel)); line += 64)
      __builtin_prefetch(reinterpret_cast<const char*>(row) + line);
  }
  // Calls f(x in the row, const Subpixel&) for the active sub-pixels of a block row, left to right.
  template <class F>
  static void forEachInRow(const Subpixel* row, F&& f) {
    for (uint32_t mask = activeMask(row); mask != 0; mask &= mask - 1) {
      const int rx = std::countr_zero(mask);
      f(rx, row[rx]);
    }
  }
  void allocateGroup(std::unique_ptr<Group>& g);
  Subpixel* allocate();  // an empty block

  int64_t x0_, y0_, width_, height_, blocks_x_, blocks_y_, groups_x_, groups_y_;
  std::vector<std::unique_ptr<Group>> groups_;
  size_t allocated_ = 0, allocated_groups_ = 0;
  // Blocks are carved from pooled 2 MiB chunks (common/base/chunk_pool.h), in the order they are
  // first touched; the last chunk has blocks left from allocated_ % kChunkBlocks on.
  std::vector<void*> chunks_;
  size_t* allocated_bytes_ = nullptr;
  int64_t last_key_ = -1;  // the block slotLocal used last (reset when blocks are released)
  Subpixel* last_block_ = nullptr;
};

}  // namespace tessera
