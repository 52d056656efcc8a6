// The wall configuration JSON: the shipped examples, defaults, and every validation error with its
// location (file and key) and message text.
#include "wallconfig/wall_config.h"

#include <filesystem>
#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>
#include "support/catch.h"

#include "common/base/error.h"
#include "tests/support/test_paths.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/window_layout.h"

using namespace tessera;
using namespace tessera::wall;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

WallConfig parse(const json& doc) {
  return parseWallConfig(doc.dump(), "test.json");
}

// A valid 2x2 grid wall that the error tests break one key at a time.
json gridWall() {
  return json::parse(R"({
    "grid": {"columns": 2, "rows": 2, "tile_width": 64, "tile_height": 32, "bezel_x": 4, "bezel_y": 2},
    "display_ranks": {"count": 2}
  })");
}

// Three non-overlapping explicit tiles.
json explicitWall() {
  return json::parse(R"({
    "tiles": [{"x": 0, "y": 0, "width": 100, "height": 50},
              {"x": 110, "y": 0, "width": 100, "height": 50},
              {"x": 0, "y": 60, "width": 210, "height": 40}]
  })");
}

// Parsing must fail with an InputError at `key` of test.json whose text contains every fragment.
void requireTextError(const std::string& text, const std::string& key,
                      std::initializer_list<std::string> fragments) {
  INFO("config: " << text);
  try {
    parseWallConfig(text, "test.json");
  } catch (const InputError& e) {
    INFO("message: " << e.what());
    CHECK(e.loc().file == "test.json");
    CHECK(e.loc().key == key);
    CHECK_THAT(e.what(), Contains("test.json"));
    if (!key.empty()) CHECK_THAT(e.what(), Contains("key '" + key + "'"));
    for (const std::string& f : fragments) CHECK_THAT(e.what(), Contains(f));
    return;
  }
  FAIL("the configuration was accepted");
}
void requireError(const json& doc, const std::string& key, std::initializer_list<std::string> fragments) {
  requireTextError(doc.dump(), key, fragments);
}

}  // namespace

TEST_CASE("every shipped example configuration parses and yields consistent geometry") {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::sourcePath("wallconfig/examples"))) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    INFO(entry.path().string());
    const WallConfig cfg = loadWallConfig(entry.path().string());
    CHECK(cfg.source == entry.path().string());
    CHECK(!cfg.name.empty());
    REQUIRE(cfg.tileCount() >= 1);
    const TileLayout layout(cfg);
    int64_t tile_area = 0;
    for (int t = 0; t < cfg.tileCount(); ++t) tile_area += cfg.tileRect(TileId{t}).area();
    CHECK(layout.visibleArea() == tile_area);  // no example overlaps
    const PosterLayout poster = posterLayout(layout, cfg.poster_bezels);
    CHECK(poster.pieces.size() == size_t(cfg.tileCount()));
    CHECK(windowPlacements(cfg, layout).size() ==
          (cfg.windows.mode == WindowMode::None ? 0u : size_t(cfg.tileCount())));
  }
  CHECK(count == 5);
}

TEST_CASE("the desktop example is one 1024x768 window with one display rank") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/desktop-1x1.json"));
  CHECK(cfg.form == LayoutForm::Grid);
  CHECK(cfg.canvas_width == 1024);
  CHECK(cfg.canvas_height == 768);
  REQUIRE(cfg.tileCount() == 1);
  CHECK(cfg.tiles[0] == PixelRect{0, 0, 1024, 768});
  CHECK(cfg.displayCount() == 1);
  CHECK(cfg.windows.mode == WindowMode::Windowed);
  CHECK(cfg.swap == SwapMode::Barrier);
}

