// Transfer functions: piecewise-linear evaluation, range resolution, presets, and the two file formats
// (the project's JSON and ParaView's exported colour-map JSON; docs/FORMATS.md, "Transfer functions").
#include "common/model/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"
#include "common/model/color_space.h"

namespace tessera {
namespace {

using nlohmann::json;

// Segments of a ParaView map drawn in a non-RGB colour space, or of an opacity curve with a non-default
// sharpness, are approximated by linear pieces, bisected until the curve at each piece's middle is
// within kSegmentTolerance of the chord (at least 2^kMinDepth, at most 2^kMaxDepth pieces). Fixed
// sampling is not enough: the diverging map turns sharply at its white midpoint.
constexpr double kSegmentTolerance = 0.25 / 255.0;
constexpr int kMinDepth = 2;
constexpr int kMaxDepth = 10;

double maxDeviation(double a, double b) {
  return std::fabs(a - b);
}
double maxDeviation(const glm::dvec3& a, const glm::dvec3& b) {
  return std::max({std::fabs(a.x - b.x), std::fabs(a.y - b.y), std::fabs(a.z - b.z)});
}

// Appends (t, f(t)) for the piece ends in (t0, t1], t1 included; f(t0) = v0 and f(t1) = v1.
template <typename V, typename F, typename Emit>
void sampleSegment(const F& f, double t0, const V& v0, double t1, const V& v1, int depth, const Emit& emit) {
  const double tm = 0.5 * (t0 + t1);
  const V vm = f(tm);
  if (depth < kMaxDepth && (depth < kMinDepth || maxDeviation(vm, (v0 + v1) * 0.5) > kSegmentTolerance)) {
    sampleSegment(f, t0, v0, tm, vm, depth + 1, emit);
    sampleSegment(f, tm, vm, t1, v1, depth + 1, emit);
  } else {
    emit(t1, v1);
  }
}

// The opacity ramp given to ParaView maps that carry no "Points": ParaView's own default ramps to 1,
// which with our dt convention makes every segment of length dt opaque and hides the interior.
constexpr double kDefaultRampAlpha = 0.6;

// ---------------------------------------------------------------------------------------------------
// Piecewise-linear evaluation.

// Value at s of points sorted by s. upper_bound finds the first point strictly right of s, so at a
// duplicated s (a jump) the later point, the right-hand value, is used, and no segment has zero width.
template <typename Point, typename Get>
auto evaluate(const std::vector<Point>& points, double s, Get get) -> decltype(get(points.front())) {
  TESSERA_CHECK(!points.empty());
  auto right =
      std::upper_bound(points.begin(), points.end(), s, [](double v, const Point& p) { return v < p.s; });
  if (right == points.begin()) return get(points.front());
  if (right == points.end()) return get(points.back());
  const Point& a = *(right - 1);
  const Point& b = *right;
  const double t = (s - a.s) / (b.s - a.s);  // b.s > s >= a.s, so the width is positive
  return get(a) + (get(b) - get(a)) * t;
}

// ---------------------------------------------------------------------------------------------------
// JSON validation helpers: every failure names the file and the key path.

struct Source {
  std::string file;
};

[[noreturn]] void fail(const Source& src, const std::string& key, const std::string& message) {
  FileLoc loc;
  loc.file = src.file;
  loc.key = key;
  throw InputError(loc, message);
}

std::string describe(const json& v) {
  std::string kind;
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      kind = "a boolean";
      break;
    case json::value_t::string:
      kind = "a string";
      break;
    case json::value_t::array:
      return "an array of " + std::to_string(v.size()) + " elements";
    case json::value_t::object:
      return "an object";
    case json::value_t::binary:
    case json::value_t::discarded:
      return "an unsupported value";
    default:
      kind = "a number";
      break;
  }
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return kind + " " + text;
}

std::string formatNumber(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

double number(const Source& src, const json& v, const std::string& key, const std::string& what) {
  if (!v.is_number()) fail(src, key, "expected " + what + " (a number), found " + describe(v));
  const double x = v.get<double>();
  // JSON has no Inf or NaN; this guards values built by other code paths.
  if (!std::isfinite(x)) fail(src, key, "expected " + what + " (a finite number), found " + v.dump());
  return x;
}

double unitNumber(const Source& src, const json& v, const std::string& key, const std::string& what) {
  const double x = number(src, v, key, what);
  if (x < 0.0 || x > 1.0) fail(src, key, "expected " + what + " in [0, 1], found " + formatNumber(x));
  return x;
}

glm::dvec3 rgbTriple(const Source& src, const json& v, const std::string& key) {
  if (!v.is_array() || v.size() != 3) fail(src, key, "expected a colour [r, g, b], found " + describe(v));
  glm::dvec3 c;
  for (int i = 0; i < 3; ++i) c[i] = unitNumber(src, v[i], key, "a colour component");
  return c;
}

json parseJson(const std::string& text, const std::string& file) {
  return parseJsonText(text, file);
}

std::string fileStem(const std::string& file) {
  return std::filesystem::path(file).stem().string();
}

// ---------------------------------------------------------------------------------------------------
// The project's format.

const char* const kOwnKeys[] = {"name", "space", "color", "opacity", "dt", "background", "comment"};

std::string validOwnKeys() {
  std::string s;
  for (const char* k : kOwnKeys) s += (s.empty() ? "" : ", ") + std::string("\"") + k + "\"";
  return s;
}

// Checks the ordering rules shared by both lists: non-decreasing s, at most two points at one s (a
// jump), and for relative TFs s within [0, 1].
void checkPointOrder(const Source& src, const std::string& list, const std::vector<double>& s,
                     bool relative) {
  for (size_t i = 0; i < s.size(); ++i) {
    const std::string key = list + "[" + std::to_string(i) + "]";
    if (relative && (s[i] < 0.0 || s[i] > 1.0))
      fail(src, key,
           "expected a relative scalar value in [0, 1] (\"space\": \"relative\"), found " +
               formatNumber(s[i]) + "; use \"space\": \"data\" for data units");
    if (i == 0) continue;
    if (s[i] < s[i - 1])
      fail(src, key,
           "points must be sorted by scalar value: s = " + formatNumber(s[i]) +
               " comes after s = " + formatNumber(s[i - 1]));
    if (i >= 2 && s[i] == s[i - 1] && s[i] == s[i - 2])
      fail(src, key,
           "at most two points may share a scalar value (two make a jump), found a third at s = " +
               formatNumber(s[i]));
  }
}

const json& requireList(const Source& src, const json& root, const std::string& name,
                        const std::string& shape) {
  auto it = root.find(name);
  if (it == root.end()) fail(src, name, "missing required key; expected a list of points " + shape);
  if (!it->is_array()) fail(src, name, "expected a list of points " + shape + ", found " + describe(*it));
  if (it->empty()) fail(src, name, "expected at least one point " + shape + ", found an empty list");
  return *it;
}

TransferFunction parseOwn(const json& root, const Source& src) {
  if (!root.is_object())
    fail(src, "",
         "expected a transfer function object {\"color\": ..., \"opacity\": ...} or a ParaView colour-map "
         "array, found " +
             describe(root));
  for (const auto& [key, value] : root.items()) {
    if (std::find(std::begin(kOwnKeys), std::end(kOwnKeys), key) == std::end(kOwnKeys))
      fail(src, key, "unknown key; valid keys: " + validOwnKeys());
  }

  TransferFunction tf;
  tf.name = fileStem(src.file);
  if (auto it = root.find("name"); it != root.end()) {
    if (!it->is_string()) fail(src, "name", "expected a string, found " + describe(*it));
    tf.name = it->get<std::string>();
  }
  if (auto it = root.find("comment"); it != root.end() && !it->is_string())
    fail(src, "comment", "expected a string, found " + describe(*it));
  if (auto it = root.find("space"); it != root.end()) {
    if (!it->is_string() || (*it != "relative" && *it != "data"))
      fail(src, "space", "expected \"relative\" or \"data\", found " + describe(*it));
    tf.relative = *it == "relative";
  }
  if (auto it = root.find("dt"); it != root.end()) {
    tf.dt = number(src, *it, "dt", "an object-space reference length");
    if (tf.dt <= 0.0) fail(src, "dt", "expected a positive length, found " + formatNumber(tf.dt));
  }
  if (auto it = root.find("background"); it != root.end()) tf.background = rgbTriple(src, *it, "background");

  const json& color = requireList(src, root, "color", "[s, r, g, b]");
  std::vector<double> s;
  for (size_t i = 0; i < color.size(); ++i) {
    const std::string key = "color[" + std::to_string(i) + "]";
    const json& p = color[i];
    if (!p.is_array() || p.size() != 4) fail(src, key, "expected a point [s, r, g, b], found " + describe(p));
    TfColorPoint cp;
    cp.s = number(src, p[0], key, "a scalar value s");
    for (int c = 0; c < 3; ++c) cp.rgb[c] = unitNumber(src, p[c + 1], key, "a colour component");
    tf.color.push_back(cp);
    s.push_back(cp.s);
  }
  checkPointOrder(src, "color", s, tf.relative);

  const json& opacity = requireList(src, root, "opacity", "[s, alpha]");
  s.clear();
  for (size_t i = 0; i < opacity.size(); ++i) {
    const std::string key = "opacity[" + std::to_string(i) + "]";
    const json& p = opacity[i];
    if (!p.is_array() || p.size() != 2) fail(src, key, "expected a point [s, alpha], found " + describe(p));
    TfOpacityPoint op;
    op.s = number(src, p[0], key, "a scalar value s");
    op.alpha = unitNumber(src, p[1], key, "an opacity alpha");
    tf.opacity.push_back(op);
    s.push_back(op.s);
  }
  checkPointOrder(src, "opacity", s, tf.relative);
  return tf;
}

// ---------------------------------------------------------------------------------------------------
// ParaView's exported colour-map JSON: [{"Name", "ColorSpace", "RGBPoints": [x, r, g, b, ...],
// "Points": [x, alpha, midpoint, sharpness, ...], "NanColor", ...}, ...].

ColorSpace paraviewColorSpace(const Source& src, const json& entry, const std::string& prefix, bool& step) {
  step = false;
  auto it = entry.find("ColorSpace");
  if (it == entry.end()) return ColorSpace::Rgb;
  const std::string key = prefix + "ColorSpace";
  const char* const valid =
      "\"RGB\", \"HSV\", \"Lab\", \"CIELAB\", \"Lab/CIEDE2000\", \"Diverging\" or \"Step\"";
  if (!it->is_string()) fail(src, key, std::string("expected one of ") + valid + ", found " + describe(*it));
  const std::string cs = it->get<std::string>();
  if (cs == "RGB") return ColorSpace::Rgb;
  if (cs == "HSV") return ColorSpace::Hsv;
  // CIEDE2000 interpolation is approximated by plain CIELAB interpolation (documented).
  if (cs == "Lab" || cs == "CIELAB" || cs == "Lab/CIEDE2000") return ColorSpace::Lab;
  if (cs == "Diverging") return ColorSpace::Diverging;
  if (cs == "Step") {
    step = true;
    return ColorSpace::Rgb;
  }
  fail(src, key, std::string("expected one of ") + valid + ", found \"" + cs + "\"");
}

std::vector<double> flatNumbers(const Source& src, const json& v, const std::string& key, size_t tuple,
                                const std::string& shape) {
  if (!v.is_array()) fail(src, key, "expected a flat list " + shape + ", found " + describe(v));
  if (v.empty() || v.size() % tuple != 0)
    fail(src, key,
         "expected a flat list " + shape + " (a non-zero multiple of " + std::to_string(tuple) +
             " numbers), found " + std::to_string(v.size()) + " numbers");
  std::vector<double> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    out[i] = (i % tuple == 0) ? number(src, v[i], k, "a scalar value x") : number(src, v[i], k, "a value");
  }
  return out;
}

// Opacity between two ParaView nodes, following vtkPiecewiseFunction: the midpoint moves where the
// value is halfway, the sharpness bends the curve from linear (0) to a step (1).
double paraviewOpacityShape(double y1, double y2, double midpoint, double sharpness, double t) {
  t = t < midpoint ? 0.5 * t / midpoint : 0.5 + 0.5 * (t - midpoint) / (1.0 - midpoint);
  if (t < 0.5) {
    t = 0.5 * std::pow(t * 2.0, 1.0 + 10.0 * sharpness);
  } else if (t > 0.5) {
    t = 1.0 - 0.5 * std::pow((1.0 - t) * 2.0, 1.0 + 10.0 * sharpness);
  }
  const double tt = t * t, ttt = tt * t;
  const double h1 = 2 * ttt - 3 * tt + 1, h2 = -2 * ttt + 3 * tt, h3 = ttt - 2 * tt + t, h4 = ttt - tt;
  const double slope = (1.0 - sharpness) * (y2 - y1);
  const double y = h1 * y1 + h2 * y2 + (h3 + h4) * slope;
  return std::clamp(y, std::min(y1, y2), std::max(y1, y2));
}

std::vector<TfOpacityPoint> paraviewOpacity(const Source& src, const std::vector<double>& flat,
                                            const std::string& key) {
  struct Node {
    double x, y, midpoint, sharpness;
  };
  std::vector<Node> nodes;
  for (size_t i = 0; i < flat.size(); i += 4) {
    const std::string k = key + "[" + std::to_string(i + 1) + "]";
    if (flat[i + 1] < 0.0 || flat[i + 1] > 1.0)
      fail(src, k, "expected an opacity in [0, 1], found " + formatNumber(flat[i + 1]));
    for (size_t j = 2; j < 4; ++j) {
      if (flat[i + j] < 0.0 || flat[i + j] > 1.0)
        fail(src, key + "[" + std::to_string(i + j) + "]",
             std::string("expected a ") + (j == 2 ? "midpoint" : "sharpness") + " in [0, 1], found " +
                 formatNumber(flat[i + j]));
    }
    nodes.push_back({flat[i], flat[i + 1], flat[i + 2], flat[i + 3]});
  }
  // ParaView sorts the nodes itself, so an unsorted hand-edited file is valid there and here.
  std::stable_sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) { return a.x < b.x; });

  std::vector<TfOpacityPoint> out{{nodes[0].x, nodes[0].y}};
  for (size_t i = 0; i + 1 < nodes.size(); ++i) {
    const Node& a = nodes[i];
    const Node& b = nodes[i + 1];
    // The midpoint and sharpness stored with a node shape the segment to its right.
    const double mid = std::clamp(a.midpoint, 1e-5, 1.0 - 1e-5);
    const double width = b.x - a.x;
    if (width > 0.0 && a.sharpness > 0.99) {  // a step at the midpoint
      out.push_back({a.x + mid * width, a.y});
      out.push_back({a.x + mid * width, b.y});
    } else if (width > 0.0 && a.sharpness < 0.01 && mid != 0.5) {  // two linear pieces meeting halfway
      out.push_back({a.x + mid * width, 0.5 * (a.y + b.y)});
    } else if (width > 0.0 && a.sharpness >= 0.01) {
      const auto shape = [&](double t) { return paraviewOpacityShape(a.y, b.y, mid, a.sharpness, t); };
      // The last piece ends at t = 1 exactly; b itself is appended below.
      sampleSegment(shape, 0.0, a.y, 1.0, b.y, 0, [&](double t, double y) {
        if (t < 1.0) out.push_back({a.x + t * width, y});
      });
    }
    out.push_back({b.x, b.y});
  }
  return out;
}

