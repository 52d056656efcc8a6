#include "common/model/subpixel_buffer.h"

#include "common/base/error.h"

namespace tessera {

SubpixelBuffer::SubpixelBuffer(int64_t x0, int64_t y0, int64_t width, int64_t height)
    : x0_(x0),
      y0_(y0),
      width_(width),
      height_(height),
      blocks_x_((width + kBlock - 1) >> kBlockShift),
      blocks_y_((height + kBlock - 1) >> kBlockShift),
      blocks_(size_t(blocks_x_ * blocks_y_)) {
  TESSERA_CHECK(width > 0 && height > 0);
}

void SubpixelBuffer::allocate(std::unique_ptr<Subpixel[]>& b) {
  b = std::make_unique_for_overwrite<Subpixel[]>(kBlock * kBlock);  // no zeroing: filled just below
  for (int i = 0; i < kBlock * kBlock; ++i) b[i] = Subpixel{kEmpty, 0};
  ++allocated_;
}

void SubpixelBuffer::mergeFrom(const SubpixelBuffer& other) {
  TESSERA_CHECK(other.x0_ == x0_ && other.y0_ == y0_ && other.width_ == width_ && other.height_ == height_);
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Subpixel* src = other.blocks_[i].get();
    if (!src) continue;
    if (!blocks_[i]) allocate(blocks_[i]);
    Subpixel* dst = blocks_[i].get();
    for (int j = 0; j < kBlock * kBlock; ++j)
      if (closer(src[j], dst[j])) dst[j] = src[j];
  }
}

Subpixel SubpixelBuffer::at(int64_t x, int64_t y) const {
  const Subpixel* b = blocks_[size_t((y >> kBlockShift) * blocks_x_ + (x >> kBlockShift))].get();
  if (!b) return {kEmpty, 0};
  return b[((y & (kBlock - 1)) << kBlockShift) | (x & (kBlock - 1))];
}

void SubpixelBuffer::clear() {
  for (auto& b : blocks_) b.reset();
  allocated_ = 0;
}

uint64_t SubpixelBuffer::activeCount() const {
  uint64_t n = 0;
  forEachActive([&](int64_t, int64_t, const Subpixel&) { ++n; });
  return n;
}

size_t SubpixelBuffer::memoryBytes() const {
  return blocks_.size() * sizeof(blocks_[0]) + allocated_ * kBlock * kBlock * sizeof(Subpixel);
}

}  // namespace tessera
