#include "display/compositing/pixel_accumulator.h"

#include "common/base/error.h"

namespace tessera {

PixelAccumulator::PixelAccumulator(int x0, int y0, int width, int height, int level)
    : x0_(x0),
      y0_(y0),
      width_(width),
      height_(height),
      level_(level),
      sum_(size_t(width) * size_t(height) * 3, 0),
      active_(size_t(width) * size_t(height), 0) {
  TESSERA_CHECK(width > 0 && height > 0 && level > 0);
}

void PixelAccumulator::addEmpty() {
  TESSERA_CHECK_LE(uint64_t(repetitions_ + 1) * uint64_t(level_) * uint64_t(level_), kMaxSamplesPerPixel);
  ++repetitions_;
}

uint64_t PixelAccumulator::add(const SubpixelBuffer& buffer) {
  TESSERA_CHECK_EQ(buffer.x0(), int64_t(x0_) * level_);
  TESSERA_CHECK_EQ(buffer.y0(), int64_t(y0_) * level_);
  TESSERA_CHECK_EQ(buffer.width(), int64_t(width_) * level_);
  TESSERA_CHECK_EQ(buffer.height(), int64_t(height_) * level_);
  TESSERA_CHECK_LE(uint64_t(repetitions_ + 1) * uint64_t(level_) * uint64_t(level_), kMaxSamplesPerPixel);
  uint64_t active = 0;
  buffer.forEachActive([&](int64_t x, int64_t y, const Subpixel& s) {
    const size_t pixel = size_t(y / level_) * size_t(width_) + size_t(x / level_);
    sum_[pixel * 3 + 0] += (s.rgb >> 16) & 0xff;
    sum_[pixel * 3 + 1] += (s.rgb >> 8) & 0xff;
    sum_[pixel * 3 + 2] += s.rgb & 0xff;
    ++active_[pixel];
    ++active;
  });
  ++repetitions_;
  return active;
}

Image PixelAccumulator::resolve(uint32_t background_rgb) const {
  Image img(width_, height_);
  const uint64_t total = uint64_t(level_) * uint64_t(level_) * uint64_t(repetitions_ > 0 ? repetitions_ : 1);
  const uint64_t bg[3] = {(background_rgb >> 16) & 0xff, (background_rgb >> 8) & 0xff, background_rgb & 0xff};
  for (size_t p = 0; p < active_.size(); ++p) {
    const uint64_t empty = total - (repetitions_ > 0 ? active_[p] : 0);
    for (int c = 0; c < 3; ++c) {
      const uint64_t sum = (repetitions_ > 0 ? uint64_t(sum_[p * 3 + c]) : 0) + empty * bg[c];
      img.rgb[p * 3 + c] = uint8_t((2 * sum + total) / (2 * total));  // round to nearest
    }
  }
  return img;
}

std::vector<double> PixelAccumulator::mean(uint32_t background_rgb) const {
  std::vector<double> out(sum_.size());
  const uint64_t total = uint64_t(level_) * uint64_t(level_) * uint64_t(repetitions_ > 0 ? repetitions_ : 1);
  const uint64_t bg[3] = {(background_rgb >> 16) & 0xff, (background_rgb >> 8) & 0xff, background_rgb & 0xff};
  for (size_t p = 0; p < active_.size(); ++p)
    for (int c = 0; c < 3; ++c) {
      const uint64_t empty = total - active_[p];
      out[p * 3 + c] = double(uint64_t(sum_[p * 3 + c]) + empty * bg[c]) / (255.0 * double(total));
    }
  return out;
}

}  // namespace tessera