TransferFunction parseParaViewEntry(const json& entry, const std::string& prefix, const Source& src) {
  TransferFunction tf;
  tf.name = fileStem(src.file);
  if (auto it = entry.find("Name"); it != entry.end()) {
    if (!it->is_string()) fail(src, prefix + "Name", "expected a string, found " + describe(*it));
    tf.name = it->get<std::string>();
  }
  if (auto it = entry.find("UseLogScale"); it != entry.end() && it->is_boolean() && it->get<bool>())
    fail(src, prefix + "UseLogScale",
         "log-scale colour maps are not supported; expected false or absent, found true (re-export the map "
         "with a linear scale)");
  auto rgb_it = entry.find("RGBPoints");
  if (rgb_it == entry.end()) {
    fail(src, prefix + "RGBPoints",
         entry.contains("IndexedColors")
             ? "categorical ParaView maps (IndexedColors) are not supported; expected RGBPoints"
             : "missing required key; expected a flat list [x, r, g, b, ...]");
  }
  bool step = false;
  const ColorSpace space = paraviewColorSpace(src, entry, prefix, step);
  bool hsv_wrap = false;
  if (auto it = entry.find("HSVWrap"); it != entry.end())
    hsv_wrap = it->is_boolean() ? it->get<bool>() : (it->is_number() && it->get<double>() != 0.0);

  const std::string rgb_key = prefix + "RGBPoints";
  const std::vector<double> flat = flatNumbers(src, *rgb_it, rgb_key, 4, "[x, r, g, b, ...]");
  std::vector<TfColorPoint> nodes;
  for (size_t i = 0; i < flat.size(); i += 4) {
    TfColorPoint p{flat[i], {}};
    for (int c = 0; c < 3; ++c) {
      const double v = flat[i + 1 + c];
      if (v < 0.0 || v > 1.0)
        fail(src, rgb_key + "[" + std::to_string(i + 1 + c) + "]",
             "expected a colour component in [0, 1], found " + formatNumber(v));
      p.rgb[c] = v;
    }
    nodes.push_back(p);
  }
  std::stable_sort(nodes.begin(), nodes.end(),
                   [](const TfColorPoint& a, const TfColorPoint& b) { return a.s < b.s; });

  tf.color.push_back(nodes[0]);
  for (size_t i = 0; i + 1 < nodes.size(); ++i) {
    const TfColorPoint& a = nodes[i];
    const TfColorPoint& b = nodes[i + 1];
    if (step) {
      // ParaView's Step space gives the whole interval (a, b) the colour of b: a jump at a.
      tf.color.push_back({a.s, b.rgb});
      tf.color.push_back({b.s, b.rgb});
      continue;
    }
    if (space != ColorSpace::Rgb && b.s > a.s) {
      const auto path = [&](double t) { return interpolateColor(space, a.rgb, b.rgb, t, hsv_wrap); };
      sampleSegment(path, 0.0, a.rgb, 1.0, b.rgb, 0, [&](double t, const glm::dvec3& c) {
        if (t < 1.0) tf.color.push_back({a.s + t * (b.s - a.s), c});
      });
    }
    tf.color.push_back(b);
  }

  const double x_min = nodes.front().s, x_max = nodes.back().s;
  if (auto it = entry.find("Points"); it != entry.end()) {
    tf.opacity = paraviewOpacity(
        src, flatNumbers(src, *it, prefix + "Points", 4, "[x, opacity, midpoint, sharpness, ...]"),
        prefix + "Points");
  } else if (x_max > x_min) {
    tf.opacity = {{x_min, 0.0}, {x_max, kDefaultRampAlpha}};
  } else {
    tf.opacity = {{x_min, kDefaultRampAlpha}};
  }
  if (auto it = entry.find("NanColor"); it != entry.end()) {
    // Validated so that a broken file is reported, but unused: readers reject NaN scalars.
    rgbTriple(src, *it, prefix + "NanColor");
  }

  // ParaView presets span exactly [0, 1] and are rescaled to the data; exported session maps carry
  // data values. Both lists must lie in [0, 1] for the map to be taken as relative.
  bool in_unit = x_min == 0.0 && x_max == 1.0;
  for (const auto& p : tf.opacity) in_unit = in_unit && p.s >= 0.0 && p.s <= 1.0;
  tf.relative = in_unit;
  return tf;
}

