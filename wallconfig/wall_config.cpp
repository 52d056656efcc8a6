// Parsing and validation of the wall configuration JSON (reference: docs/WALLCONFIG.md).
//
// Order of checks: JSON syntax and duplicate keys, then unknown keys everywhere (all reported in one
// message, as pbrt's ReportUnused, because a misspelled key usually explains the errors that follow),
// then types and values key by key, then the cross-key rules (canvas containment, overlaps, ownership).
#include "wallconfig/wall_config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"

namespace tessera::wall {

const char* toString(LayoutForm form) {
  return form == LayoutForm::Grid ? "grid" : "tiles";
}

const char* toString(WindowMode mode) {
  switch (mode) {
    case WindowMode::None:
      return "none";
    case WindowMode::Windowed:
      return "windowed";
    case WindowMode::Borderless:
      return "borderless";
    case WindowMode::Fullscreen:
      return "fullscreen";
  }
  return "?";
}

const char* toString(SwapMode mode) {
  return mode == SwapMode::Barrier ? "barrier" : "none";
}
const char* toString(PosterBezels bezels) {
  return bezels == PosterBezels::Keep ? "keep" : "crop";
}

const PixelRect& WallConfig::tileRect(TileId tile) const {
  TESSERA_CHECK(tile.value >= 0 && tile.value < tileCount());
  return tiles[tile.value];
}

namespace {

using json = nlohmann::json;

constexpr double kMaxWindowScale = 8;

// The valid keys of every object in the format, used for the unknown-key report and in messages.
using KeyList = std::vector<std::string_view>;
const KeyList kTopKeys = {"name",         "comment",       "canvas",     "grid", "tiles",  "windows",
                          "tile_windows", "display_ranks", "background", "swap", "poster", "physical"};
const KeyList kCanvasKeys = {"width", "height"};
const KeyList kGridKeys = {"columns", "rows", "tile_width", "tile_height", "bezel_x", "bezel_y"};
const KeyList kTileKeys = {"x", "y", "width", "height", "window"};
const KeyList kTileWindowKeys = {"x", "y", "display"};
const KeyList kWindowsKeys = {"mode", "scale", "origin"};
const KeyList kTileWindowsEntryKeys = {"tile", "x", "y", "display"};
const KeyList kDisplayRanksKeys = {"count", "assignment"};
const KeyList kPosterKeys = {"bezels"};
const KeyList kPhysicalKeys = {"tile_width_mm", "tile_height_mm", "bezel_x_mm", "bezel_y_mm"};

std::string joinKeys(const KeyList& keys) {
  std::string s;
  for (size_t i = 0; i < keys.size(); ++i) s += (i ? ", " : "") + std::string(keys[i]);
  return s;
}

std::string describe(const json& v) {
  return describeJson(v);
}

// The valid key closest to a misspelled one, if it is close enough to be a plausible typo.
std::string closestKey(std::string_view key, const KeyList& valid) {
  return closestName(key, valid);
}

std::string childPath(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string indexPath(const std::string& parent, size_t i) {
  std::string p = parent;
  p += '[';
  p += std::to_string(i);
  p += ']';
  return p;
}

// Reads typed values out of the parsed document, throwing InputError at the key's path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  FileLoc at(const std::string& path) const { return FileLoc{source_, -1, -1, path}; }
  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw InputError(at(path), message);
  }

  const json& requireObject(const json& v, const std::string& path, const std::string& shape) const {
    if (!v.is_object()) fail(path, "expected an object " + shape + ", found " + describe(v));
    return v;
  }
  const json& requireArray(const json& v, const std::string& path, const std::string& shape) const {
    if (!v.is_array()) fail(path, "expected an array " + shape + ", found " + describe(v));
    return v;
  }