TEST_CASE("the 2x2 test wall has 16-pixel mullions and one display rank per row") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/wall-2x2.json"));
  CHECK(cfg.canvas_width == 2 * 640 + 16);
  CHECK(cfg.canvas_height == 2 * 360 + 16);
  CHECK(cfg.tileRect(TileId{3}) == PixelRect{656, 376, 640, 360});
  REQUIRE(cfg.displayCount() == 2);
  CHECK(cfg.displays.kind() == AssignmentKind::Contiguous);
  const auto row0 = cfg.displays.tilesOf(DisplayIndex{0});
  const auto row1 = cfg.displays.tilesOf(DisplayIndex{1});
  CHECK(std::vector<TileId>(row0.begin(), row0.end()) == std::vector<TileId>{TileId{0}, TileId{1}});
  CHECK(std::vector<TileId>(row1.begin(), row1.end()) == std::vector<TileId>{TileId{2}, TileId{3}});
  CHECK(cfg.poster_bezels == PosterBezels::Crop);
}

TEST_CASE("the 4x2 wall derives 40-pixel bezels from its 55-inch panels") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/wall-4x2-bezels.json"));
  CHECK(cfg.grid.bezel_x_px == 40);
  CHECK(cfg.grid.bezel_y_px == 40);
  CHECK(cfg.canvas_width == 4 * 1920 + 3 * 40);
  CHECK(cfg.canvas_height == 2 * 1080 + 40);
  // The informational physical block is consistent with the pixel bezels: mullion / pixel pitch.
  REQUIRE(cfg.physical.tile_width_mm.has_value());
  REQUIRE(cfg.physical.bezel_x_mm.has_value());
  const double pitch_mm = *cfg.physical.tile_width_mm / cfg.grid.tile_width;
  CHECK(*cfg.physical.bezel_x_mm / pitch_mm == Approx(cfg.grid.bezel_x_px));
  CHECK(cfg.windows.mode == WindowMode::Fullscreen);
  CHECK(cfg.displayCount() == 2);
}

TEST_CASE("the poster example opens no window and spreads the centre tiles over display ranks") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/poster-4x4.json"));
  CHECK(cfg.canvas_width == 16384);
  CHECK(cfg.canvas_height == 16384);
  CHECK(cfg.windows.mode == WindowMode::None);
  CHECK(cfg.displays.kind() == AssignmentKind::Explicit);
  REQUIRE(cfg.displayCount() == 4);
  for (int t : {5, 6, 9, 10})
    for (int u : {5, 6, 9, 10})
      if (t != u) CHECK(cfg.displays.ownerOf(TileId{t}) != cfg.displays.ownerOf(TileId{u}));
  CHECK(cfg.background == std::array<double, 3>{1, 1, 1});
  CHECK(cfg.swap == SwapMode::None);
}

TEST_CASE("the irregular example takes its canvas from the bounding box and keeps its window override") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/irregular-3-screens.json"));
  CHECK(cfg.form == LayoutForm::Explicit);
  CHECK(cfg.canvas_width == 6120);
  CHECK(cfg.canvas_height == 2160);
  CHECK(cfg.displays.kind() == AssignmentKind::Explicit);
  CHECK(cfg.displays.ownerOf(TileId{1}) == DisplayIndex{0});
  CHECK(cfg.displays.ownerOf(TileId{2}) == DisplayIndex{1});
  CHECK(cfg.windows.per_tile[2].x == 1080);
  CHECK(cfg.windows.per_tile[2].y == 0);
  CHECK(!cfg.windows.per_tile[0].x.has_value());
}

TEST_CASE("omitted keys take their documented defaults") {
  const WallConfig cfg = parse(json::parse(R"({"grid": {"columns": 3, "rows": 1, "tile_width": 10,
                                                         "tile_height": 20}})"));
  CHECK(cfg.grid.bezel_x_px == 0);
  CHECK(cfg.grid.bezel_y_px == 0);
  CHECK(cfg.canvas_width == 30);
  CHECK(cfg.displayCount() == 1);
  CHECK(cfg.displays.kind() == AssignmentKind::Contiguous);
  CHECK(cfg.windows.mode == WindowMode::Windowed);
  CHECK(!cfg.windows.scale.has_value());
  CHECK(cfg.background == std::array<double, 3>{0, 0, 0});
  CHECK(cfg.swap == SwapMode::Barrier);
  CHECK(cfg.poster_bezels == PosterBezels::Keep);
  CHECK(cfg.name.empty());
}