// The entry's "Name" if it is a string (a wrongly typed one is reported when the entry is parsed).
std::string entryName(const json& entry) {
  auto it = entry.find("Name");
  return it != entry.end() && it->is_string() ? it->get<std::string>() : std::string();
}

TransferFunction parseParaView(const json& root, const Source& src, const std::string& wanted) {
  if (root.is_object()) {
    if (!wanted.empty() && entryName(root) != wanted)
      fail(src, "Name",
           "no colour map named \"" + wanted + "\"; the file holds one named \"" + entryName(root) + "\"");
    return parseParaViewEntry(root, "", src);
  }
  if (root.empty())
    fail(src, "", "expected at least one colour map in the ParaView array, found an empty array");
  std::string names;
  for (size_t i = 0; i < root.size(); ++i) {
    const json& e = root[i];
    if (!e.is_object())
      fail(src, "[" + std::to_string(i) + "]", "expected a ParaView colour-map object, found " + describe(e));
    const std::string name = entryName(e);
    if (wanted.empty() || name == wanted) return parseParaViewEntry(e, "[" + std::to_string(i) + "].", src);
    names += (names.empty() ? "\"" : ", \"") + name + "\"";
  }
  fail(src, "", "no colour map named \"" + wanted + "\"; the file holds " + names);
}

