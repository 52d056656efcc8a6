#include "compute/projection/tile_router.h"

namespace tessera {

TileRouter::TileRouter(const View& view, int level, const TransferFunction& tf,
                       const wall::TileLayout& layout)
    : projector_(view, level, tf),
      level_(level),
      layout_(layout),
      overlaps_(layout.hasOverlaps()),
      whole_canvas_(layout.tileCount() == 1 && layout.tileRectAt(0).x == 0 && layout.tileRectAt(0).y == 0 &&
                    layout.tileRectAt(0).width == layout.canvasWidth() &&
                    layout.tileRectAt(0).height == layout.canvasHeight()),
      canvas_(Projector::boundsOf(0, 0, int64_t(layout.canvasWidth()) * level,
                                  int64_t(layout.canvasHeight()) * level)),
      reciprocal_(((uint64_t(1) << 40) + uint64_t(level) - 1) / uint64_t(level)),
      buffers_(size_t(layout.tileCount())) {}

std::unique_ptr<SubpixelBuffer> TileRouter::makeBuffer(int tile) {
  const wall::PixelRect& r = layout_.tileRectAt(tile);
  auto b = std::make_unique<SubpixelBuffer>(
      SubpixelBuffer::forPixels(r.x, r.y, r.width, r.height, level_, &bytes_));
  bytes_ += b->memoryBytes();  // the directory; blocks and groups are counted as they come
  return b;
}

}  // namespace tessera