TEST_CASE("grid tiles are numbered row-major from the top left") {
  const WallConfig cfg = parse(gridWall());
  REQUIRE(cfg.tileCount() == 4);
  CHECK(cfg.tiles[0] == PixelRect{0, 0, 64, 32});
  CHECK(cfg.tiles[1] == PixelRect{68, 0, 64, 32});
  CHECK(cfg.tiles[2] == PixelRect{0, 34, 64, 32});
  CHECK(cfg.tiles[3] == PixelRect{68, 34, 64, 32});
  CHECK(cfg.canvas_width == 132);
  CHECK(cfg.canvas_height == 66);
}

TEST_CASE("an explicit canvas may be larger than the tiles' bounding box") {
  json doc = explicitWall();
  doc["canvas"] = {{"width", 300}, {"height", 120}};
  const WallConfig cfg = parse(doc);
  CHECK(cfg.canvas_width == 300);
  CHECK(cfg.canvas_height == 120);
  const WallConfig bbox = parse(explicitWall());
  CHECK(bbox.canvas_width == 210);
  CHECK(bbox.canvas_height == 100);
}

TEST_CASE("integral numbers written as floats are accepted as integers") {
  json doc = gridWall();
  doc["grid"]["tile_width"] = 64.0;
  CHECK(parse(doc).grid.tile_width == 64);
}

TEST_CASE("a JSON syntax error names the line and byte offset") {
  const std::string text = "{\n  \"grid\": {\"columns\": 1,,\n}";
  try {
    parseWallConfig(text, "broken.json");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().file == "broken.json");
    CHECK(e.loc().line == 2);
    CHECK(e.loc().byte_offset == 26);
    CHECK(text[size_t(e.loc().byte_offset)] == ',');
    CHECK_THAT(e.what(), Contains("broken.json:2: byte 26: invalid JSON"));
  }
}

TEST_CASE("a duplicate key is an error, not silently the last value") {
  requireTextError(R"({"grid": {"columns": 1, "rows": 1, "tile_width": 8, "tile_height": 8, "columns": 2}})",
                   "grid.columns", {"duplicate key"});
  requireTextError(
      R"({"tiles": [{"x": 0, "y": 0, "width": 8, "height": 8}, {"x": 8, "x": 9, "y": 0, "width": 8,
                  "height": 8}]})",
      "tiles[1].x", {"duplicate key"});
}

TEST_CASE("the top level must be an object") {
  requireTextError("[1, 2]", "", {"expected a JSON object at the top level", "found an array [1,2]"});
}

TEST_CASE("an unknown key is reported with the closest valid key and the valid choices") {
  json doc = gridWall();
  doc["grid"]["colums"] = 2;
  requireError(doc, "grid.colums",
               {"unknown key \"grid.colums\"", "did you mean \"columns\"?",
                "valid keys in grid: columns, rows, tile_width, tile_height, bezel_x, bezel_y"});
}

TEST_CASE("all unknown keys of the file are reported together") {
  json doc = explicitWall();
  doc["swapp"] = "barrier";
  doc["tiles"][1]["window"] = {{"display", 0}, {"fullscreen", true}};
  doc["tile_windows"] = json::array({{{"tile", 0}, {"z", 1}}});
  requireError(doc, "swapp",
               {"3 unknown keys", "\"swapp\" (did you mean \"swap\"? valid keys at the top level:",
                "\"tiles[1].window.fullscreen\"", "valid keys in tiles[1].window: x, y, display",
                "\"tile_windows[0].z\""});
}

TEST_CASE("the layout must be given once: a grid or explicit tiles") {
  requireTextError(R"({"swap": "none"})", "",
                   {"missing the tile layout", "\"grid\" object or a \"tiles\" array"});
  json both = gridWall();
  both["tiles"] = explicitWall()["tiles"];
  requireError(both, "tiles", {"either \"grid\"", "not both"});
  json canvas = gridWall();
  canvas["canvas"] = {{"width", 10}, {"height", 10}};
  requireError(canvas, "canvas", {"cannot be combined with \"grid\""});
}

