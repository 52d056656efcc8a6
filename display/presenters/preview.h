// The control window's live preview of the whole canvas: each display rank sends a scaled copy of its
// tiles (box-filtered, which also averages away some of a noisy frame's grain), the master places them.
//
// Preview pixel (u, v) of scale s covers canvas pixels [u / s, (u + 1) / s) x [v / s, (v + 1) / s). It
// belongs to the tile that owns the canvas pixel where that square starts, so the tiles' previews
// never overlap; bezels and gaps stay background.
#pragma once

#include <optional>

#include "common/model/image.h"
#include "common/protocol/control_messages.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

// The preview's size for a canvas: at least one pixel each way.
int previewSide(int canvas_side, double scale);

// The preview pixels of tile `tile` (its resolved image), or nothing if the tile has none at this scale.
std::optional<PosterRows> tilePreview(const wall::TileLayout& layout, int tile, const Image& image,
                                      double scale, uint64_t frame_id);

// Copies a tile's preview into the preview image (clipped to it).
void placePreview(Image& preview, const PosterRows& rows);

}  // namespace tessera
