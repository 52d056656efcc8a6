// Projection of particles to canvas sub-pixels and the depth test (paper section 4.2 C).
//
// A particle is projected once into canvas sub-pixel coordinates (L x L sub-pixels per pixel); its
// colour is the transfer function's colour at its own scalar value, quantised to 8 bits.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/camera.h"
#include "common/subpixel_buffer.h"
#include "common/transfer_function.h"
#include "compute/particle_generator.h"

namespace tessera {

// The transfer function's colour as packed 8-bit RGB.
uint32_t packColor(const glm::dvec3& rgb);

class Projector {
 public:
  Projector(const View& view, int level, const TransferFunction& tf) : view_(view), level_(level), tf_(tf) {}

  // Projects into `buffer` (which covers some rectangle of the canvas sub-pixel grid).
  void project(const Particle& p, SubpixelBuffer& buffer) const {
    double px, py, depth;
    if (!view_.project(p.position, px, py, depth)) return;  // behind the near plane
    const double sx = std::floor(px * level_), sy = std::floor(py * level_);
    // Drop far-off points before converting to integers.
    if (!(sx >= double(buffer.x0()) && sy >= double(buffer.y0()) &&
          sx < double(buffer.x0() + buffer.width()) && sy < double(buffer.y0() + buffer.height())))
      return;
    buffer.splat(int64_t(sx), int64_t(sy), float(depth), packColor(tf_.colorAt(p.scalar)));
  }

  int level() const { return level_; }

 private:
  const View& view_;
  int level_;
  const TransferFunction& tf_;
};

}  // namespace tessera