TEST_CASE("wrong value types say what was expected and what was found") {
  json s = gridWall();
  s["grid"]["columns"] = "2";
  requireError(s, "grid.columns", {"expected an integer (number of tile columns), found the string \"2\""});
  json f = gridWall();
  f["grid"]["rows"] = 1.5;
  requireError(f, "grid.rows", {"expected an integer (number of tile rows), found 1.5"});
  json b = gridWall();
  b["grid"]["tile_height"] = true;
  requireError(b, "grid.tile_height", {"found true"});
  json a = gridWall();
  a["grid"] = json::array({2, 2});
  requireError(a, "grid", {"expected an object", "found an array [2,2]"});
  json t = explicitWall();
  t["tiles"] = {{"x", 0}};
  requireError(t, "tiles", {"expected an array of tile rectangles", "found an object"});
  json n = gridWall();
  n["name"] = 3;
  requireError(n, "name", {"expected a string, found 3"});
}

TEST_CASE("sizes must be positive") {
  json w = gridWall();
  w["grid"]["tile_width"] = 0;
  requireError(w, "grid.tile_width", {});
  try {
    parse(w);
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "test.json: key 'grid.tile_width': expected a positive integer (tile width in pixels), found 0");
  }
  json c = gridWall();
  c["grid"]["columns"] = -1;
  requireError(c, "grid.columns", {"expected a positive integer (number of tile columns), found -1"});
  json e = explicitWall();
  e["tiles"][2]["height"] = -40;
  requireError(e, "tiles[2].height", {"expected a positive integer (tile height in pixels), found -40"});
  json v = explicitWall();
  v["canvas"] = {{"width", 0}, {"height", 100}};
  requireError(v, "canvas.width", {"expected a positive integer (canvas width in pixels), found 0"});
}

TEST_CASE("a missing required key names the object it belongs to") {
  json g = gridWall();
  g["grid"].erase("tile_height");
  requireError(g, "grid", {"missing required key \"tile_height\" in grid"});
  json t = explicitWall();
  t["tiles"][1].erase("y");
  requireError(t, "tiles[1]", {"missing required key \"y\" in tiles[1]"});
}

TEST_CASE("a negative bezel must overlap less than a whole tile") {
  json ok = gridWall();
  ok["grid"]["bezel_x"] = -63;
  const WallConfig cfg = parse(ok);
  CHECK(cfg.tiles[1].x == 1);
  CHECK(cfg.canvas_width == 65);
  json bad = gridWall();
  bad["grid"]["bezel_x"] = -64;
  requireError(bad, "grid.bezel_x", {"must be smaller than the tile", "expected bezel_x > -64, found -64"});
  json bady = gridWall();
  bady["grid"]["bezel_y"] = -100;
  requireError(bady, "grid.bezel_y", {"expected bezel_y > -32, found -100"});
}

TEST_CASE("canvas and tile counts beyond the supported limits are rejected") {
  json wide = gridWall();
  wide["grid"]["columns"] = 1000;
  wide["grid"]["rows"] = 1;
  wide["grid"]["tile_width"] = 4096;
  requireError(wide, "grid", {"the canvas would be 4099996x32 pixels", "at most 1048576"});
  json many = gridWall();
  many["grid"]["columns"] = 64;
  many["grid"]["rows"] = 64;
  requireError(many, "grid", {"the grid has 4096 tiles; at most 1024"});
}

TEST_CASE("explicit tiles must lie inside the given canvas and at non-negative coordinates") {
  json doc = explicitWall();
  doc["canvas"] = {{"width", 200}, {"height", 100}};
  requireError(doc, "tiles[1]", {"tile 1 (x 110..210, y 0..50 (100x50)) extends beyond the canvas 200x100"});
  json neg = explicitWall();
  neg["tiles"][0]["x"] = -5;
  requireError(neg, "tiles[0].x",
               {"expected a non-negative integer (canvas x of the tile's left edge), found -5"});
}