  // An integer in [lo, hi]; `what` says what the number means ("tile width in pixels").
  int integer(const json& v, const std::string& path, int64_t lo, int64_t hi, const std::string& what) const {
    int64_t n = 0;
    bool in_int64 = true;
    if (v.is_number_unsigned()) {
      const uint64_t u = v.get<uint64_t>();
      in_int64 = u <= uint64_t(std::numeric_limits<int64_t>::max());
      n = in_int64 ? int64_t(u) : 0;
    } else if (v.is_number_integer()) {
      n = v.get<int64_t>();
    } else if (v.is_number_float()) {
      // 1920.0 is an integer written by a float-minded tool; 1920.5 is not.
      const double d = v.get<double>();
      if (!std::isfinite(d) || d != std::floor(d))
        fail(path, "expected an integer (" + what + "), found " + describe(v));
      in_int64 = std::fabs(d) < 9.0e18;
      n = in_int64 ? int64_t(d) : 0;
    } else {
      fail(path, "expected an integer (" + what + "), found " + describe(v));
    }
    if (!in_int64 || n < lo || n > hi) {
      std::string expected;
      if (lo == 1 && (in_int64 && n < lo))
        expected = "a positive integer";
      else if (lo == 0 && (in_int64 && n < lo))
        expected = "a non-negative integer";
      else if (in_int64 && n < lo)
        expected = "an integer of at least " + std::to_string(lo);
      else
        expected = "an integer of at most " + std::to_string(hi);
      fail(path, "expected " + expected + " (" + what + "), found " + describe(v));
    }
    return int(n);
  }

  double number(const json& v, const std::string& path, const std::string& what) const {
    if (!v.is_number()) fail(path, "expected a number (" + what + "), found " + describe(v));
    return v.get<double>();
  }

  template <typename E>
  E choice(const json& v, const std::string& path,
           const std::vector<std::pair<std::string_view, E>>& choices) const {
    if (v.is_string()) {
      const std::string s = v.get<std::string>();
      for (const auto& [name, value] : choices)
        if (s == name) return value;
    }
    std::string list;
    for (size_t i = 0; i < choices.size(); ++i) {
      if (i > 0) list += (i + 1 == choices.size()) ? (choices.size() > 2 ? ", or " : " or ") : ", ";
      list += '"';
      list += choices[i].first;
      list += '"';
    }
    fail(path, "must be " + list + ", found " + describe(v) + " instead");
  }

