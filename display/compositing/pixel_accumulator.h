// Resolving sub-pixels and repetitions to pixels: each pixel is the mean of its L x L sub-pixels over
// R repetitions (ensemble averaging, paper eqs. 16-18), with the background where no particle landed.
//
// Sums are kept as exact integers of 8-bit colour values, so the average keeps converging for any R
// (no 8-bit ensemble buffer) and the result does not depend on the order of additions. 32-bit sums
// (16 bytes per pixel) hold up to kMaxSamplesPerPixel = L^2 R samples per pixel.
#pragma once

#include <cstdint>
#include <vector>

#include "common/model/image.h"
#include "common/model/subpixel_buffer.h"
#include "common/scene/scene.h"

namespace tessera {

class PixelAccumulator {
 public:
  // Largest L^2 R whose sums of 8-bit values fit in 32 bits (the scene rules refuse more).
  static constexpr uint64_t kMaxSamplesPerPixel = tessera::kMaxSamplesPerPixel;

  // Pixels [x0, x0 + width) x [y0, y0 + height) of the canvas at sub-pixel level `level`.
  PixelAccumulator(int x0, int y0, int width, int height, int level);

  // Adds one repetition's sub-pixel buffer (covering exactly this rectangle at this level); returns
  // the number of active sub-pixels it held.
  uint64_t add(const SubpixelBuffer& buffer);
  // Adds a repetition in which no particle landed here (all background).
  void addEmpty();
  int repetitions() const { return repetitions_; }

  // The mean per pixel as 8-bit RGB (rounded to nearest), background where empty.
  Image resolve(uint32_t background_rgb) const;
  // The same, as floating-point values in [0, 1] (for statistics).
  std::vector<double> mean(uint32_t background_rgb) const;

 private:
  int x0_, y0_, width_, height_, level_;
  int repetitions_ = 0;
  std::vector<uint32_t> sum_;     // 3 per pixel: sum of active sub-pixel colours
  std::vector<uint32_t> active_;  // per pixel: number of active sub-pixels summed
};

}  // namespace tessera