bool looksLikeParaView(const json& root) {
  if (root.is_array()) return true;
  return root.is_object() && (root.contains("RGBPoints") || root.contains("IndexedColors"));
}

TransferFunction parseText(const std::string& text, const std::string& file, const std::string& wanted) {
  const Source src{file};
  const json root = parseJson(text, file);
  if (looksLikeParaView(root)) return parseParaView(root, src, wanted);
  if (!wanted.empty())
    fail(src, "", "a colour-map name (\"#" + wanted + "\") can only select from a ParaView colour-map file");
  return parseOwn(root, src);
}

// ---------------------------------------------------------------------------------------------------
// Presets.

// Moreland's cool-to-warm endpoints, sampled along the diverging (Msh) path.
std::vector<TfColorPoint> coolToWarm() {
  const glm::dvec3 cool(0.230, 0.299, 0.754), warm(0.706, 0.016, 0.150);
  const auto path = [&](double t) { return interpolateColor(ColorSpace::Diverging, cool, warm, t); };
  std::vector<TfColorPoint> pts{{0.0, cool}};
  sampleSegment(path, 0.0, cool, 1.0, warm, 0, [&](double t, const glm::dvec3& c) { pts.push_back({t, c}); });
  return pts;
}

}  // namespace

void TransferFunction::resolveRange(double smin, double smax) {
  TESSERA_CHECK(std::isfinite(smin) && std::isfinite(smax));
  TESSERA_CHECK_LE(smin, smax);
  if (!relative) return;
  // A constant field would collapse every point onto one value, where interpolation noise of 1 ulp
  // flips between the first and the last point: centre the field in a unit range instead.
  if (smin == smax) {
    smin -= 0.5;
    smax += 0.5;
  }
  // std::lerp is exact at both ends and monotonic, so sorted points stay sorted and s = 1 lands on smax.
  for (auto& p : color) p.s = std::lerp(smin, smax, p.s);
  for (auto& p : opacity) p.s = std::lerp(smin, smax, p.s);
  relative = false;
}