 private:
  std::string source_;
};

// --- unknown keys ---------------------------------------------------------------------------------

struct UnknownKey {
  std::string path;        // full key path
  std::string object;      // where it appeared: "in grid", "in tiles[2]", "at the top level"
  std::string suggestion;  // closest valid key, or empty
  const KeyList* valid;
};

void collectUnknown(const json& obj, const std::string& path, const KeyList& valid,
                    std::vector<UnknownKey>& out) {
  if (!obj.is_object()) return;  // wrong types are reported by the parser with their own message
  for (const auto& [key, value] : obj.items()) {
    if (std::find(valid.begin(), valid.end(), key) != valid.end()) continue;
    out.push_back({childPath(path, key), path.empty() ? "at the top level" : "in " + path,
                   closestKey(key, valid), &valid});
  }
}

void collectUnknownInArray(const json& arr, const std::string& path, const KeyList& valid,
                           std::vector<UnknownKey>& out, const char* nested_key = nullptr,
                           const KeyList* nested_valid = nullptr) {
  if (!arr.is_array()) return;
  for (size_t i = 0; i < arr.size(); ++i) {
    collectUnknown(arr[i], indexPath(path, i), valid, out);
    if (nested_key && arr[i].is_object() && arr[i].contains(nested_key))
      collectUnknown(arr[i][nested_key], childPath(indexPath(path, i), nested_key), *nested_valid, out);
  }
}

void reportUnknownKeys(const Reader& r, const json& doc) {
  std::vector<UnknownKey> unknown;
  collectUnknown(doc, "", kTopKeys, unknown);
  const std::pair<const char*, const KeyList*> objects[] = {
      {"canvas", &kCanvasKeys},   {"grid", &kGridKeys},
      {"windows", &kWindowsKeys}, {"display_ranks", &kDisplayRanksKeys},
      {"poster", &kPosterKeys},   {"physical", &kPhysicalKeys}};
  for (const auto& [key, valid] : objects)
    if (doc.contains(key)) collectUnknown(doc[key], key, *valid, unknown);
  if (doc.contains("tiles"))
    collectUnknownInArray(doc["tiles"], "tiles", kTileKeys, unknown, "window", &kTileWindowKeys);
  if (doc.contains("tile_windows"))
    collectUnknownInArray(doc["tile_windows"], "tile_windows", kTileWindowsEntryKeys, unknown);
  if (unknown.empty()) return;

  std::string message =
      unknown.size() == 1 ? "unknown key " : std::to_string(unknown.size()) + " unknown keys: ";
  for (size_t i = 0; i < unknown.size(); ++i) {
    const UnknownKey& u = unknown[i];
    if (i > 0) message += "; ";
    message += "\"" + u.path + "\" (";
    if (!u.suggestion.empty()) message += "did you mean \"" + u.suggestion + "\"? ";
    message += "valid keys " + u.object + ": " + joinKeys(*u.valid) + ")";
  }
  r.fail(unknown.front().path, message);
}

// --- the parts of the document ----------------------------------------------------------------------

constexpr int64_t kMaxSide = kMaxCanvasSide;

void parseGrid(const Reader& r, const json& g, WallConfig& cfg) {
  r.requireObject(g, "grid",
                  "{\"columns\", \"rows\", \"tile_width\", \"tile_height\", \"bezel_x\", \"bezel_y\"}");
  auto required = [&](const char* key) -> const json& {
    if (!g.contains(key)) r.fail("grid", std::string("missing required key \"") + key + "\" in grid");
    return g[key];
  };
  GridSpec& s = cfg.grid;
  s.columns = r.integer(required("columns"), "grid.columns", 1, kMaxTiles, "number of tile columns");
  s.rows = r.integer(required("rows"), "grid.rows", 1, kMaxTiles, "number of tile rows");
  s.tile_width = r.integer(required("tile_width"), "grid.tile_width", 1, kMaxSide, "tile width in pixels");
  s.tile_height =
      r.integer(required("tile_height"), "grid.tile_height", 1, kMaxSide, "tile height in pixels");
  if (int64_t(s.columns) * s.rows > kMaxTiles)
    r.fail("grid", "the grid has " + std::to_string(int64_t(s.columns) * s.rows) + " tiles; at most " +
                       std::to_string(kMaxTiles) + " are supported");
  // A negative bezel is an overlap; it must leave every tile a part of its own, so > -tile size.
  auto bezel = [&](const char* key, int tile_size, const char* axis) {
    if (!g.contains(key)) return 0;
    const std::string path = std::string("grid.") + key;
    const int b = r.integer(g[key], path, -int64_t(kMaxSide), kMaxSide,
                            std::string("hidden pixels between neighbouring tiles ") + axis);
    if (b <= -tile_size)
      r.fail(path,
             "a negative bezel is an overlap between neighbouring tiles and must be smaller than the tile: "
             "expected " +
                 std::string(key) + " > " + std::to_string(-tile_size) + ", found " + std::to_string(b));
    return b;
  };
  s.bezel_x_px = bezel("bezel_x", s.tile_width, "in x");
  s.bezel_y_px = bezel("bezel_y", s.tile_height, "in y");

  const int64_t w = int64_t(s.columns) * s.tile_width + int64_t(s.columns - 1) * s.bezel_x_px;
  const int64_t h = int64_t(s.rows) * s.tile_height + int64_t(s.rows - 1) * s.bezel_y_px;
  if (w > kMaxSide || h > kMaxSide)
    r.fail("grid", "the canvas would be " + std::to_string(w) + "x" + std::to_string(h) +
                       " pixels; at most " + std::to_string(kMaxSide) + " per side are supported");
  cfg.canvas_width = int(w);
  cfg.canvas_height = int(h);
  // Row-major, top row first: tile id = row * columns + column.
  for (int row = 0; row < s.rows; ++row)
    for (int col = 0; col < s.columns; ++col)
      cfg.tiles.push_back(PixelRect{col * (s.tile_width + s.bezel_x_px), row * (s.tile_height + s.bezel_y_px),
                                    s.tile_width, s.tile_height});
}

WindowOverride parseWindowOverride(const Reader& r, const json& w, const std::string& path) {
  WindowOverride o;
  if (w.contains("x"))
    o.x = r.integer(w["x"], childPath(path, "x"), -kMaxSide, kMaxSide, "window x on the desktop");
  if (w.contains("y"))
    o.y = r.integer(w["y"], childPath(path, "y"), -kMaxSide, kMaxSide, "window y on the desktop");
  if (w.contains("display"))
    o.display = r.integer(w["display"], childPath(path, "display"), 0, 255, "SDL display index");
  return o;
}

// A window override with the tile it is for and where it was written.
struct ListedWindow {
  int tile;
  WindowOverride window;
  std::string path;
};

// Explicit tiles; window overrides found in them go to `overrides`.
void parseTiles(const Reader& r, const json& doc, WallConfig& cfg, std::vector<ListedWindow>& overrides) {
  const json& arr =
      r.requireArray(doc["tiles"], "tiles", "of tile rectangles {\"x\", \"y\", \"width\", \"height\"}");
  if (arr.empty()) r.fail("tiles", "expected at least one tile, found an empty array");
  if (arr.size() > size_t(kMaxTiles))
    r.fail("tiles", "found " + std::to_string(arr.size()) + " tiles; at most " + std::to_string(kMaxTiles) +
                        " are supported");
  for (size_t i = 0; i < arr.size(); ++i) {
    const std::string path = indexPath("tiles", i);
    const json& t = r.requireObject(arr[i], path, "{\"x\", \"y\", \"width\", \"height\"}");
    auto required = [&](const char* key) -> const json& {
      if (!t.contains(key)) r.fail(path, std::string("missing required key \"") + key + "\" in " + path);
      return t[key];
    };
    PixelRect rect;
    rect.x = r.integer(required("x"), path + ".x", 0, kMaxSide, "canvas x of the tile's left edge");
    rect.y = r.integer(required("y"), path + ".y", 0, kMaxSide, "canvas y of the tile's top edge");
    rect.width = r.integer(required("width"), path + ".width", 1, kMaxSide, "tile width in pixels");
    rect.height = r.integer(required("height"), path + ".height", 1, kMaxSide, "tile height in pixels");
    if (int64_t(rect.x) + rect.width > kMaxSide || int64_t(rect.y) + rect.height > kMaxSide)
      r.fail(path, "tile " + std::to_string(i) + " (" + rect.str() +
                       ") reaches past the largest supported canvas (" + std::to_string(kMaxSide) +
                       " pixels per side)");
    cfg.tiles.push_back(rect);
    if (t.contains("window")) {
      const std::string wpath = path + ".window";
      r.requireObject(t["window"], wpath, "{\"x\", \"y\", \"display\"}");
      overrides.push_back({int(i), parseWindowOverride(r, t["window"], wpath), wpath});
    }
  }

  if (doc.contains("canvas")) {
    const json& c = r.requireObject(doc["canvas"], "canvas", "{\"width\", \"height\"}");
    for (const char* key : {"width", "height"})
      if (!c.contains(key)) r.fail("canvas", std::string("missing required key \"") + key + "\" in canvas");
    cfg.canvas_width = r.integer(c["width"], "canvas.width", 1, kMaxSide, "canvas width in pixels");
    cfg.canvas_height = r.integer(c["height"], "canvas.height", 1, kMaxSide, "canvas height in pixels");
    const PixelRect canvas = cfg.canvasRect();
    for (size_t i = 0; i < cfg.tiles.size(); ++i)
      if (!canvas.contains(cfg.tiles[i]))
        r.fail(indexPath("tiles", i), "tile " + std::to_string(i) + " (" + cfg.tiles[i].str() +
                                          ") extends beyond the canvas " + std::to_string(canvas.width) +
                                          "x" + std::to_string(canvas.height) + " given by \"canvas\"");
  } else {
    // The bounding box of the tiles, anchored at the canvas origin so tile coordinates are canvas pixels.
    for (const PixelRect& t : cfg.tiles) {
      cfg.canvas_width = std::max(cfg.canvas_width, t.right());
      cfg.canvas_height = std::max(cfg.canvas_height, t.bottom());
    }
  }

  // Explicit tiles must not overlap: the owner of a canvas pixel would otherwise be arbitrary.
  for (size_t j = 1; j < cfg.tiles.size(); ++j)
    for (size_t i = 0; i < j; ++i) {
      const PixelRect common = intersect(cfg.tiles[i], cfg.tiles[j]);
      if (common.empty()) continue;
      r.fail(
          indexPath("tiles", j),
          "tile " + std::to_string(j) + " (" + cfg.tiles[j].str() + ") overlaps tile " + std::to_string(i) +
              " (" + cfg.tiles[i].str() + ") by " + std::to_string(common.width) + "x" +
              std::to_string(common.height) +
              " pixels; explicit tiles must not overlap (for overlapping projectors use a grid with negative "
              "bezels)");
    }
}

// "windows", then the per-tile overrides: `listed` holds those from explicit tiles, tile_windows adds more.
void parseWindows(const Reader& r, const json& doc, WallConfig& cfg, std::vector<ListedWindow> listed) {
  WindowSettings& ws = cfg.windows;
  if (doc.contains("windows")) {
    const json& w = r.requireObject(doc["windows"], "windows", "{\"mode\", \"scale\", \"origin\"}");
    if (w.contains("mode"))
      ws.mode = r.choice<WindowMode>(w["mode"], "windows.mode",
                                     {{"none", WindowMode::None},
                                      {"windowed", WindowMode::Windowed},
                                      {"borderless", WindowMode::Borderless},
                                      {"fullscreen", WindowMode::Fullscreen}});
    if (w.contains("scale")) {
      const double s = r.number(w["scale"], "windows.scale", "window size / tile size");
      if (!(s > 0 && s <= kMaxWindowScale))
        r.fail("windows.scale", "expected a window scale in (0, " + std::to_string(int(kMaxWindowScale)) +
                                    "], found " + describe(w["scale"]));
      ws.scale = s;
    }
    if (w.contains("origin")) {
      const json& o = w["origin"];
      if (!o.is_array() || o.size() != 2)
        r.fail("windows.origin",
               "expected [x, y], the desktop position of the layout's top-left corner, found " + describe(o));
      ws.origin = std::array<int, 2>{r.integer(o[0], "windows.origin[0]", -kMaxSide, kMaxSide, "desktop x"),
                                     r.integer(o[1], "windows.origin[1]", -kMaxSide, kMaxSide, "desktop y")};
    }
    if (ws.mode == WindowMode::None)
      for (const char* key : {"scale", "origin"})
        if (w.contains(key))
          r.fail(std::string("windows.") + key,
                 std::string("windows.mode is \"none\" (no windows are opened), so \"") + key +
                     "\" has no effect; remove it or choose another mode");
  }

  ws.per_tile.assign(size_t(cfg.tileCount()), WindowOverride{});
  if (doc.contains("tile_windows")) {
    const json& arr =
        r.requireArray(doc["tile_windows"], "tile_windows", "of {\"tile\", \"x\", \"y\", \"display\"}");
    for (size_t i = 0; i < arr.size(); ++i) {
      const std::string path = indexPath("tile_windows", i);
      const json& e = r.requireObject(arr[i], path, "{\"tile\", \"x\", \"y\", \"display\"}");
      if (!e.contains("tile")) r.fail(path, "missing required key \"tile\" in " + path);
      const int tile = r.integer(e["tile"], path + ".tile", 0, cfg.tileCount() - 1,
                                 "tile id; the wall has " + std::to_string(cfg.tileCount()) + " tiles");
      listed.push_back({tile, parseWindowOverride(r, e, path), path});
    }
  }
  // A tile configured twice (in tiles[i].window and tile_windows, or twice in tile_windows) is
  // reported with both places.
  std::vector<std::string> where(size_t(cfg.tileCount()));
  for (const auto& [tile, o, path] : listed) {
    if (ws.mode == WindowMode::None)
      r.fail(path,
             "windows.mode is \"none\" (no windows are opened), so this window setting has no effect; "
             "remove it or choose another mode");
    if (!where[tile].empty())
      r.fail(path, "tile " + std::to_string(tile) + " already has its window set at " + where[tile] +
                       "; give each tile's window once");
    where[tile] = path;
    ws.per_tile[tile] = o;
  }
}

void parseDisplayRanks(const Reader& r, const json& doc, WallConfig& cfg) {
  const int tiles = cfg.tileCount();
  if (!doc.contains("display_ranks")) {
    cfg.displays = TileAssignment::contiguous(tiles, 1);
    return;
  }
  const json& d =
      r.requireObject(doc["display_ranks"], "display_ranks",
                      "{\"count\", \"assignment\"} (e.g. {\"count\": 2, \"assignment\": \"contiguous\"})");
  std::optional<int> count;
  if (d.contains("count")) {
    const json& c = d["count"];
    count = r.integer(c, "display_ranks.count", std::numeric_limits<int>::min(),
                      std::numeric_limits<int>::max(), "number of display ranks");
    if (*count < 1)
      r.fail("display_ranks.count", "expected at least 1 display rank, found " + std::to_string(*count));
  }
  const json assignment = d.contains("assignment") ? d["assignment"] : json("contiguous");
  if (assignment.is_array()) {
    std::vector<std::vector<TileId>> lists;
    for (size_t i = 0; i < assignment.size(); ++i) {
      const std::string path = indexPath("display_ranks.assignment", i);
      const json& list =
          r.requireArray(assignment[i], path, "of the tile ids display rank " + std::to_string(i) + " owns");
      lists.emplace_back();
      for (size_t k = 0; k < list.size(); ++k)
        lists.back().push_back(TileId{r.integer(list[k], indexPath(path, k), std::numeric_limits<int>::min(),
                                                std::numeric_limits<int>::max(), "tile id")});
    }
    if (count && *count != int(lists.size()))
      r.fail("display_ranks.count", "count is " + std::to_string(*count) +
                                        " but display_ranks.assignment lists " +
                                        std::to_string(lists.size()) + " display rank" +
                                        (lists.size() == 1 ? "" : "s") + "; give one list per display rank");
    cfg.displays = TileAssignment::fromLists(lists, tiles, r.at("display_ranks.assignment"));
    return;
  }
  const AssignmentKind kind = r.choice<AssignmentKind>(
      assignment, "display_ranks.assignment",
      {{"contiguous", AssignmentKind::Contiguous}, {"round-robin", AssignmentKind::RoundRobin}});
  const int n = count.value_or(1);
  if (n > tiles)
    r.fail("display_ranks.count", "display_ranks.count is " + std::to_string(n) + " but the wall has " +
                                      std::to_string(tiles) + " tile" + (tiles == 1 ? "" : "s") +
                                      "; every display rank needs at least one tile");
  cfg.displays = kind == AssignmentKind::RoundRobin ? TileAssignment::roundRobin(tiles, n)
                                                    : TileAssignment::contiguous(tiles, n);
}

void parseBackground(const Reader& r, const json& v, WallConfig& cfg) {
  if (!v.is_array() || v.size() != 3)
    r.fail("background", "expected [r, g, b] with three numbers in [0, 1], found " + describe(v));
  for (size_t i = 0; i < 3; ++i) {
    const std::string path = indexPath("background", i);
    const double c = r.number(v[i], path, "colour component in [0, 1]");
    if (!(c >= 0 && c <= 1)) r.fail(path, "expected a colour component in [0, 1], found " + describe(v[i]));
    cfg.background[i] = c;
  }
}

void parsePhysical(const Reader& r, const json& p, WallConfig& cfg) {
  r.requireObject(p, "physical", "{\"tile_width_mm\", \"tile_height_mm\", \"bezel_x_mm\", \"bezel_y_mm\"}");
  auto get = [&](const char* key, bool positive) -> std::optional<double> {
    if (!p.contains(key)) return std::nullopt;
    const std::string path = std::string("physical.") + key;
    const double v = r.number(p[key], path, "millimetres");
    if (!std::isfinite(v) || (positive && !(v > 0)))
      r.fail(path, std::string("expected a ") + (positive ? "positive " : "") +
                       "length in millimetres, found " + describe(p[key]));
    return v;
  };
  cfg.physical.tile_width_mm = get("tile_width_mm", true);
  cfg.physical.tile_height_mm = get("tile_height_mm", true);
  // Physical bezels may be negative too (projector overlap), like their pixel counterparts.
  cfg.physical.bezel_x_mm = get("bezel_x_mm", false);
  cfg.physical.bezel_y_mm = get("bezel_y_mm", false);
}

}  // namespace

