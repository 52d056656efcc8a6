// Routing by tile on a compute rank (DESIGN.md section 3): a particle is projected once into canvas
// sub-pixel coordinates, the tile containing that sub-pixel decides where it goes, and particles in
// bezels or off the canvas are dropped. Each touched tile has its own blocked sub-pixel buffer, so
// memory follows what particles cover, and tiles a rank never touches cost nothing.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/model/camera.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/projection/projector.h"
#include "compute/sampling/particle_generator.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

class TileRouter {
 public:
  TileRouter(const View& view, int level, const TransferFunction& tf, const wall::TileLayout& layout);
  // The tile buffers count their bytes into this router: it stays where it was made.
  TileRouter(const TileRouter&) = delete;
  TileRouter& operator=(const TileRouter&) = delete;

  void route(const Particle& p) { route(std::span<const Particle>(&p, 1)); }
  // The same for a batch. The depth test is memory-bound (a 1280x720 canvas at L = 4 is 118 MB of
  // sub-pixels, touched almost at random): particles are located kAhead at a time, their slots
  // prefetched, and only then depth-tested, so the cache misses overlap instead of queueing. The
  // result does not depend on the order (SubpixelBuffer's total order).
  void route(std::span<const Particle> particles) {
    if (overlaps_) {
      for (const Particle& p : particles) routeOverlapping(p);
      return;
    }
    struct Pending {
      Subpixel* slot;
      Subpixel candidate;
    };
    Pending pending[kAhead];
    for (size_t begin = 0; begin < particles.size(); begin += kAhead) {
      const size_t end = std::min(particles.size(), begin + kAhead);
      int n = 0;
      for (size_t i = begin; i < end; ++i) {
        ProjectedParticle q;
        if (!projector_.locate(particles[i], canvas_, q)) continue;
        const int owner = whole_canvas_ ? 0 : layout_.ownerIndex(pixelOf(q.sx), pixelOf(q.sy));
        if (owner < 0) continue;
        Subpixel& slot = bufferFor(owner).slotInside(q.sx, q.sy);
        __builtin_prefetch(&slot, 1);
        pending[n++] = {&slot, {q.depth, q.rgb}};
      }
      for (int k = 0; k < n; ++k) SubpixelBuffer::depthTest(*pending[k].slot, pending[k].candidate);
    }
  }

  // Bytes the tile buffers hold now (a running total, no scan).
  size_t memoryBytes() const { return bytes_; }
  // Calls f(tile, const SubpixelBuffer&) for every tile buffer holding sub-pixels, then clears them.
  template <class F>
  void drain(F&& f) {
    for (size_t t = 0; t < buffers_.size(); ++t) {
      if (!buffers_[t] || buffers_[t]->allocatedBlocks() == 0) continue;
      f(int(t), *buffers_[t]);
      buffers_[t]->clear();
    }
  }
  // Tile t's buffer, or null if no particle ever landed in it.
  SubpixelBuffer* tileBuffer(int tile) { return buffers_[size_t(tile)].get(); }
  int tileCount() const { return int(buffers_.size()); }
  int level() const { return level_; }

 private:
  // sub-pixel / L without a division: multiplied by ceil(2^40 / L), which is exact for the
  // coordinates of any canvas (below 2^27 sub-pixels: the error sx (2^40 mod L) / 2^40 stays below 1/L).
  int pixelOf(int64_t s) const { return int((uint64_t(s) * reciprocal_) >> 40); }

  // Particles located before the first of them is depth-tested: enough to cover a memory latency.
  static constexpr size_t kAhead = 64;
  // Overlapping tiles (projector blend zones): every tile covering the pixel shows the particle.
  void routeOverlapping(const Particle& p) {
    ProjectedParticle q;
    if (!projector_.locate(p, canvas_, q)) return;
    for (wall::TileId t : layout_.tilesCoveringPixel(pixelOf(q.sx), pixelOf(q.sy)))
      bufferFor(t.value).splatInside(q.sx, q.sy, q.depth, q.rgb);
  }

  SubpixelBuffer& bufferFor(int tile) {
    auto& b = buffers_[size_t(tile)];
    if (!b) b = makeBuffer(tile);
    return *b;
  }
  std::unique_ptr<SubpixelBuffer> makeBuffer(int tile);

  Projector projector_;
  int level_;
  const wall::TileLayout& layout_;
  bool overlaps_;
  // One tile covering the whole canvas (a single-process render, a 1 x 1 wall): every sub-pixel inside
  // the canvas is tile 0's, with no owner lookup.
  bool whole_canvas_;
  Projector::Bounds2 canvas_;
  uint64_t reciprocal_;
  size_t bytes_ = 0;  // declared before buffers_: the buffers subtract from it when destroyed
  std::vector<std::unique_ptr<SubpixelBuffer>> buffers_;
};

}  // namespace tessera
