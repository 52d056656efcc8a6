// Canvas and tile geometry: which tile owns a canvas pixel or sub-pixel, and where every tile goes in
// the assembled poster.
//
// The canvas is the whole wall in pixels, bezels included as hidden pixels (DESIGN.md section 3). The
// one camera projects a particle once into canvas sub-pixel coordinates; the owner of the sub-pixel's
// pixel is the tile that receives it (compute/projection/tile_router.h), or it is hidden (bezel, hole,
// off-canvas) and dropped. Edges are half-open, so a sub-pixel on the line between two tiles belongs
// to exactly one of them. Where grid tiles overlap (negative bezels) the lowest tile id owns the
// overlap.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "wallconfig/types.h"
#include "wallconfig/wall_config.h"

namespace tessera::wall {

class TileLayout {
 public:
  explicit TileLayout(const WallConfig& config);
  // Any set of tiles inside the canvas whose owned regions (tile minus lower-id tiles) are rectangles,
  // which includes everything parseWallConfig accepts. Checked.
  TileLayout(int canvas_width, int canvas_height, std::vector<PixelRect> tiles);

  int canvasWidth() const { return canvas_width_; }
  int canvasHeight() const { return canvas_height_; }
  int tileCount() const { return int(tiles_.size()); }
  // The tile's rectangle in canvas pixels: what its window shows, the extent of its sub-pixel buffer.
  const PixelRect& tileRect(TileId tile) const { return tiles_[checked(tile)]; }
  // The part of tileRect(tile) the tile owns: all of it unless a lower-id tile overlaps it.
  const PixelRect& ownedRect(TileId tile) const { return owned_[checked(tile)]; }
  bool hasOverlaps() const { return has_overlaps_; }
  // Canvas pixels owned by some tile (the union of the tiles).
  int64_t visibleArea() const { return visible_area_; }

  // The owner of canvas pixel (px, py): the lowest-id tile covering it; nullopt when hidden.
  std::optional<TileId> ownerOfPixel(int px, int py) const {
    const int owner = ownerIndex(px, py);
    if (owner < 0) return std::nullopt;
    return TileId{owner};
  }
  // Every tile covering the pixel, in ascending id order (several only where tiles overlap, e.g. the
  // edge-blend zone of projectors, which each of them must show). Empty when hidden.
  std::span<const TileId> tilesCoveringPixel(int px, int py) const;

  // Hot-path forms of ownerOfPixel and tileRect: tile ids as plain ints, -1 for hidden, no id check.
  const PixelRect& tileRectAt(int tile) const { return tiles_[size_t(tile)]; }
  int ownerIndex(int px, int py) const {
    if (px < 0 || py < 0 || px >= canvas_width_ || py >= canvas_height_) return -1;
    return cell_owner_[size_t(row_of_py_[py]) * size_t(cell_columns_) + size_t(col_of_px_[px])];
  }

  // Canvas columns / rows that no tile covers anywhere (what cropping bezels removes) before canvas
  // column x / row y.
  int hiddenColumnsBefore(int x) const;
  int hiddenRowsBefore(int y) const;

 private:
  size_t checked(TileId tile) const;

  int canvas_width_ = 0, canvas_height_ = 0;
  std::vector<PixelRect> tiles_;
  std::vector<PixelRect> owned_;
  bool has_overlaps_ = false;
  int64_t visible_area_ = 0;
  // The distinct tile edges cut the canvas into a grid of cells; inside one cell the covering tiles do
  // not change, so a pixel lookup is two table reads and one more (the tables hold W + H + cells).
  std::vector<int> x_edges_, y_edges_;          // cell boundaries, from 0 to the canvas size
  std::vector<int32_t> col_of_px_, row_of_py_;  // canvas pixel column / row -> cell column / row
  int cell_columns_ = 0;
  std::vector<int32_t> cell_owner_;      // per cell: owner tile id or -1
  std::vector<uint32_t> cover_begin_;    // per cell + 1: range into cover_
  std::vector<TileId> cover_;            // covering tiles of each cell, ascending
  std::vector<int> hidden_cols_before_;  // per cell column + 1: hidden canvas columns before it
  std::vector<int> hidden_rows_before_;
};

// Where one tile's pixels go in the poster: the `source` rectangle in tile-local pixels (its owned part)
// is copied to the poster with its top-left corner at (dest_x, dest_y).
struct PosterPiece {
  TileId tile;
  PixelRect source;
  int dest_x = 0, dest_y = 0;
  PixelRect dest() const { return PixelRect{dest_x, dest_y, source.width, source.height}; }
};

// The assembled poster. With bezels kept it is the canvas (bezels and holes become background); with
// bezels cropped every canvas column and row that no tile covers anywhere is removed, which joins
// the tiles of a regular grid edge to edge. Pieces never overlap; poster pixels outside all pieces are
// background.
struct PosterLayout {
  PosterBezels bezels = PosterBezels::Keep;
  int width = 0, height = 0;
  std::vector<PosterPiece> pieces;  // one per tile with a non-empty owned part, in tile id order
};

PosterLayout posterLayout(const TileLayout& layout, PosterBezels bezels);

}  // namespace tessera::wall
