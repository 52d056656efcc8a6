// Where each tile's window goes on its host's desktop: the configured overrides over per-mode defaults
// (docs/WALLCONFIG.md, "Windows").
//
// Defaults: "windowed" is a preview on one desktop, the whole wall laid out as on the canvas (bezels
// as gaps) and scaled to fit 1600 x 900; "borderless" and "fullscreen" are for a real wall, where each
// display rank's host drives its own monitors edge to edge, so positions are bezel-free and relative
// to the display rank's own tiles, and fullscreen tiles go to displays 0, 1, ... of their host.
#pragma once

#include <vector>

#include "wallconfig/tile_layout.h"
#include "wallconfig/types.h"
#include "wallconfig/wall_config.h"

namespace tessera::wall {

// The desktop area a windowed preview is scaled to fit when "windows.scale" is not given.
inline constexpr int kPreviewFitWidth = 1600;
inline constexpr int kPreviewFitHeight = 900;
// Default desktop origin of a windowed preview: away from the corner, so title bars stay on screen.
inline constexpr int kPreviewOrigin = 40;

struct WindowPlacement {
  TileId tile;
  DisplayIndex owner;  // the display rank that opens it
  WindowMode mode = WindowMode::Windowed;
  int x = 0, y = 0;           // desktop position of the window's client area
  int width = 0, height = 0;  // window size in desktop pixels; the tile image is scaled to it
  int display = 0;            // SDL display index (the monitor for fullscreen)
};

// windows.scale if given; else for "windowed" min(1, 1600 / canvas width, 900 / canvas height), else 1.
double windowScale(const WallConfig& config);

// One placement per tile in tile id order; empty when windows.mode is "none".
std::vector<WindowPlacement> windowPlacements(const WallConfig& config, const TileLayout& layout);

}  // namespace tessera::wall
