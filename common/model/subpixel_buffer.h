// A depth buffer at sub-pixel resolution over a rectangle of the canvas, stored in 32 x 32 blocks that
// are allocated when the first particle lands in them: memory follows the area particles cover, not the
// canvas size x L^2 (DESIGN.md sections 3 and 9).
//
// The depth test keeps the smaller (depth, colour) pair: a total order on what is stored, so the result
// does not depend on the order in which particles arrive (ties in depth are broken by colour, and a tie
// in both leaves the same content whichever particle wins).
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

namespace tessera {

struct Subpixel {
  float depth;
  uint32_t rgb;  // 0x00RRGGBB
};

inline bool closer(const Subpixel& a, const Subpixel& b) {
  return a.depth < b.depth || (a.depth == b.depth && a.rgb < b.rgb);
}

class SubpixelBuffer {
 public:
  static constexpr int kBlockShift = 5;
  static constexpr int kBlock = 1 << kBlockShift;  // block side in sub-pixels
  static constexpr float kEmpty = __builtin_inff();

  // The rectangle [x0, x0 + width) x [y0, y0 + height) of canvas sub-pixel coordinates.
  SubpixelBuffer(int64_t x0, int64_t y0, int64_t width, int64_t height);

  int64_t x0() const { return x0_; }
  int64_t y0() const { return y0_; }
  int64_t width() const { return width_; }
  int64_t height() const { return height_; }

  // Depth test at canvas sub-pixel (sx, sy); ignored outside the rectangle.
  void splat(int64_t sx, int64_t sy, float depth, uint32_t rgb) {
    const int64_t x = sx - x0_, y = sy - y0_;
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    Subpixel* block = blockFor(x, y);
    Subpixel& s = block[((y & (kBlock - 1)) << kBlockShift) | (x & (kBlock - 1))];
    const Subpixel candidate{depth, rgb};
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
  Subpixel at(int64_t x, int64_t y) const;
  // Calls f(local_x, local_y, const Subpixel&) for every active sub-pixel, block by block in
  // row-major block order and row-major order inside a block (a deterministic order).
  template <class F>
  void forEachActive(F&& f) const {
    for (int64_t by = 0; by < blocks_y_; ++by)
      for (int64_t bx = 0; bx < blocks_x_; ++bx) {
        const Subpixel* b = blocks_[size_t(by * blocks_x_ + bx)].get();
        if (!b) continue;
        for (int i = 0; i < kBlock * kBlock; ++i) {
          if (b[i].depth == kEmpty) continue;
          f(bx * kBlock + (i & (kBlock - 1)), by * kBlock + (i >> kBlockShift), b[i]);
        }
      }
  }
  // Calls f(local_x, local_y, const Subpixel&) for every active sub-pixel in row-major order of the
  // whole rectangle (index y * width + x increasing), the order the run-length encoder needs. Only
  // allocated blocks are visited: per row of blocks, the allocated ones are listed once, so an empty
  // region costs one pointer test per block, not one per sub-pixel.
  template <class F>
  void forEachActiveRowMajor(F&& f) const {
    std::vector<int64_t> allocated_bx;
    allocated_bx.reserve(size_t(blocks_x_));
    for (int64_t by = 0; by < blocks_y_; ++by) {
      allocated_bx.clear();
      for (int64_t bx = 0; bx < blocks_x_; ++bx)
        if (blocks_[size_t(by * blocks_x_ + bx)]) allocated_bx.push_back(bx);
      if (allocated_bx.empty()) continue;
      const int64_t rows = std::min<int64_t>(kBlock, height_ - by * kBlock);
      for (int64_t ry = 0; ry < rows; ++ry) {
        const int64_t y = by * kBlock + ry;
        for (const int64_t bx : allocated_bx) {
          const Subpixel* row = blocks_[size_t(by * blocks_x_ + bx)].get() + (ry << kBlockShift);
          const int64_t cols = std::min<int64_t>(kBlock, width_ - bx * kBlock);
          for (int64_t rx = 0; rx < cols; ++rx)
            if (row[rx].depth != kEmpty) f(bx * kBlock + rx, y, row[rx]);
        }
      }
    }
  }
  void clear();  // releases all blocks
  uint64_t activeCount() const;
  size_t allocatedBlocks() const { return allocated_; }
  size_t memoryBytes() const;

 private:
  Subpixel* blockFor(int64_t x, int64_t y) {
    auto& b = blocks_[size_t((y >> kBlockShift) * blocks_x_ + (x >> kBlockShift))];
    if (!b) allocate(b);
    return b.get();
  }
  void allocate(std::unique_ptr<Subpixel[]>& b);

  int64_t x0_, y0_, width_, height_, blocks_x_, blocks_y_;
  std::vector<std::unique_ptr<Subpixel[]>> blocks_;
  size_t allocated_ = 0;
};

}  // namespace tessera