TEST_CASE("overlapping explicit tiles are rejected with the overlap size") {
  json doc = explicitWall();
  doc["tiles"][2]["y"] = 30;  // 20 rows into tiles 0 and 1
  requireError(
      doc, "tiles[2]",
      {"tile 2 (x 0..210, y 30..70 (210x40)) overlaps tile 0", "by 100x20 pixels", "negative bezels"});
  json empty = explicitWall();
  empty["tiles"] = json::array();
  requireError(empty, "tiles", {"expected at least one tile"});
}

TEST_CASE("tiles that only touch along an edge do not overlap") {
  json doc = explicitWall();
  doc["tiles"][1]["x"] = 100;  // shares the column edge x = 100 with tile 0
  doc["tiles"][2]["y"] = 50;   // shares the row edge y = 50
  CHECK(parse(doc).tileCount() == 3);
}

TEST_CASE("invalid enum values list the valid choices") {
  json m = gridWall();
  m["windows"] = {{"mode", "fullscren"}};
  requireError(
      m, "windows.mode",
      {"must be \"none\", \"windowed\", \"borderless\", or \"fullscreen\", found the string \"fullscren\" "
       "instead"});
  json s = gridWall();
  s["swap"] = "vsync";
  requireError(s, "swap", {"must be \"barrier\" or \"none\", found the string \"vsync\" instead"});
  json p = gridWall();
  p["poster"] = {{"bezels", "hide"}};
  requireError(p, "poster.bezels", {"must be \"keep\" or \"crop\""});
  json a = gridWall();
  a["display_ranks"]["assignment"] = "random";
  requireError(a, "display_ranks.assignment", {"must be \"contiguous\" or \"round-robin\""});
  json n = gridWall();
  n["swap"] = 1;
  requireError(n, "swap", {"found 1 instead"});
}

TEST_CASE("the display rank count must be between 1 and the number of tiles") {
  json zero = gridWall();
  zero["display_ranks"]["count"] = 0;
  requireError(zero, "display_ranks.count", {"expected at least 1 display rank, found 0"});
  json many = gridWall();
  many["display_ranks"]["count"] = 5;
  requireError(
      many, "display_ranks.count",
      {"display_ranks.count is 5 but the wall has 4 tiles", "every display rank needs at least one tile"});
  json type = gridWall();
  type["display_ranks"] = 2;
  requireError(type, "display_ranks", {"expected an object {\"count\", \"assignment\"}"});
}

TEST_CASE("an explicit assignment owns every tile exactly once") {
  json twice = gridWall();
  twice["display_ranks"] = {{"assignment", {{0, 1}, {1, 2, 3}}}};
  requireError(
      twice, "display_ranks.assignment[1][0]",
      {"tile 1 is assigned to display rank 0 (at display_ranks.assignment[0][1]) and again to display "
       "rank 1"});
  json never = gridWall();
  never["display_ranks"] = {{"assignment", {{0}, {1}}}};
  requireError(never, "display_ranks.assignment", {"tiles 2, 3 are not assigned to any display rank"});
  json range = gridWall();
  range["display_ranks"] = {{"assignment", {{0, 1, 2}, {4}}}};
  requireError(range, "display_ranks.assignment[1][0]", {"expected a tile id in 0..3", "found 4"});
  json empty = gridWall();
  empty["display_ranks"] = {{"assignment", {{0, 1, 2, 3}, json::array()}}};
  requireError(empty, "display_ranks.assignment[1]", {"display rank 1 owns no tile"});
  json count = gridWall();
  count["display_ranks"] = {{"count", 3}, {"assignment", {{0, 1}, {2, 3}}}};
  requireError(count, "display_ranks.count",
               {"count is 3 but display_ranks.assignment lists 2 display ranks"});
  json shape = gridWall();
  shape["display_ranks"] = {{"assignment", {0, 1, 2, 3}}};
  requireError(shape, "display_ranks.assignment[0]",
               {"expected an array of the tile ids display rank 0 owns"});
  json ok = gridWall();
  ok["display_ranks"] = {{"count", 2}, {"assignment", {{3, 0}, {2, 1}}}};
  const WallConfig cfg = parse(ok);
  CHECK(cfg.displays.ownerOf(TileId{0}) == DisplayIndex{0});
  CHECK(cfg.displays.ownerOf(TileId{1}) == DisplayIndex{1});
}

