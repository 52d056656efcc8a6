// Window placement per tile: the per-mode defaults and the configured overrides.
#include "wallconfig/window_layout.h"

#include <string>

#include <nlohmann/json.hpp>
#include "support/catch.h"

#include "tests/support/test_paths.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/wall_config.h"

using namespace tessera;
using namespace tessera::wall;
using nlohmann::json;

namespace {

WallConfig example(const std::string& name) {
  return loadWallConfig(test::sourcePath("wallconfig/examples/" + name));
}

std::vector<WindowPlacement> placements(const WallConfig& cfg) {
  return windowPlacements(cfg, TileLayout(cfg));
}

bool overlap(const WindowPlacement& a, const WindowPlacement& b) {
  return !intersect(PixelRect{a.x, a.y, a.width, a.height}, PixelRect{b.x, b.y, b.width, b.height}).empty();
}

}  // namespace

TEST_CASE("a windowed preview that fits is laid out as the canvas, bezels as gaps") {
  const WallConfig cfg = example("wall-2x2.json");
  CHECK(windowScale(cfg) == 1.0);
  const auto w = placements(cfg);
  REQUIRE(w.size() == 4);
  CHECK(w[3].x == kPreviewOrigin + 656);
  CHECK(w[3].y == kPreviewOrigin + 376);
  CHECK(w[3].width == 640);
  CHECK(w[3].height == 360);
  CHECK(w[3].mode == WindowMode::Windowed);
  CHECK(w[3].owner == DisplayIndex{1});
  CHECK(w[0].display == 0);
}

TEST_CASE("a windowed preview of a large wall is scaled to fit the preview area") {
  json doc = json::parse(R"({"grid": {"columns": 4, "rows": 2, "tile_width": 1920, "tile_height": 1080,
                                      "bezel_x": 40, "bezel_y": 40}})");
  const WallConfig cfg = parseWallConfig(doc.dump(), "preview.json");
  const double s = windowScale(cfg);
  CHECK(s == Approx(1600.0 / 7800.0));
  const auto w = placements(cfg);
  REQUIRE(w.size() == 8);
  for (size_t i = 0; i < w.size(); ++i) {
    CHECK(w[i].x >= kPreviewOrigin);
    CHECK(w[i].y >= kPreviewOrigin);
    CHECK(w[i].x + w[i].width <= kPreviewOrigin + kPreviewFitWidth);
    CHECK(w[i].y + w[i].height <= kPreviewOrigin + kPreviewFitHeight);
    for (size_t j = 0; j < i; ++j) CHECK(!overlap(w[i], w[j]));
  }
  // The scaled bezel stays a visible gap between neighbours.
  CHECK(w[1].x - (w[0].x + w[0].width) == 8);
}

TEST_CASE("fullscreen tiles go edge to edge on their own host, one display each") {
  const WallConfig cfg = example("wall-4x2-bezels.json");
  const auto w = placements(cfg);
  REQUIRE(w.size() == 8);
  for (int t = 0; t < 8; ++t) {
    INFO("tile " << t);
    CHECK(w[t].mode == WindowMode::Fullscreen);
    CHECK(w[t].x == (t % 4) * 1920);  // bezels are not on the host's desktop
    CHECK(w[t].y == 0);               // each row is its own host's desktop
    CHECK(w[t].width == 1920);
    CHECK(w[t].height == 1080);
    CHECK(w[t].display == t % 4);
    CHECK(w[t].owner == DisplayIndex{t / 4});
  }
}

TEST_CASE("borderless windows of an overlapping grid sit side by side, not overlapped") {
  const json doc = json::parse(R"({"grid": {"columns": 3, "rows": 1, "tile_width": 800, "tile_height": 600,
                                            "bezel_x": -100}, "windows": {"mode": "borderless"}})");
  const auto w = placements(parseWallConfig(doc.dump(), "projectors.json"));
  REQUIRE(w.size() == 3);
  CHECK(w[1].x == 800);
  CHECK(w[2].x == 1600);
  CHECK(w[2].display == 0);
}

TEST_CASE("overrides replace only the fields they give") {
  const WallConfig cfg = example("irregular-3-screens.json");
  const auto w = placements(cfg);
  REQUIRE(w.size() == 3);
  CHECK(w[1].x == 0);  // alone on display rank 0's host
  CHECK(w[1].y == 0);
  CHECK(w[1].width == 3840);
  CHECK(w[0].x == 0);
  CHECK(w[0].y == 0);
  CHECK(w[2].x == 1080);  // from tiles[2].window
  CHECK(w[2].y == 0);
  CHECK(w[2].height == 1920);

  json doc = json::parse(R"({"grid": {"columns": 2, "rows": 1, "tile_width": 100, "tile_height": 50},
                             "windows": {"mode": "windowed", "scale": 0.5, "origin": [300, 200]},
                             "tile_windows": [{"tile": 1, "display": 2}]})");
  const auto s = placements(parseWallConfig(doc.dump(), "scaled.json"));
  CHECK(s[0].x == 300);
  CHECK(s[1].x == 350);
  CHECK(s[1].y == 200);
  CHECK(s[1].width == 50);
  CHECK(s[1].height == 25);
  CHECK(s[1].display == 2);
  CHECK(s[0].display == 0);
}

TEST_CASE("no windows are placed when the mode is none") {
  const WallConfig cfg = example("poster-4x4.json");
  CHECK(placements(cfg).empty());
}
