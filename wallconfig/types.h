// Strong ids and the integer pixel rectangle shared by the wall model, its geometry and the rank plan.
//
// Tiles, display ranks and MPI ranks are all small integers; wrapping them keeps a tile id from being
// passed where a rank is expected (the compiler refuses).
#pragma once

#include <compare>
#include <cstdint>
#include <string>

namespace tessera::wall {

// A tile of the wall: 0..tileCount()-1, in the order of the configuration (row-major for a grid).
struct TileId {
  int value = 0;
  friend constexpr auto operator<=>(TileId, TileId) = default;
};

// A display rank counted among the display ranks: 0..displayCount()-1. The MPI rank that plays it is
// given by RankLayout (rank_assignment.h), so the configuration does not depend on the job size.
struct DisplayIndex {
  int value = 0;
  friend constexpr auto operator<=>(DisplayIndex, DisplayIndex) = default;
};

// An MPI rank in the world communicator.
struct Rank {
  int value = 0;
  friend constexpr auto operator<=>(Rank, Rank) = default;
};

// A half-open rectangle of pixels (or sub-pixels): columns [x, x + width), rows [y, y + height).
// Half-open edges make the tiles of a wall partition the canvas without double-counting a pixel.
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;

  constexpr int right() const { return x + width; }    // one past the last column
  constexpr int bottom() const { return y + height; }  // one past the last row
  constexpr bool empty() const { return width <= 0 || height <= 0; }
  constexpr int64_t area() const { return empty() ? 0 : int64_t(width) * int64_t(height); }
  constexpr bool contains(int px, int py) const {
    return px >= x && px < right() && py >= y && py < bottom();
  }
  constexpr bool contains(const PixelRect& r) const {
    return r.x >= x && r.right() <= right() && r.y >= y && r.bottom() <= bottom();
  }
  friend constexpr bool operator==(const PixelRect&, const PixelRect&) = default;

  // "x 0..1920, y 0..1080 (1920x1080)" for messages.
  std::string str() const {
    return "x " + std::to_string(x) + ".." + std::to_string(right()) + ", y " + std::to_string(y) + ".." +
           std::to_string(bottom()) + " (" + std::to_string(width) + "x" + std::to_string(height) + ")";
  }
};

// The common part of two rectangles (empty, with zero size, when they do not meet).
constexpr PixelRect intersect(const PixelRect& a, const PixelRect& b) {
  const int x0 = a.x > b.x ? a.x : b.x;
  const int y0 = a.y > b.y ? a.y : b.y;
  const int x1 = a.right() < b.right() ? a.right() : b.right();
  const int y1 = a.bottom() < b.bottom() ? a.bottom() : b.bottom();
  if (x1 <= x0 || y1 <= y0) return PixelRect{x0, y0, 0, 0};
  return PixelRect{x0, y0, x1 - x0, y1 - y0};
}

}  // namespace tessera::wall
