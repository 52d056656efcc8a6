#include "display/compositing/pixel_accumulator.h"

#include <algorithm>

#include "common/base/error.h"

namespace tessera {

PixelAccumulator::PixelAccumulator(int x0, int y0, int width, int height, int level,
                                   std::optional<uint32_t> noise_background)
    : x0_(x0),
      y0_(y0),
      width_(width),
      height_(height),
      level_(level),
      sum_(size_t(width) * size_t(height) * 3, 0),
      active_(size_t(width) * size_t(height), 0),
      noise_background_(noise_background) {
  TESSERA_CHECK(width > 0 && height > 0 && level > 0);
  // L^2 sub-pixels of a pixel counted in 16 bits, 255 L^2 squared three times in 64 bits over R.
  TESSERA_CHECK_LE(level, 255);
  if (noise_background_) {
    square_sum_.assign(size_t(width) * size_t(height), 0);
    touched_.assign(size_t(width) * size_t(height), 0);
    row_sum_.assign(size_t(width) * 3, 0);
    row_active_.assign(size_t(width), 0);
  }
}

MeanRounding::MeanRounding(uint64_t total) : half_(0.5 * double(total)), inverse_(1.0 / double(total)) {
  TESSERA_CHECK(total >= 1 && total <= kMaxSamplesPerPixel);
}

void PixelAccumulator::restart() {
  repetitions_ = 0;
  std::fill(sum_.begin(), sum_.end(), 0u);
  std::fill(active_.begin(), active_.end(), 0u);
  std::fill(square_sum_.begin(), square_sum_.end(), uint64_t(0));
  std::fill(touched_.begin(), touched_.end(), 0u);
  // row_sum_ and row_active_ are zero between repetitions (foldRow clears what it folds).
}

void PixelAccumulator::foldRow(int row) {
  const uint32_t bg = *noise_background_;
  const uint64_t bgc[3] = {(bg >> 16) & 0xff, (bg >> 8) & 0xff, bg & 0xff};
  const uint64_t ll = uint64_t(level_) * uint64_t(level_);
  for (int x = 0; x < width_; ++x) {
    if (!row_active_[size_t(x)]) continue;
    const size_t p = size_t(row) * size_t(width_) + size_t(x);
    uint64_t sq = 0;
    for (int c = 0; c < 3; ++c) {
      const uint64_t s = row_sum_[size_t(x) * 3 + size_t(c)] + (ll - row_active_[size_t(x)]) * bgc[c];
      sq += s * s;
      row_sum_[size_t(x) * 3 + size_t(c)] = 0;
    }
    square_sum_[p] += sq;
    ++touched_[p];
    row_active_[size_t(x)] = 0;
  }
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
  if (!noise_background_) {
    buffer.forEachActive([&](int64_t x, int64_t y, const Subpixel& s) {
      const size_t pixel = size_t(y / level_) * size_t(width_) + size_t(x / level_);
      sum_[pixel * 3 + 0] += (s.rgb >> 16) & 0xff;
      sum_[pixel * 3 + 1] += (s.rgb >> 8) & 0xff;
      sum_[pixel * 3 + 2] += s.rgb & 0xff;
      ++active_[pixel];
      ++active;
    });
  } else {
    // Row-major, so a pixel row's sub-pixels all come before the next row's: its repetition sums are
    // complete (and folded into the squares) when the scan moves on.
    int row = -1;
    buffer.forEachActiveRowMajor([&](int64_t x, int64_t y, const Subpixel& s) {
      const int py = int(y / level_), px = int(x / level_);
      if (py != row) {
        if (row >= 0) foldRow(row);
        row = py;
      }
      const size_t pixel = size_t(py) * size_t(width_) + size_t(px);
      const uint32_t c[3] = {(s.rgb >> 16) & 0xff, (s.rgb >> 8) & 0xff, s.rgb & 0xff};
      for (int k = 0; k < 3; ++k)
        sum_[pixel * 3 + size_t(k)] += c[k], row_sum_[size_t(px) * 3 + size_t(k)] += c[k];
      ++active_[pixel];
      ++row_active_[size_t(px)];
      ++active;
    });
    if (row >= 0) foldRow(row);
  }
  ++repetitions_;
  return active;
}

std::optional<PixelAccumulator::Noise> PixelAccumulator::noise() const {
  if (!noise_background_ || repetitions_ < 2) return std::nullopt;
  const uint32_t bg = *noise_background_;
  const double bgc[3] = {double((bg >> 16) & 0xff), double((bg >> 8) & 0xff), double(bg & 0xff)};
  const double ll = double(level_) * double(level_), r = double(repetitions_);
  Noise n;
  for (size_t p = 0; p < active_.size(); ++p) {
    if (!touched_[p]) continue;  // background in every repetition: no noise
    // Repetitions that did not touch the pixel had S_c = L^2 bg_c.
    double squares = double(square_sum_[p]) + double(uint32_t(repetitions_) - touched_[p]) * ll * ll *
                                                  (bgc[0] * bgc[0] + bgc[1] * bgc[1] + bgc[2] * bgc[2]);
    double sum_of_totals_squared = 0;
    for (int c = 0; c < 3; ++c) {
      const double total = double(sum_[p * 3 + size_t(c)]) + (r * ll - double(active_[p])) * bgc[c];
      sum_of_totals_squared += total * total;
    }
    // Pixel values are S / L^2: the sample variance of the mean over R repetitions, all channels.
    const double variance = (squares - sum_of_totals_squared / r) / (r - 1) / (ll * ll);
    n.sum_squared_error += std::max(0.0, variance) / r;
  }
  n.samples = uint64_t(active_.size()) * 3;
  return n;
}

Image PixelAccumulator::resolve(uint32_t background_rgb) const {
  Image img;
  resolve(background_rgb, img);
  return img;
}

void PixelAccumulator::resolve(uint32_t background_rgb, Image& img) const {
  img.width = width_;
  img.height = height_;
  img.rgb.resize(size_t(width_) * size_t(height_) * 3);
  const uint64_t total = uint64_t(level_) * uint64_t(level_) * uint64_t(repetitions_ > 0 ? repetitions_ : 1);
  const uint64_t bg[3] = {(background_rgb >> 16) & 0xff, (background_rgb >> 8) & 0xff, background_rgb & 0xff};
  const MeanRounding round(total);
  // Locals: a byte store may alias anything, so members read in the loop would be reloaded per store.
  const bool any = repetitions_ > 0;
  const uint32_t* const sums = sum_.data();
  const uint32_t* const active = active_.data();
  uint8_t* const out = img.rgb.data();
  const size_t pixels = active_.size();
  for (size_t p = 0; p < pixels; ++p) {
    const uint64_t empty = total - (any ? active[p] : 0);
    for (size_t c = 0; c < 3; ++c) {
      const uint64_t sum = (any ? uint64_t(sums[p * 3 + c]) : 0) + empty * bg[c];
      out[p * 3 + c] = round(sum);
    }
  }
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
