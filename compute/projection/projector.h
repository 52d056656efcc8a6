// Projection of particles to canvas sub-pixels and the depth test (paper section 4.2 C).
//
// A particle is projected once into canvas sub-pixel coordinates (L x L sub-pixels per pixel); its
// colour is the transfer function's colour at its own scalar value, quantised to 8 bits.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/model/camera.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/sampling/particle_generator.h"

namespace tessera {

// A particle projected to a canvas sub-pixel.
struct ProjectedParticle {
  int64_t sx, sy;  // canvas sub-pixel
  float depth;
  uint32_t rgb;
};

class Projector {
 public:
  Projector(const View& view, int level, const TransferFunction& tf) : view_(view), level_(level), tf_(tf) {}

  // The sub-pixel a particle lands in, if it is in front of the near plane and inside the canvas
  // sub-pixel rectangle [x0, x1) x [y0, y1) (far-off points are dropped before converting to integers).
  bool locate(const Particle& p, int64_t x0, int64_t y0, int64_t x1, int64_t y1,
              ProjectedParticle& out) const {
    double px, py, depth;
    if (!view_.project(p.position, px, py, depth)) return false;  // behind the near plane
    const double sx = std::floor(px * level_), sy = std::floor(py * level_);
    if (!(sx >= double(x0) && sy >= double(y0) && sx < double(x1) && sy < double(y1))) return false;
    out = {int64_t(sx), int64_t(sy), float(depth), packRgb(tf_.colorAt(p.scalar))};
    return true;
  }

  // Projects into `buffer` (which covers some rectangle of the canvas sub-pixel grid).
  void project(const Particle& p, SubpixelBuffer& buffer) const {
    ProjectedParticle q;
    if (locate(p, buffer.x0(), buffer.y0(), buffer.x0() + buffer.width(), buffer.y0() + buffer.height(), q))
      buffer.splat(q.sx, q.sy, q.depth, q.rgb);
  }

  int level() const { return level_; }

 private:
  const View& view_;
  int level_;
  const TransferFunction& tf_;
};

}  // namespace tessera