glm::dvec3 TransferFunction::colorAt(double s) const {
  if (std::isnan(s)) return color.front().rgb;
  return evaluate(color, s, [](const TfColorPoint& p) { return p.rgb; });
}

double TransferFunction::alphaAt(double s) const {
  // A NaN scalar must not become visible: it would otherwise compare as "left of every point".
  if (std::isnan(s)) return 0.0;
  return evaluate(opacity, s, [](const TfOpacityPoint& p) { return p.alpha; });
}

std::vector<double> TransferFunction::opacityKnots() const {
  std::vector<double> knots;
  for (const auto& p : opacity) knots.push_back(p.s);
  std::sort(knots.begin(), knots.end());
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());
  return knots;
}

TransferFunction TransferFunction::fromJson(const std::string& text, const std::string& source_name) {
  // "maps.json#Cool to Warm" selects one entry of a ParaView file.
  const auto hash = source_name.rfind('#');
  if (hash == std::string::npos) return parseText(text, source_name, "");
  return parseText(text, source_name.substr(0, hash), source_name.substr(hash + 1));
}

TransferFunction TransferFunction::load(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  std::string path = name_or_path, wanted;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    const auto names = presetNames();
    if (std::find(names.begin(), names.end(), name_or_path) != names.end()) return preset(name_or_path);
    const auto hash = name_or_path.rfind('#');
    if (hash != std::string::npos && fs::exists(name_or_path.substr(0, hash), ec)) {
      path = name_or_path.substr(0, hash);
      wanted = name_or_path.substr(hash + 1);
    } else {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InputError(FileLoc{name_or_path, -1, -1, ""},
                       "no such transfer-function file, and not a preset name; presets: " + list);
    }
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(FileLoc{path, -1, -1, ""}, "cannot open the transfer-function file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(FileLoc{path, -1, -1, ""}, "read error");
  return parseText(text.str(), path, wanted);
}

std::vector<std::string> TransferFunction::presetNames() {
  return {"default", "grayscale", "pressure", "spike", "step"};
}

TransferFunction TransferFunction::preset(const std::string& name) {
  TransferFunction tf;
  tf.name = name;
  tf.relative = true;
  if (name == "default") {
    tf.color = coolToWarm();
    tf.opacity = {{0.0, 0.0}, {1.0, 0.6}};
  } else if (name == "grayscale") {
    tf.color = {{0.0, {0.0, 0.0, 0.0}}, {1.0, {1.0, 1.0, 1.0}}};
    tf.opacity = {{0.0, 0.0}, {1.0, 0.6}};
  } else if (name == "pressure") {
    // Nothing below the middle, a faint rise, then strongly opaque at the top: high-pressure regions
    // (stagnation on obstacle faces) stand out against a mostly clear volume.
    tf.color = {{0.0, {0.05, 0.05, 0.35}},
                {0.5, {0.20, 0.45, 0.85}},
                {0.7, {0.95, 0.85, 0.30}},
                {0.85, {0.95, 0.45, 0.10}},
                {1.0, {0.75, 0.05, 0.05}}};
    tf.opacity = {{0.0, 0.0}, {0.5, 0.0}, {0.75, 0.15}, {1.0, 0.9}};
  } else if (name == "spike") {
    // A narrow peak (5% of the range each side) at the middle: the stiff case for per-cell opacity.
    tf.color = coolToWarm();
    tf.opacity = {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}};
  } else if (name == "step") {
    // Two points at s = 0.5 make a jump; at exactly 0.5 the value is the right-hand one.
    tf.color = coolToWarm();
    tf.opacity = {{0.0, 0.0}, {0.5, 0.0}, {0.5, 0.5}, {1.0, 0.5}};
  } else {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("unknown transfer-function preset '" + name + "'; valid presets: " + list);
  }
  return tf;
}

}  // namespace tessera
