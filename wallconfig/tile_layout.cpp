// Cell decomposition of the canvas, sub-pixel lookup and poster assembly geometry.
#include "wallconfig/tile_layout.h"

#include <algorithm>

#include "common/base/error.h"

namespace tessera::wall {

namespace {

// Sorted distinct values of {0, size} and every tile edge along one axis.
std::vector<int> edges(const std::vector<PixelRect>& tiles, int size, bool along_x) {
  std::vector<int> e{0, size};
  for (const PixelRect& t : tiles) {
    e.push_back(along_x ? t.x : t.y);
    e.push_back(along_x ? t.right() : t.bottom());
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

// For every pixel along the axis, the cell interval [edges[i], edges[i+1]) holding it.
std::vector<int32_t> cellOfPixel(const std::vector<int>& e) {
  std::vector<int32_t> of(size_t(e.back()));
  for (size_t i = 0; i + 1 < e.size(); ++i) std::fill(of.begin() + e[i], of.begin() + e[i + 1], int32_t(i));
  return of;
}

// Index of the cell interval starting at edge value v.
int32_t cellStarting(const std::vector<int>& e, int v) {
  return int32_t(std::lower_bound(e.begin(), e.end(), v) - e.begin());
}

}  // namespace

TileLayout::TileLayout(const WallConfig& config)
    : TileLayout(config.canvas_width, config.canvas_height, config.tiles) {}

TileLayout::TileLayout(int canvas_width, int canvas_height, std::vector<PixelRect> tiles)
    : canvas_width_(canvas_width), canvas_height_(canvas_height), tiles_(std::move(tiles)) {
  TESSERA_CHECK(canvas_width_ >= 1 && canvas_width_ <= kMaxCanvasSide);
  TESSERA_CHECK(canvas_height_ >= 1 && canvas_height_ <= kMaxCanvasSide);
  const PixelRect canvas{0, 0, canvas_width_, canvas_height_};
  for (const PixelRect& t : tiles_) {
    TESSERA_CHECK(!t.empty());
    TESSERA_CHECK(canvas.contains(t));
  }

  x_edges_ = edges(tiles_, canvas_width_, true);
  y_edges_ = edges(tiles_, canvas_height_, false);
  col_of_px_ = cellOfPixel(x_edges_);
  row_of_py_ = cellOfPixel(y_edges_);
  cell_columns_ = int(x_edges_.size()) - 1;
  const int cell_rows = int(y_edges_.size()) - 1;
  const size_t cells = size_t(cell_columns_) * size_t(cell_rows);

  // Cover lists in CSR form: count, prefix-sum, fill. Tiles are visited in id order, so every list is
  // ascending and its first entry is the owner.
  auto forEachCell = [&](const PixelRect& t, auto&& f) {
    const int32_t c0 = cellStarting(x_edges_, t.x), c1 = cellStarting(x_edges_, t.right());
    const int32_t r0 = cellStarting(y_edges_, t.y), r1 = cellStarting(y_edges_, t.bottom());
    for (int32_t r = r0; r < r1; ++r)
      for (int32_t c = c0; c < c1; ++c) f(size_t(r) * size_t(cell_columns_) + size_t(c));
  };
  cover_begin_.assign(cells + 1, 0);
  for (const PixelRect& t : tiles_) forEachCell(t, [&](size_t cell) { ++cover_begin_[cell + 1]; });
  for (size_t i = 0; i < cells; ++i) cover_begin_[i + 1] += cover_begin_[i];
  cover_.resize(cover_begin_[cells]);
  std::vector<uint32_t> fill(cover_begin_.begin(), cover_begin_.end() - 1);
  for (size_t id = 0; id < tiles_.size(); ++id)
    forEachCell(tiles_[id], [&](size_t cell) { cover_[fill[cell]++] = TileId{int(id)}; });

  cell_owner_.assign(cells, -1);
  std::vector<int64_t> owned_area(tiles_.size(), 0);
  std::vector<PixelRect> bbox(tiles_.size());
  std::vector<bool> column_used(size_t(cell_columns_), false), row_used(size_t(cell_rows), false);
  for (int r = 0; r < cell_rows; ++r)
    for (int c = 0; c < cell_columns_; ++c) {
      const size_t cell = size_t(r) * size_t(cell_columns_) + size_t(c);
      const uint32_t n = cover_begin_[cell + 1] - cover_begin_[cell];
      if (n == 0) continue;
      if (n > 1) has_overlaps_ = true;
      const int owner = cover_[cover_begin_[cell]].value;
      cell_owner_[cell] = owner;
      column_used[c] = row_used[r] = true;
      const PixelRect rect{x_edges_[c], y_edges_[r], x_edges_[c + 1] - x_edges_[c],
                           y_edges_[r + 1] - y_edges_[r]};
      owned_area[owner] += rect.area();
      visible_area_ += rect.area();
      PixelRect& b = bbox[owner];
      if (b.empty()) {
        b = rect;
      } else {
        const int x0 = std::min(b.x, rect.x), y0 = std::min(b.y, rect.y);
        const int x1 = std::max(b.right(), rect.right()), y1 = std::max(b.bottom(), rect.bottom());
        b = PixelRect{x0, y0, x1 - x0, y1 - y0};
      }
    }
  // Poster pieces and window defaults are rectangles, so every owned region must be one (true for
  // grids, with or without overlap, and for non-overlapping explicit tiles).
  owned_.resize(tiles_.size());
  for (size_t id = 0; id < tiles_.size(); ++id) {
    TESSERA_CHECK_EQ(owned_area[id], bbox[id].area());
    owned_[id] = bbox[id];
  }

  hidden_cols_before_.assign(size_t(cell_columns_) + 1, 0);
  for (int c = 0; c < cell_columns_; ++c)
    hidden_cols_before_[c + 1] =
        hidden_cols_before_[c] + (column_used[c] ? 0 : x_edges_[c + 1] - x_edges_[c]);
  hidden_rows_before_.assign(size_t(cell_rows) + 1, 0);
  for (int r = 0; r < cell_rows; ++r)
    hidden_rows_before_[r + 1] = hidden_rows_before_[r] + (row_used[r] ? 0 : y_edges_[r + 1] - y_edges_[r]);
}

size_t TileLayout::checked(TileId tile) const {
  TESSERA_CHECK(tile.value >= 0 && tile.value < tileCount());
  return size_t(tile.value);
}

std::span<const TileId> TileLayout::tilesCoveringPixel(int px, int py) const {
  if (px < 0 || py < 0 || px >= canvas_width_ || py >= canvas_height_) return {};
  const size_t cell = size_t(row_of_py_[py]) * size_t(cell_columns_) + size_t(col_of_px_[px]);
  return {cover_.data() + cover_begin_[cell], cover_begin_[cell + 1] - cover_begin_[cell]};
}

int TileLayout::hiddenColumnsBefore(int x) const {
  TESSERA_CHECK(x >= 0 && x <= canvas_width_);
  if (x == canvas_width_) return hidden_cols_before_.back();
  const int c = col_of_px_[x];
  const bool used = hidden_cols_before_[c + 1] == hidden_cols_before_[c];
  return hidden_cols_before_[c] + (used ? 0 : x - x_edges_[c]);
}

int TileLayout::hiddenRowsBefore(int y) const {
  TESSERA_CHECK(y >= 0 && y <= canvas_height_);
  if (y == canvas_height_) return hidden_rows_before_.back();
  const int r = row_of_py_[y];
  const bool used = hidden_rows_before_[r + 1] == hidden_rows_before_[r];
  return hidden_rows_before_[r] + (used ? 0 : y - y_edges_[r]);
}

PosterLayout posterLayout(const TileLayout& layout, PosterBezels bezels) {
  PosterLayout poster;
  poster.bezels = bezels;
  const bool crop = bezels == PosterBezels::Crop;
  poster.width = layout.canvasWidth() - (crop ? layout.hiddenColumnsBefore(layout.canvasWidth()) : 0);
  poster.height = layout.canvasHeight() - (crop ? layout.hiddenRowsBefore(layout.canvasHeight()) : 0);
  for (int id = 0; id < layout.tileCount(); ++id) {
    const PixelRect& tile = layout.tileRect(TileId{id});
    const PixelRect& owned = layout.ownedRect(TileId{id});
    if (owned.empty()) continue;
    PosterPiece piece;
    piece.tile = TileId{id};
    piece.source = PixelRect{owned.x - tile.x, owned.y - tile.y, owned.width, owned.height};
    // A tile covers every column and row it spans, so none inside it is removed: the piece stays whole.
    piece.dest_x = owned.x - (crop ? layout.hiddenColumnsBefore(owned.x) : 0);
    piece.dest_y = owned.y - (crop ? layout.hiddenRowsBefore(owned.y) : 0);
    poster.pieces.push_back(piece);
  }
  return poster;
}

}  // namespace tessera::wall
