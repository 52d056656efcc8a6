// Canvas and tile geometry: grid math, exhaustive sub-pixel ownership, edges, overlaps, the poster.
#include "wallconfig/tile_layout.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "support/catch.h"

#include "tests/support/test_paths.h"
#include "wallconfig/wall_config.h"

using namespace tessera;
using namespace tessera::wall;
using nlohmann::json;

namespace {

WallConfig gridConfig(int columns, int rows, int w, int h, int bezel_x, int bezel_y) {
  const json doc = {{"grid",
                     {{"columns", columns},
                      {"rows", rows},
                      {"tile_width", w},
                      {"tile_height", h},
                      {"bezel_x", bezel_x},
                      {"bezel_y", bezel_y}}}};
  return parseWallConfig(doc.dump(), "grid.json");
}

// An irregular wall with a hole, a leading margin and tiles of different sizes (no overlaps).
WallConfig irregularConfig() {
  const json doc = {{"tiles", json::array({{{"x", 2}, {"y", 1}, {"width", 5}, {"height", 4}},
                                           {{"x", 7}, {"y", 0}, {"width", 3}, {"height", 7}},
                                           {{"x", 12}, {"y", 3}, {"width", 4}, {"height", 2}},
                                           {{"x", 2}, {"y", 6}, {"width", 4}, {"height", 3}}})},
                    {"canvas", {{"width", 17}, {"height", 10}}}};
  return parseWallConfig(doc.dump(), "irregular.json");
}

// The brute-force owner of a canvas sub-pixel: the lowest tile id whose scaled rectangle contains it.
int bruteOwner(const WallConfig& cfg, int64_t sx, int64_t sy, int level) {
  for (int t = 0; t < cfg.tileCount(); ++t) {
    const PixelRect& r = cfg.tiles[t];
    if (sx >= int64_t(r.x) * level && sx < int64_t(r.right()) * level && sy >= int64_t(r.y) * level &&
        sy < int64_t(r.bottom()) * level)
      return t;
  }
  return -1;
}

// Visits every canvas sub-pixel (plus a one-sub-pixel frame outside the canvas) and checks the owner of
// its pixel (what the tile router uses: ownerIndex(sx / L, sy / L)) against brute force; every
// tile-local sub-pixel index may be hit at most once. Returns the visible count.
int64_t checkExhaustively(const WallConfig& cfg, int level) {
  const TileLayout layout(cfg);
  std::vector<std::vector<int>> hits(size_t(cfg.tileCount()));
  for (int t = 0; t < cfg.tileCount(); ++t)
    hits[t].assign(size_t(layout.tileRect(TileId{t}).area()) * size_t(level) * size_t(level), 0);
  int64_t visible = 0, mismatches = 0, double_hits = 0;
  const int64_t canvas_w = int64_t(layout.canvasWidth()) * level,
                canvas_h = int64_t(layout.canvasHeight()) * level;
  for (int64_t sy = -1; sy <= canvas_h; ++sy)
    for (int64_t sx = -1; sx <= canvas_w; ++sx) {
      const bool on_canvas = sx >= 0 && sy >= 0 && sx < canvas_w && sy < canvas_h;
      const int owner = on_canvas ? layout.ownerIndex(int(sx / level), int(sy / level)) : -1;
      const int expected = bruteOwner(cfg, sx, sy, level);
      if (owner != expected) {
        ++mismatches;
        continue;
      }
      if (owner < 0) continue;
      ++visible;
      const PixelRect& r = layout.tileRect(TileId{owner});
      const int64_t index =
          (sy - int64_t(r.y) * level) * int64_t(r.width) * level + (sx - int64_t(r.x) * level);
      if (hits[owner][size_t(index)]++ > 0) ++double_hits;
    }
  CHECK(mismatches == 0);
  CHECK(double_hits == 0);
  return visible;
}

int64_t sumOfTileAreas(const WallConfig& cfg) {
  int64_t a = 0;
  for (const PixelRect& r : cfg.tiles) a += r.area();
  return a;
}

}  // namespace

TEST_CASE("grid tiles of odd sizes sit at multiples of tile size plus bezel") {
  const WallConfig cfg = gridConfig(3, 2, 7, 5, 3, 1);
  CHECK(cfg.canvas_width == 3 * 7 + 2 * 3);
  CHECK(cfg.canvas_height == 2 * 5 + 1);
  const TileLayout layout(cfg);
  CHECK(layout.tileRect(TileId{0}) == PixelRect{0, 0, 7, 5});
  CHECK(layout.tileRect(TileId{2}) == PixelRect{20, 0, 7, 5});
  CHECK(layout.tileRect(TileId{5}) == PixelRect{20, 6, 7, 5});
  CHECK(!layout.hasOverlaps());
  for (int t = 0; t < 6; ++t) CHECK(layout.ownedRect(TileId{t}) == layout.tileRect(TileId{t}));
  // Bezel pixels are hidden; the pixels on either side of them are not.
  CHECK(layout.ownerOfPixel(6, 0) == TileId{0});
  CHECK(!layout.ownerOfPixel(7, 0).has_value());
  CHECK(!layout.ownerOfPixel(9, 4).has_value());
  CHECK(layout.ownerOfPixel(10, 4) == TileId{1});
  CHECK(!layout.ownerOfPixel(3, 5).has_value());
  CHECK(layout.ownerOfPixel(3, 6) == TileId{3});
}

