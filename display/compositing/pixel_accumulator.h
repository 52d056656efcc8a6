// Resolving sub-pixels and repetitions to pixels: each pixel is the mean of its L x L sub-pixels over
// R repetitions (ensemble averaging, paper eqs. 16-18), with the background where no particle landed.
//
// Sums are kept as exact integers of 8-bit colour values, so the average keeps converging for any R
// (no 8-bit ensemble buffer) and the result does not depend on the order of additions. 32-bit sums
// (16 bytes per pixel) hold up to kMaxSamplesPerPixel = L^2 R samples per pixel.
//
// With noise tracking on, the accumulator also keeps per pixel the sum over repetitions of the squared
// per-repetition pixel sums (exact 64-bit integers, 12 more bytes per pixel), from which the variance
// of each pixel across repetitions, and so the standard error of the averaged image, follows without a
// reference image: the frame's reference-free error estimate (noise only; it cannot see bias).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "common/model/image.h"
#include "common/model/subpixel_buffer.h"
#include "common/scene/scene.h"

namespace tessera {

// round(sum / total) with halves up, as (2 sum + total) / (2 total) in integers gives it, for 0 <= sum
// <= 255 total and 1 <= total <= kMaxSamplesPerPixel, by a multiply instead of a 64-bit division per
// channel: floor((sum + total / 2) * (1 / total) + 2^-30) in doubles. The sum and total / 2 are exact;
// the reciprocal and the product are within 2.3e-16 relative, so within 6e-14 of the exact quotient
// q (at most 255.5). Where q is an integer the 2^-30 lifts the result over it; elsewhere q is at least
// 1 / (2 total) >= 2.9e-8 below the next integer, which 2^-30 + 6e-14 does not reach.
class MeanRounding {
 public:
  explicit MeanRounding(uint64_t total);
  uint8_t operator()(uint64_t sum) const { return uint8_t((double(sum) + half_) * inverse_ + 0x1p-30); }

 private:
  double half_, inverse_;
};

class PixelAccumulator {
 public:
  // Largest L^2 R whose sums of 8-bit values fit in 32 bits (the scene rules refuse more).
  static constexpr uint64_t kMaxSamplesPerPixel = tessera::kMaxSamplesPerPixel;

  // Pixels [x0, x0 + width) x [y0, y0 + height) of the canvas at sub-pixel level `level`. With
  // `noise_background` (the background the image will be resolved with) the per-pixel noise is tracked.
  PixelAccumulator(int x0, int y0, int width, int height, int level,
                   std::optional<uint32_t> noise_background = std::nullopt);

  // Starts over with no repetitions, keeping the memory (a new frame on the same tile: zeroing the
  // sums in place costs less than faulting a fresh allocation's pages in).
  void restart();
  // Whether this accumulator is the one the constructor would make for this level and noise setting.
  bool matches(int level, std::optional<uint32_t> noise_background) const {
    return level == level_ && noise_background == noise_background_;
  }

  // Adds one repetition's sub-pixel buffer (covering exactly this rectangle at this level); returns
  // the number of active sub-pixels it held.
  uint64_t add(const SubpixelBuffer& buffer);
  // Adds a repetition in which no particle landed here (all background).
  void addEmpty();
  int repetitions() const { return repetitions_; }

  // The mean per pixel as 8-bit RGB (rounded to nearest), background where empty.
  Image resolve(uint32_t background_rgb) const;
  // The same into `out`, reusing its memory.
  void resolve(uint32_t background_rgb, Image& out) const;
  // The same, as floating-point values in [0, 1] (for statistics).
  std::vector<double> mean(uint32_t background_rgb) const;

  // The noise of the averaged image, in 8-bit units squared: summed over pixels and channels, the
  // sample variance across repetitions of the pixel's value divided by R (the squared standard error
  // of its mean). Needs noise tracking and R >= 2; `samples` counts pixel channels.
  struct Noise {
    double sum_squared_error = 0;
    uint64_t samples = 0;
  };
  std::optional<Noise> noise() const;

 private:
  void foldRow(int row);  // the repetition's sums of pixel row `row` into the squares

  int x0_, y0_, width_, height_, level_;
  int repetitions_ = 0;
  std::vector<uint32_t> sum_;     // 3 per pixel: sum of active sub-pixel colours
  std::vector<uint32_t> active_;  // per pixel: number of active sub-pixels summed
  // Noise tracking: per pixel, the sum over repetitions of sum_c S_c^2 (S: the repetition's pixel sum
  // over its L^2 sub-pixels, background included) where the repetition touched the pixel, and how many
  // repetitions touched it; one pixel row of the repetition being added at a time.
  std::optional<uint32_t> noise_background_;
  std::vector<uint64_t> square_sum_;
  std::vector<uint32_t> touched_;
  std::vector<uint32_t> row_sum_;     // 3 per pixel of one row
  std::vector<uint16_t> row_active_;  // per pixel of one row
};

}  // namespace tessera
