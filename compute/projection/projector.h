// Projection of particles to canvas sub-pixels and the depth test (paper section 4.2 C).
//
// A particle is projected once into canvas sub-pixel coordinates (L x L sub-pixels per pixel); its
// colour is the transfer function's colour at its own scalar value, quantised to 8 bits.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/base/error.h"
#include "common/model/camera.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/projection/color_table.h"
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
  Projector(const View& view, int level, const TransferFunction& tf)
      : view_(view), level_(level), colors_(tf) {}

  // A rectangle of canvas sub-pixels [x0, x1) x [y0, y1) as the bounds test wants it (converted once).
  struct Bounds2 {
    double x0, y0, x1, y1;
  };
  static Bounds2 boundsOf(int64_t x0, int64_t y0, int64_t x1, int64_t y1) {
    TESSERA_CHECK(x0 >= 0 && y0 >= 0);  // canvas sub-pixels are never negative (locate relies on it)
    return {double(x0), double(y0), double(x1), double(y1)};
  }

  // The sub-pixel a particle lands in, if it is in front of the near plane and inside the rectangle
  // (far-off points are dropped before converting to integers).
  bool locate(const Particle& p, const Bounds2& b, ProjectedParticle& out) const {
    double px, py, depth;
    if (!view_.project(p.position, px, py, depth)) return false;  // behind the near plane
    // The sub-pixel is (floor(px L), floor(py L)). With integer bounds, floor(v) >= x0 is v >= x0 and
    // floor(v) < x1 is v < x1; inside them v >= 0, so truncation is the floor (std::floor is a call
    // on baseline x86-64, a third of this function's instructions).
    const double fx = px * level_, fy = py * level_;
    if (!(fx >= b.x0 && fy >= b.y0 && fx < b.x1 && fy < b.y1)) return false;  // also drops NaN
    out = {int64_t(fx), int64_t(fy), float(depth), colors_.at(p.scalar)};
    return true;
  }

  // Projects into `buffer` (which covers some rectangle of the canvas sub-pixel grid).
  void project(const Particle& p, SubpixelBuffer& buffer) const {
    ProjectedParticle q;
    if (locate(
            p,
            boundsOf(buffer.x0(), buffer.y0(), buffer.x0() + buffer.width(), buffer.y0() + buffer.height()),
            q))
      buffer.splatInside(q.sx, q.sy, q.depth, q.rgb);
  }

  int level() const { return level_; }

 private:
  const View& view_;
  int level_;
  ColorTable colors_;
};

}  // namespace tessera