TEST_CASE("every canvas sub-pixel of a small wall belongs to exactly one tile or is hidden") {
  for (int level : {1, 2, 3}) {
    SECTION("odd grid with bezels, level " + std::to_string(level)) {
      const WallConfig cfg = gridConfig(3, 2, 7, 5, 3, 1);
      CHECK(checkExhaustively(cfg, level) == sumOfTileAreas(cfg) * level * level);
    }
    SECTION("irregular explicit tiles with holes, level " + std::to_string(level)) {
      const WallConfig cfg = irregularConfig();
      CHECK(checkExhaustively(cfg, level) == sumOfTileAreas(cfg) * level * level);
    }
    SECTION("overlapping grid (negative bezels), level " + std::to_string(level)) {
      const WallConfig cfg = gridConfig(3, 3, 6, 5, -2, -1);
      const TileLayout layout(cfg);
      // The overlap is counted once: the visible sub-pixels are the union, not the sum of the tiles.
      const int64_t union_area = int64_t(cfg.canvas_width) * cfg.canvas_height;
      CHECK(layout.visibleArea() == union_area);
      CHECK(checkExhaustively(cfg, level) == union_area * level * level);
      int64_t owned = 0;
      for (int t = 0; t < cfg.tileCount(); ++t) owned += layout.ownedRect(TileId{t}).area();
      CHECK(owned == union_area);
    }
  }
}

TEST_CASE("a pixel exactly on a tile or bezel edge belongs to the tile right of or below the edge") {
  const TileLayout grid(gridConfig(2, 2, 64, 32, 0, 0));
  CHECK(grid.ownerIndex(64, 1) == 1);
  CHECK(grid.ownerIndex(63, 1) == 0);
  CHECK(grid.ownerIndex(1, 32) == 2);
  CHECK(grid.ownerIndex(64, 32) == 3);
  CHECK(grid.ownerIndex(128, 10) == -1);
  CHECK(grid.ownerIndex(10, 64) == -1);
  CHECK(grid.ownerIndex(-1, 0) == -1);
  const TileLayout bezels(gridConfig(2, 1, 10, 10, 4, 0));  // bezel columns 10..13
  CHECK(bezels.ownerIndex(10, 5) == -1);
  CHECK(bezels.ownerIndex(13, 5) == -1);
  CHECK(bezels.ownerIndex(14, 5) == 1);
}

TEST_CASE("overlapping grid tiles give the overlap to the lowest tile id") {
  const WallConfig cfg = gridConfig(2, 2, 64, 32, -4, -2);
  const TileLayout layout(cfg);
  CHECK(layout.hasOverlaps());
  CHECK(cfg.canvas_width == 124);
  CHECK(cfg.canvas_height == 62);
  CHECK(layout.ownedRect(TileId{0}) == PixelRect{0, 0, 64, 32});
  CHECK(layout.ownedRect(TileId{1}) == PixelRect{64, 0, 60, 32});
  CHECK(layout.ownedRect(TileId{2}) == PixelRect{0, 32, 64, 30});
  CHECK(layout.ownedRect(TileId{3}) == PixelRect{64, 32, 60, 30});
  // The corner where all four overlap.
  CHECK(layout.ownerOfPixel(61, 31) == TileId{0});
  const auto covering = layout.tilesCoveringPixel(61, 31);
  CHECK(std::vector<TileId>(covering.begin(), covering.end()) ==
        std::vector<TileId>{TileId{0}, TileId{1}, TileId{2}, TileId{3}});
  CHECK(layout.tilesCoveringPixel(100, 10).size() == 1);
  CHECK(layout.tilesCoveringPixel(124, 10).empty());
  CHECK(layout.ownerIndex(64, 0) == 1);
  CHECK(layout.tileRect(TileId{1}).x == 60);  // the tile's buffer covers its full rectangle, overlap included
}

