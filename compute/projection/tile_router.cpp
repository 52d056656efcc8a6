#include "compute/projection/tile_router.h"

namespace tessera {

SubpixelBuffer makeTileBuffer(const wall::TileLayout& layout, int tile, int level, size_t* allocated_bytes) {
  const wall::PixelRect& r = layout.tileRectAt(tile);
  return SubpixelBuffer(int64_t(r.x) * level, int64_t(r.y) * level, int64_t(r.width) * level,
                        int64_t(r.height) * level, allocated_bytes);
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

std::unique_ptr<SubpixelBuffer> TileRouter::makeBuffer(int tile) {
  auto b = std::make_unique<SubpixelBuffer>(makeTileBuffer(layout_, tile, level_, &bytes_));
  bytes_ += b->memoryBytes();  // the directory; blocks and groups are counted as they come
  return b;
}

}  // namespace tessera
