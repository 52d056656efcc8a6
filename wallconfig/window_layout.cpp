// Default and overridden window placements per tile.
#include "wallconfig/window_layout.h"

#include <algorithm>
#include <climits>
#include <cmath>

namespace tessera::wall {

double windowScale(const WallConfig& config) {
  if (config.windows.scale) return *config.windows.scale;
  if (config.windows.mode != WindowMode::Windowed) return 1.0;
  return std::min({1.0, double(kPreviewFitWidth) / config.canvas_width,
                   double(kPreviewFitHeight) / config.canvas_height});
}

namespace {

// Scaled edges are rounded, not sizes, so neighbouring windows keep their relative gaps exactly.
int scaled(int v, double scale) {
  return int(std::lround(double(v) * scale));
}

// A tile's top-left corner on a desktop where monitors sit edge to edge: bezels and overlaps removed.
// In a grid that is (column x tile width, row x tile height); explicit tiles do not overlap, so removing
// the canvas columns and rows no tile covers (as a cropped poster does) gives it.
std::array<int, 2> bezelFreeCorner(const WallConfig& config, const TileLayout& layout, TileId tile) {
  if (config.form == LayoutForm::Grid) {
    const int col = tile.value % config.grid.columns, row = tile.value / config.grid.columns;
    return {col * config.grid.tile_width, row * config.grid.tile_height};
  }
  const PixelRect& r = layout.tileRect(tile);
  return {r.x - layout.hiddenColumnsBefore(r.x), r.y - layout.hiddenRowsBefore(r.y)};
}

}  // namespace

std::vector<WindowPlacement> windowPlacements(const WallConfig& config, const TileLayout& layout) {
  std::vector<WindowPlacement> out;
  const WindowMode mode = config.windows.mode;
  if (mode == WindowMode::None) return out;
  const double scale = windowScale(config);
  const bool preview = mode == WindowMode::Windowed;
  const int default_origin = preview ? kPreviewOrigin : 0;
  const std::array<int, 2> origin =
      config.windows.origin.value_or(std::array<int, 2>{default_origin, default_origin});

  // On a real wall each display rank's host starts its desktop at its own first monitor.
  std::vector<std::array<int, 2>> rank_corner(size_t(config.displayCount()), {INT_MAX, INT_MAX});
  if (!preview)
    for (int id = 0; id < config.tileCount(); ++id) {
      const auto c = bezelFreeCorner(config, layout, TileId{id});
      auto& rc = rank_corner[config.displays.ownerOf(TileId{id}).value];
      rc = {std::min(rc[0], c[0]), std::min(rc[1], c[1])};
    }

  for (int id = 0; id < config.tileCount(); ++id) {
    const TileId tile{id};
    const PixelRect& r = layout.tileRect(tile);
    WindowPlacement w;
    w.tile = tile;
    w.owner = config.displays.ownerOf(tile);
    w.mode = mode;
    int x0 = 0, y0 = 0;  // unscaled top-left in the layout the defaults use
    if (preview) {
      x0 = r.x;
      y0 = r.y;
    } else {
      const auto c = bezelFreeCorner(config, layout, tile);
      x0 = c[0] - rank_corner[w.owner.value][0];
      y0 = c[1] - rank_corner[w.owner.value][1];
    }
    w.x = origin[0] + scaled(x0, scale);
    w.y = origin[1] + scaled(y0, scale);
    w.width = std::max(1, scaled(x0 + r.width, scale) - scaled(x0, scale));
    w.height = std::max(1, scaled(y0 + r.height, scale) - scaled(y0, scale));
    if (mode == WindowMode::Fullscreen) {
      const auto tiles = config.displays.tilesOf(w.owner);
      w.display = int(std::find(tiles.begin(), tiles.end(), tile) - tiles.begin());
    }
    const WindowOverride& o = config.windows.per_tile[size_t(id)];
    if (o.x) w.x = *o.x;
    if (o.y) w.y = *o.y;
    if (o.display) w.display = *o.display;
    out.push_back(w);
  }
  return out;
}

}  // namespace tessera::wall