WallConfig parseWallConfig(std::string_view json_text, const std::string& source) {
  const Reader r(source);
  const json doc = parseJsonTextStrict(json_text, source);
  if (!doc.is_object())
    throw InputError(
        FileLoc{source, -1, -1, ""},
        "expected a JSON object at the top level (a wall configuration), found " + describe(doc));
  reportUnknownKeys(r, doc);

  WallConfig cfg;
  cfg.source = source;
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) r.fail("name", "expected a string, found " + describe(doc["name"]));
    cfg.name = doc["name"].get<std::string>();
  }
  const bool has_grid = doc.contains("grid"), has_tiles = doc.contains("tiles");
  if (has_grid && has_tiles)
    r.fail("tiles", "give either \"grid\" (a regular wall) or \"tiles\" (explicit rectangles), not both");
  if (!has_grid && !has_tiles)
    throw InputError(
        FileLoc{source, -1, -1, ""},
        "missing the tile layout: expected a \"grid\" object or a \"tiles\" array (valid keys at the top "
        "level: " +
            joinKeys(kTopKeys) + ")");
  std::vector<ListedWindow> tile_overrides;
  if (has_grid) {
    if (doc.contains("canvas"))
      r.fail("canvas",
             "\"canvas\" cannot be combined with \"grid\": a grid's canvas follows from it (columns x "
             "tile_width + (columns - 1) x bezel_x, likewise for rows); remove \"canvas\" or use explicit "
             "\"tiles\"");
    cfg.form = LayoutForm::Grid;
    parseGrid(r, doc["grid"], cfg);
  } else {
    cfg.form = LayoutForm::Explicit;
    parseTiles(r, doc, cfg, tile_overrides);
  }
  parseWindows(r, doc, cfg, std::move(tile_overrides));
  parseDisplayRanks(r, doc, cfg);
  if (doc.contains("background")) parseBackground(r, doc["background"], cfg);
  if (doc.contains("swap"))
    cfg.swap =
        r.choice<SwapMode>(doc["swap"], "swap", {{"barrier", SwapMode::Barrier}, {"none", SwapMode::None}});
  if (doc.contains("poster")) {
    const json& p = r.requireObject(doc["poster"], "poster", "{\"bezels\": \"keep\" or \"crop\"}");
    if (p.contains("bezels"))
      cfg.poster_bezels = r.choice<PosterBezels>(
          p["bezels"], "poster.bezels", {{"keep", PosterBezels::Keep}, {"crop", PosterBezels::Crop}});
  }
  if (doc.contains("physical")) parsePhysical(r, doc["physical"], cfg);
  return cfg;
}

WallConfig loadWallConfig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(FileLoc{path, -1, -1, ""},
                     std::string("cannot open the wall configuration: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(FileLoc{path, -1, -1, ""}, "cannot read the wall configuration");
  return parseWallConfig(text.str(), path);
}

}  // namespace tessera::wall
