#include "compute/projection/tile_router.h"

namespace tessera {

SubpixelBuffer makeTileBuffer(const wall::TileLayout& layout, int tile, int level) {
  const wall::PixelRect& r = layout.tileRectAt(tile);
  return SubpixelBuffer(int64_t(r.x) * level, int64_t(r.y) * level, int64_t(r.width) * level,
                        int64_t(r.height) * level);
}

TileRouter::TileRouter(const View& view, int level, const TransferFunction& tf,
                       const wall::TileLayout& layout)
    : projector_(view, level, tf),
      level_(level),
      layout_(layout),
      overlaps_(layout.hasOverlaps()),
      canvas_w_(int64_t(layout.canvasWidth()) * level),
      canvas_h_(int64_t(layout.canvasHeight()) * level),
      buffers_(size_t(layout.tileCount())) {}

std::unique_ptr<SubpixelBuffer> TileRouter::makeBuffer(int tile) const {
  return std::make_unique<SubpixelBuffer>(makeTileBuffer(layout_, tile, level_));
}

size_t TileRouter::memoryBytes() const {
  size_t n = 0;
  for (const auto& b : buffers_)
    if (b) n += b->memoryBytes();
  return n;
}

}  // namespace tessera