TEST_CASE("hidden columns and rows are counted only where no tile covers them") {
  const TileLayout layout(irregularConfig());
  // Columns 0-1 (margin), 10-11 (gap) and 16 (right margin) are empty in every row.
  CHECK(layout.hiddenColumnsBefore(0) == 0);
  CHECK(layout.hiddenColumnsBefore(1) == 1);
  CHECK(layout.hiddenColumnsBefore(2) == 2);
  CHECK(layout.hiddenColumnsBefore(11) == 3);
  CHECK(layout.hiddenColumnsBefore(12) == 4);
  CHECK(layout.hiddenColumnsBefore(17) == 5);
  // Row 9 is empty; row 5 is covered by tile 1 only, so it stays.
  CHECK(layout.hiddenRowsBefore(9) == 0);
  CHECK(layout.hiddenRowsBefore(10) == 1);
}

namespace {

// Pieces lie inside the poster, never overlap, and cover exactly the visible area; every piece's
// source lies inside its tile.
void checkPoster(const TileLayout& layout, const PosterLayout& poster) {
  std::vector<int> cover(size_t(poster.width) * size_t(poster.height), 0);
  int64_t area = 0;
  const PixelRect frame{0, 0, poster.width, poster.height};
  for (const PosterPiece& p : poster.pieces) {
    const PixelRect& tile = layout.tileRect(p.tile);
    CHECK(PixelRect{0, 0, tile.width, tile.height}.contains(p.source));
    REQUIRE(frame.contains(p.dest()));
    area += p.source.area();
    for (int y = p.dest_y; y < p.dest().bottom(); ++y)
      for (int x = p.dest_x; x < p.dest().right(); ++x) ++cover[size_t(y) * size_t(poster.width) + size_t(x)];
  }
  CHECK(area == layout.visibleArea());
  CHECK(std::count_if(cover.begin(), cover.end(), [](int c) { return c > 1; }) == 0);
}

}  // namespace

TEST_CASE("a poster with bezels kept is the canvas with every tile in place") {
  const TileLayout layout(gridConfig(3, 2, 7, 5, 3, 1));
  const PosterLayout poster = posterLayout(layout, PosterBezels::Keep);
  CHECK(poster.width == 27);
  CHECK(poster.height == 11);
  REQUIRE(poster.pieces.size() == 6);
  for (const PosterPiece& p : poster.pieces) {
    CHECK(p.source == PixelRect{0, 0, 7, 5});
    CHECK(p.dest() == layout.tileRect(p.tile));
  }
  checkPoster(layout, poster);
}

TEST_CASE("a poster with bezels cropped joins grid tiles edge to edge") {
  const TileLayout layout(gridConfig(3, 2, 7, 5, 3, 1));
  const PosterLayout poster = posterLayout(layout, PosterBezels::Crop);
  CHECK(poster.width == 21);
  CHECK(poster.height == 10);
  for (const PosterPiece& p : poster.pieces) {
    CHECK(p.dest_x == (p.tile.value % 3) * 7);
    CHECK(p.dest_y == (p.tile.value / 3) * 5);
  }
  checkPoster(layout, poster);
}

TEST_CASE("a poster of an overlapping grid shows each overlap once, from its owner") {
  const TileLayout layout(gridConfig(2, 2, 64, 32, -4, -2));
  for (PosterBezels mode : {PosterBezels::Keep, PosterBezels::Crop}) {
    const PosterLayout poster = posterLayout(layout, mode);
    CHECK(poster.width == 124);
    CHECK(poster.height == 62);
    REQUIRE(poster.pieces.size() == 4);
    CHECK(poster.pieces[3].source == PixelRect{4, 2, 60, 30});
    CHECK(poster.pieces[3].dest_x == 64);
    CHECK(poster.pieces[3].dest_y == 32);
    checkPoster(layout, poster);
  }
}

TEST_CASE("cropping an irregular wall removes only the columns and rows empty everywhere") {
  const TileLayout layout(irregularConfig());
  const PosterLayout keep = posterLayout(layout, PosterBezels::Keep);
  const PosterLayout crop = posterLayout(layout, PosterBezels::Crop);
  CHECK(keep.width == 17);
  CHECK(keep.height == 10);
  CHECK(crop.width == 12);
  CHECK(crop.height == 9);
  CHECK(crop.pieces[0].dest_x == 0);
  CHECK(crop.pieces[1].dest_x == 5);
  CHECK(crop.pieces[2].dest_x == 8);
  CHECK(crop.pieces[2].dest_y == 3);
  checkPoster(layout, keep);
  checkPoster(layout, crop);

  const WallConfig example = loadWallConfig(test::sourcePath("wallconfig/examples/irregular-3-screens.json"));
  const TileLayout example_layout(example);
  const PosterLayout example_crop = posterLayout(example_layout, PosterBezels::Crop);
  CHECK(example_crop.width == 1080 + 3840 + 1080);  // 6120 minus the two 60-pixel gaps
  CHECK(example_crop.height == 2160);
  checkPoster(example_layout, example_crop);
}
