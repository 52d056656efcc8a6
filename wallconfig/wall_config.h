// The wall model: canvas, tiles, windows, display ranks, background, swap and poster settings, and
// its JSON form (docs/WALLCONFIG.md is the reference for every key and error message).
//
// Parsing validates everything a run depends on, so the pipeline can trust a WallConfig: sizes are
// positive, tiles lie inside the canvas, explicit tiles do not overlap, grid overlaps (negative bezels)
// are smaller than a tile, and every tile has exactly one display rank.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wallconfig/rank_assignment.h"
#include "wallconfig/types.h"

namespace tessera::wall {

// Largest canvas side in pixels. Far above any wall or poster (a 2^20-pixel-wide RGB poster row is
// 3 MB); it keeps every pixel and sub-pixel coordinate (times a sub-pixel level <= 1024) in an int.
inline constexpr int kMaxCanvasSide = 1 << 20;
// Most tiles a wall may have (a 32 x 32 poster). Keeps the pairwise overlap check of explicit tiles and
// the cell table of TileLayout (at most (2n + 1)^2 cells) small.
inline constexpr int kMaxTiles = 1024;

enum class LayoutForm { Grid, Explicit };
enum class WindowMode { None, Windowed, Borderless, Fullscreen };
enum class SwapMode { None, Barrier };
enum class PosterBezels { Keep, Crop };

// The spellings used in the JSON.
const char* toString(LayoutForm form);
const char* toString(WindowMode mode);
const char* toString(SwapMode mode);
const char* toString(PosterBezels bezels);

// columns x rows tiles of tile_width x tile_height pixels; bezel_x / bezel_y hidden pixels between
// neighbouring tiles (the mullion); negative = the tiles overlap by that many pixels (projectors).
struct GridSpec {
  int columns = 1, rows = 1;
  int tile_width = 0, tile_height = 0;
  int bezel_x_px = 0, bezel_y_px = 0;
};

// What the user set for one tile's window; unset fields get the defaults of window_layout.h.
struct WindowOverride {
  std::optional<int> x, y;     // window position on the host's desktop
  std::optional<int> display;  // SDL display index
};

struct WindowSettings {
  WindowMode mode = WindowMode::Windowed;
  std::optional<double> scale;               // window size / tile size; unset = per-mode default
  std::optional<std::array<int, 2>> origin;  // desktop position of the layout's top-left corner
  std::vector<WindowOverride> per_tile;      // one per tile (index = tile id)
};

// Informational: the physical wall, for documentation and for choosing bezel widths in pixels.
struct PhysicalSize {
  std::optional<double> tile_width_mm, tile_height_mm;
  std::optional<double> bezel_x_mm, bezel_y_mm;
};

struct WallConfig {
  std::string source;  // the file it came from (or a description), for messages
  std::string name;    // "name" key; empty if absent
  LayoutForm form = LayoutForm::Grid;
  GridSpec grid;  // meaningful when form == Grid
  int canvas_width = 0, canvas_height = 0;
  std::vector<PixelRect> tiles;  // canvas rectangle of every tile; index = tile id
  WindowSettings windows;
  TileAssignment displays = TileAssignment::contiguous(1, 1);
  std::array<double, 3> background{0, 0, 0};  // linear RGB in [0, 1]
  SwapMode swap = SwapMode::Barrier;
  PosterBezels poster_bezels = PosterBezels::Keep;
  PhysicalSize physical;

  int tileCount() const { return int(tiles.size()); }
  int displayCount() const { return displays.displayCount(); }
  const PixelRect& tileRect(TileId tile) const;
  PixelRect canvasRect() const { return PixelRect{0, 0, canvas_width, canvas_height}; }
};

// Reads and validates a wall configuration file. Throws InputError naming the file and the key (or
// the line and byte offset for JSON syntax errors).
WallConfig loadWallConfig(const std::string& path);
// The same from text; `source` names it in messages.
WallConfig parseWallConfig(std::string_view json_text, const std::string& source);

}  // namespace tessera::wall