TEST_CASE("the background is three colour components in [0, 1]") {
  json ok = gridWall();
  ok["background"] = {0.25, 0.5, 1};
  CHECK(parse(ok).background == std::array<double, 3>{0.25, 0.5, 1});
  json two = gridWall();
  two["background"] = {1, 0};
  requireError(two, "background", {"expected [r, g, b] with three numbers in [0, 1], found an array [1,0]"});
  json big = gridWall();
  big["background"] = {0, 1.5, 0};
  requireError(big, "background[1]", {"expected a colour component in [0, 1], found 1.5"});
  json str = gridWall();
  str["background"] = {0, 0, "1"};
  requireError(str, "background[2]", {"expected a number", "found the string \"1\""});
}

TEST_CASE("window settings are validated and cannot be given without windows") {
  json scale = gridWall();
  scale["windows"] = {{"mode", "windowed"}, {"scale", 0}};
  requireError(scale, "windows.scale", {"expected a window scale in (0, 8], found 0"});
  json origin = gridWall();
  origin["windows"] = {{"origin", {1, 2, 3}}};
  requireError(origin, "windows.origin", {"expected [x, y]"});
  json none = gridWall();
  none["windows"] = {{"mode", "none"}, {"scale", 0.5}};
  requireError(none, "windows.scale", {"windows.mode is \"none\"", "has no effect"});
  json none_tile = gridWall();
  none_tile["windows"] = {{"mode", "none"}};
  none_tile["tile_windows"] = json::array({{{"tile", 1}, {"x", 0}}});
  requireError(none_tile, "tile_windows[0]", {"windows.mode is \"none\""});
  json twice = gridWall();
  twice["tile_windows"] = json::array({{{"tile", 1}, {"x", 0}}, {{"tile", 1}, {"display", 1}}});
  requireError(twice, "tile_windows[1]", {"tile 1 already has its window set at tile_windows[0]"});
  json nested = explicitWall();
  nested["tiles"][2]["window"] = {{"x", 5}};
  nested["tile_windows"] = json::array({{{"tile", 2}, {"y", 7}}});
  requireError(nested, "tile_windows[0]", {"tile 2 already has its window set at tiles[2].window"});
  json range = gridWall();
  range["tile_windows"] = json::array({{{"tile", 4}}});
  requireError(range, "tile_windows[0].tile", {"expected an integer of at most 3", "the wall has 4 tiles"});
  json missing = gridWall();
  missing["tile_windows"] = json::array({{{"x", 4}}});
  requireError(missing, "tile_windows[0]", {"missing required key \"tile\""});
  json display = gridWall();
  display["tile_windows"] = json::array({{{"tile", 0}, {"display", -1}}});
  requireError(display, "tile_windows[0].display", {"expected a non-negative integer (SDL display index)"});
}

TEST_CASE("physical sizes are positive lengths in millimetres") {
  json ok = gridWall();
  ok["physical"] = {{"tile_width_mm", 500.5}, {"bezel_x_mm", -3}};
  const WallConfig cfg = parse(ok);
  CHECK(cfg.physical.tile_width_mm == 500.5);
  CHECK(cfg.physical.bezel_x_mm == -3);
  CHECK(!cfg.physical.tile_height_mm.has_value());
  json bad = gridWall();
  bad["physical"] = {{"tile_height_mm", 0}};
  requireError(bad, "physical.tile_height_mm", {"expected a positive length in millimetres, found 0"});
}

TEST_CASE("a missing file is an input error naming it") {
  const std::string path = test::binaryPath("no-such-wall.json");
  try {
    loadWallConfig(path);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().file == path);
    CHECK_THAT(e.what(), Contains("cannot open the wall configuration"));
  }
}
