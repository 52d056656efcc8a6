// Camera paths: the path file's reader and validation, and the interpolation between keyframes
// (docs/PRESENTATIONS.md).
//
// Positions (eye and centre) follow a cubic Hermite spline with Catmull-Rom tangents whose knots are
// the keyframe times (the Barry-Goldman tangent, the slope of the parabola through three keyframes).
// Knots at the times, not at centripetal or uniform parameters, so that the spline is C1 in time:
// velocity does not jump at a keyframe however the keyframes are spaced.
#include "common/model/camera_path.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"
#include "common/model/transfer_function.h"
// For the limits of L and R only, so that a path accepts exactly what --level and --repeat accept.
#include "common/scene/scene.h"

namespace tessera {

namespace {

using json = nlohmann::json;
constexpr double kPi = 3.14159265358979323846;
// Times closer than this (seconds) are the same time: frame times snap to keyframe times.
constexpr double kTimeEpsilon = 1e-9;

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}
std::string vecText(const glm::dvec3& v) {
  return "[" + number(v.x) + ", " + number(v.y) + ", " + number(v.z) + "]";
}
std::string keyframePath(size_t i) {
  return "keyframes[" + std::to_string(i) + "]";
}

// --- validation shared by the file reader and the constructor ---------------------------------------

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& message) {
  throw InputError(FileLoc{source, -1, -1, key}, message);
}

void checkLevel(double level, const std::string& source, const std::string& key) {
  if (!(level >= 1 && level <= kMaxLevel))
    fail(source, key,
         "the sub-pixel level must be an integer in [1, " + std::to_string(kMaxLevel) +
             "] (as --level), found " + number(level));
}
void checkRepetitions(double repeat, const std::string& source, const std::string& key) {
  if (!(repeat >= 1 && repeat <= kMaxRepetitions))
    fail(source, key,
         "the repetition count must be an integer in [1, " + std::to_string(kMaxRepetitions) +
             "] (as --repeat), found " + number(repeat));
}

// The camera basis as a quaternion: columns right, up, -forward (the camera looks down its -z).
glm::dquat orientationOf(const Camera& c) {
  const glm::dvec3 f = glm::normalize(c.center - c.eye);
  const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
  const glm::dvec3 u = glm::cross(r, f);
  return glm::normalize(glm::quat_cast(glm::dmat3(r, u, -f)));
}

// The smallest rotation taking unit vector a to unit vector b. Opposite vectors: half a turn about
// `axis` (a unit vector perpendicular to a).
glm::dquat rotationBetween(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& axis) {
  const double d = glm::dot(a, b);
  if (d < -1 + 1e-12) return glm::angleAxis(kPi, axis);
  return glm::normalize(glm::dquat(1 + d, glm::cross(a, b)));
}

// Unit vector a turned towards unit vector b by the fraction s of the shorter arc between them;
// opposite vectors turn about `axis`.
glm::dvec3 turnTowards(const glm::dvec3& a, const glm::dvec3& b, double s, const glm::dvec3& axis) {
  if (glm::dot(a, b) < -1 + 1e-12) return glm::angleAxis(s * kPi, axis) * a;
  return glm::slerp(glm::dquat(1, 0, 0, 0), rotationBetween(a, b, axis), s) * a;
}

// --- the spline -------------------------------------------------------------------------------------

// Cubic Hermite on [0, 1] with end values p0, p1 and end derivatives m0, m1 (per unit of s).
template <typename T>
T hermite(const T& p0, const T& m0, const T& p1, const T& m1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
}

// Catmull-Rom tangents (per second) at times t of values p. Interior: the Barry-Goldman tangent
// (h_r s_l + h_l s_r) / (h_l + h_r) of the secants s_l, s_r over intervals h_l, h_r. Ends of an open
// path: the natural end (no acceleration at the end). A loop's first and last values are the same
// keyframe, so its neighbours wrap around. `limit` adjusts a tangent given the secants beside it.
template <typename T, typename Limit>
std::vector<T> tangents(const std::vector<T>& p, const std::vector<double>& t, bool loop, Limit limit) {
  const size_t n = p.size();
  std::vector<T> m(n, T(0));
  if (n < 2) return m;
  auto secant = [&](size_t i) { return (p[i + 1] - p[i]) / (t[i + 1] - t[i]); };  // over [t_i, t_i+1]
  auto blend = [&](const T& sl, double hl, const T& sr, double hr) {
    return (hr * sl + hl * sr) / (hl + hr);
  };
  for (size_t i = 1; i + 1 < n; ++i)
    m[i] = limit(blend(secant(i - 1), t[i] - t[i - 1], secant(i), t[i + 1] - t[i]), secant(i - 1), secant(i));
  if (loop) {
    const T sl = secant(n - 2), sr = secant(0);
    m[0] = m[n - 1] = limit(blend(sl, t[n - 1] - t[n - 2], sr, t[1] - t[0]), sl, sr);
  } else if (n == 2) {
    m[0] = m[1] = secant(0);  // both natural ends: a straight line at constant speed
  } else {
    // Natural end: zero second derivative at t_0 gives m_0 = (3 s_0 - m_1) / 2.
    m[0] = limit((3.0 * secant(0) - m[1]) / 2.0, secant(0), secant(0));
    m[n - 1] = limit((3.0 * secant(n - 2) - m[n - 2]) / 2.0, secant(n - 2), secant(n - 2));
  }
  return m;
}

// Positions: a keyframe beside a segment without motion (a hold, the same point twice) gets a zero
// tangent, so that the camera stands still over the hold instead of overshooting and coming back.
glm::dvec3 holdLimit(const glm::dvec3& m, const glm::dvec3& sl, const glm::dvec3& sr) {
  return sl == glm::dvec3(0) || sr == glm::dvec3(0) ? glm::dvec3(0) : m;
}
// Zoom: the Fritsch-Carlson limiter, so the field of view never overshoots the keyframes' values
// (zero at a local extremum, at most three times the smaller secant).
double monotoneLimit(double m, double sl, double sr) {
  if (!(sl * sr > 0) || !(m * sl > 0)) return 0;
  const double cap = 3 * std::min(std::abs(sl), std::abs(sr));
  return std::clamp(m, -cap, cap);
}

double zoomOf(const Camera& c) {
  return c.orthographic ? std::log(c.ortho_height) : std::log(std::tan(c.fovy_deg * kPi / 360));
}

// --- reading the file -------------------------------------------------------------------------------

using KeyList = std::vector<std::string_view>;
const KeyList kTopKeys = {"fps", "loop", "orientation", "orthographic", "near", "keyframes", "comment"};
const KeyList kKeyframeKeys = {"t",     "eye", "center", "up",     "fovy",   "height",
                               "field", "tf",  "level",  "repeat", "comment"};
// Names a user may reach for first, and the key they mean.
const std::pair<std::string_view, std::string_view> kSynonyms[] = {
    {"time", "t"},
    {"position", "eye"},
    {"target", "center"},
    {"look_at", "center"},
    {"lookat", "center"},
    {"centre", "center"},
    {"fov", "fovy"},
    {"ortho_height", "height"},
    {"transfer_function", "tf"},
    {"repetitions", "repeat"},
    {"repeats", "repeat"},
    {"L", "level"},
    {"R", "repeat"},
    {"frame_rate", "fps"},
    {"looping", "loop"},
};

std::string joinKeys(const KeyList& keys) {
  std::string s;
  for (size_t i = 0; i < keys.size(); ++i) s += (i ? ", " : "") + std::string(keys[i]);
  return s;
}

// The valid name closest to a misspelled one, if it is close enough to be a plausible typo.
template <typename Names>
std::string closest(std::string_view name, const Names& valid) {
  return closestName(name, std::vector<std::string_view>(valid.begin(), valid.end()));
}

// A hint for an unknown key, ending in its separator: the level it belongs to, a synonym, or a close
// spelling.
std::string hintFor(std::string_view key, const KeyList& valid, bool in_keyframe) {
  const KeyList& other = in_keyframe ? kTopKeys : kKeyframeKeys;
  if (key != "comment" && std::find(other.begin(), other.end(), key) != other.end())
    return in_keyframe ? "it belongs at the top level of the path; " : "it belongs in each keyframe; ";
  for (const auto& [alias, meant] : kSynonyms)
    if (key == alias) return "did you mean \"" + std::string(meant) + "\"? ";
  const std::string best = closest(key, valid);
  return best.empty() ? "" : "did you mean \"" + best + "\"? ";
}

std::string describe(const json& v) {
  return describeJson(v);
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  const std::string& source() const { return source_; }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    tessera::fail(source_, key, message);
  }

  double number(const json& v, const std::string& key, const std::string& what) const {
    if (!v.is_number()) fail(key, "expected a number (" + what + "), found " + describe(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(key, "expected a finite number (" + what + ")");
    return d;
  }
  // An integer as a double (exact up to 2^53; larger values are out of every range checked here).
  double integer(const json& v, const std::string& key, const std::string& what) const {
    if (v.is_number_integer()) return double(v.get<int64_t>());
    if (v.is_number_unsigned()) return double(v.get<uint64_t>());
    // 2.0 is an integer written by a float-minded tool; 2.5 is not.
    if (v.is_number_float()) {
      const double d = v.get<double>();
      if (std::isfinite(d) && d == std::floor(d)) return d;
    }
    fail(key, "expected an integer (" + what + "), found " + describe(v));
  }
  bool boolean(const json& v, const std::string& key) const {
    if (!v.is_boolean()) fail(key, "expected true or false, found " + describe(v));
    return v.get<bool>();
  }
  std::string string(const json& v, const std::string& key, const std::string& what) const {
    if (!v.is_string()) fail(key, "expected a string (" + what + "), found " + describe(v));
    std::string s = v.get<std::string>();
    if (s.empty()) fail(key, "expected a non-empty string (" + what + ")");
    return s;
  }
  glm::dvec3 vec3(const json& v, const std::string& key, const std::string& what) const {
    if (!v.is_array() || v.size() != 3)
      fail(key, "expected an array of 3 numbers (" + what + "), found " + describe(v));
    glm::dvec3 r;
    for (int i = 0; i < 3; ++i) r[i] = number(v[size_t(i)], key + "[" + std::to_string(i) + "]", what);
    return r;
  }

  // Every unknown key of the document in one message (a misspelled key usually explains the errors
  // that would follow), each with a hint and the valid keys of its object.
  void reportUnknownKeys(const json& doc) const {
    struct Unknown {
      std::string path, hint, object;
      const KeyList* valid;
    };
    std::vector<Unknown> unknown;
    auto collect = [&](const json& object, const std::string& prefix, const KeyList& valid,
                       bool in_keyframe) {
      for (auto it = object.begin(); it != object.end(); ++it)
        if (std::find(valid.begin(), valid.end(), it.key()) == valid.end())
          unknown.push_back({prefix.empty() ? it.key() : prefix + "." + it.key(),
                             hintFor(it.key(), valid, in_keyframe),
                             prefix.empty() ? "at the top level" : "in " + prefix, &valid});
    };
    collect(doc, "", kTopKeys, false);
    if (doc.contains("keyframes") && doc["keyframes"].is_array())
      for (size_t i = 0; i < doc["keyframes"].size(); ++i)
        if (doc["keyframes"][i].is_object())
          collect(doc["keyframes"][i], keyframePath(i), kKeyframeKeys, true);
    if (unknown.empty()) return;
    std::string message =
        unknown.size() == 1 ? "unknown key " : std::to_string(unknown.size()) + " unknown keys: ";
    for (size_t i = 0; i < unknown.size(); ++i) {
      const Unknown& u = unknown[i];
      message += (i ? "; \"" : "\"") + u.path + "\" (" + u.hint + "valid keys " + u.object + ": " +
                 joinKeys(*u.valid) + ")";
    }
    fail(unknown.front().path, message);
  }

 private:
  std::string source_;
};

// A TF as the path names it: a preset name, or a file relative to the path file's folder. A file of
// that name wins over a preset, as for --tf.
std::string resolveTf(const std::string& name, const std::string& base_dir, const Reader& r,
                      const std::string& key) {
  namespace fs = std::filesystem;
  if (fs::path(name).is_absolute()) return name;
  const fs::path candidate = base_dir.empty() ? fs::path(name) : fs::path(base_dir) / name;
  std::error_code ec;
  // "file.json#name" picks one transfer function of a ParaView file of several.
  const auto hash = name.rfind('#');
  const bool exists =
      fs::exists(candidate, ec) ||
      (hash != std::string::npos && fs::exists(base_dir.empty() ? fs::path(name.substr(0, hash))
                                                                : fs::path(base_dir) / name.substr(0, hash),
                                               ec));
  if (exists) return candidate.string();
  const std::vector<std::string> presets = TransferFunction::presetNames();
  if (std::find(presets.begin(), presets.end(), name) != presets.end()) return name;
  std::string list;
  for (const std::string& p : presets) list += (list.empty() ? "" : ", ") + p;
  const std::string best = closest(name, presets);
  r.fail(key, "no transfer-function file " + candidate.string() +
                  (base_dir.empty() ? "" : " (relative paths are taken from the path file's folder)") +
                  ", and not a preset name" + (best.empty() ? "" : " (did you mean \"" + best + "\"?)") +
                  "; presets: " + list);
}

}  // namespace

// --- construction and validation --------------------------------------------------------------------

CameraPath::CameraPath(std::vector<CameraKeyframe> keyframes, const CameraPathOptions& options,
                       const std::string& source)
    : keyframes_(std::move(keyframes)), options_(options) {
  const size_t n = keyframes_.size();
  if (n == 0) fail(source, "keyframes", "expected at least one keyframe");
  if (!(options_.fps > 0 && options_.fps <= kMaxPathFps))
    fail(source, "fps",
         "the frame rate must be in (0, " + number(kMaxPathFps) + "] frames per second, found " +
             number(options_.fps));
  if (options_.loop && n < 2)
    fail(source, "loop", "a looping path needs at least two keyframes: the last one closes the loop");

  const Camera& first = keyframes_.front().camera;
  for (size_t i = 0; i < n; ++i) {
    const CameraKeyframe& k = keyframes_[i];
    const Camera& c = k.camera;
    const std::string at = keyframePath(i);
    if (!std::isfinite(k.t)) fail(source, at + ".t", "the time must be a finite number of seconds");
    if (i == 0 && k.t < 0)
      fail(source, at + ".t", "the first keyframe's time must be >= 0, found " + number(k.t));
    if (i > 0 && !(k.t > keyframes_[i - 1].t))
      fail(source, at + ".t",
           "keyframe times must increase strictly: " + keyframePath(i - 1) + ".t is " +
               number(keyframes_[i - 1].t) + ", this one " + number(k.t));
    for (const auto& [v, name] : {std::pair{c.eye, "eye"}, {c.center, "center"}, {c.up, "up"}})
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        fail(source, at + "." + name, "values must be finite");
    const glm::dvec3 view = c.center - c.eye;
    if (!(glm::length(view) > 0))
      fail(source, at + ".center", "eye and center must differ, both are " + vecText(c.eye));
    // Not parallel within a millionth of a radian: the basis built from a nearly parallel up is noise.
    if (!(glm::length(glm::cross(glm::normalize(view), c.up)) > 1e-6 * glm::length(c.up)))
      fail(source, at + ".up",
           "up " + vecText(c.up) + " must not be zero or parallel to the view direction " +
               vecText(glm::normalize(view)) + " (a keyframe without \"up\" keeps the previous keyframe's)");
    if (c.orthographic != first.orthographic)
      fail(source, at,
           "every keyframe of a path must be orthographic, or none (keyframes[0] is " +
               std::string(first.orthographic ? "" : "not ") + "orthographic)");
    if (c.near_dist != first.near_dist || !(c.near_dist >= 0) || !std::isfinite(c.near_dist))
      fail(source, at, "every keyframe must have the same finite near distance >= 0 (\"near\" of the path)");
    if (c.orthographic && !(c.ortho_height > 0 && std::isfinite(c.ortho_height)))
      fail(source, at + ".height", "the orthographic height must be > 0, found " + number(c.ortho_height));
    if (!c.orthographic && !(c.fovy_deg > 0 && c.fovy_deg < 180))
      fail(source, at + ".fovy",
           "the field of view must be in (0, 180) degrees, found " + number(c.fovy_deg));
    if (k.scene.field && k.scene.field->empty())
      fail(source, at + ".field", "the field name must not be empty");
    if (k.scene.tf && k.scene.tf->empty())
      fail(source, at + ".tf", "the transfer function must not be empty");
    if (k.scene.level) checkLevel(*k.scene.level, source, at + ".level");
    if (k.scene.repetitions) checkRepetitions(*k.scene.repetitions, source, at + ".repeat");
  }

  if (options_.loop) {
    // The last keyframe is the first one again, so that the loop closes without a jump.
    const Camera& last = keyframes_.back().camera;
    const std::string at = keyframePath(n - 1);
    const double scale = 1 + std::max({glm::length(first.eye), glm::length(first.center)});
    auto near = [&](const glm::dvec3& a, const glm::dvec3& b) { return glm::length(a - b) <= 1e-9 * scale; };
    const glm::dquat qa = orientationOf(first), qb = orientationOf(last);
    const bool same = near(first.eye, last.eye) && near(first.center, last.center) &&
                      std::abs(std::abs(glm::dot(qa, qb)) - 1) <= 1e-12 &&
                      std::abs(zoomOf(first) - zoomOf(last)) <= 1e-9;
    if (!same)
      fail(source, at,
           "a looping path ends where it starts: the last keyframe's eye, center, up and " +
               std::string(first.orthographic ? "height" : "fovy") + " must be keyframes[0]'s (eye " +
               vecText(first.eye) + ", center " + vecText(first.center) + "), found eye " +
               vecText(last.eye) + ", center " + vecText(last.center));
    if (!keyframes_.back().scene.empty())
      fail(source, at,
           "the last keyframe of a loop is the first one again and cannot change the scene; set it in "
           "keyframes[0]");
  }

  nodes_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    Node& node = nodes_[i];
    const Camera& c = keyframes_[i].camera;
    node.orientation = orientationOf(c);
    // q and -q are the same rotation; keeping consecutive ones in one hemisphere makes every slerp
    // take the shorter arc (glm::slerp checks too; this makes the choice visible here).
    if (i > 0 && glm::dot(nodes_[i - 1].orientation, node.orientation) < 0)
      node.orientation = -node.orientation;
    node.up = glm::normalize(c.up);
    node.distance = glm::length(c.center - c.eye);
    node.zoom = zoomOf(c);
    // The step functions: each value as the last keyframe at or before this one set it.
    const SceneChanges& s = keyframes_[i].scene;
    node.scene = i > 0 ? nodes_[i - 1].scene : SceneChanges{};
    if (s.field) node.scene.field = s.field;
    if (s.tf) node.scene.tf = s.tf;
    if (s.level) node.scene.level = s.level;
    if (s.repetitions) node.scene.repetitions = s.repetitions;
    // L^2 R must fit the accumulator's sums; with L and R set by different keyframes the pair in
    // effect from here on is what counts.
    if (node.scene.level && node.scene.repetitions) {
      const uint64_t l = uint64_t(*node.scene.level), samples = l * l * uint64_t(*node.scene.repetitions);
      if (samples > kMaxSamplesPerPixel)
        fail(source, keyframePath(i) + (s.repetitions ? ".repeat" : ".level"),
             "level " + std::to_string(l) + " with repeat " + std::to_string(*node.scene.repetitions) +
                 " averages " + std::to_string(samples) + " samples per pixel; at most " +
                 std::to_string(kMaxSamplesPerPixel) + " are supported");
    }
  }

  std::vector<double> t(n), zoom(n);
  std::vector<glm::dvec3> eye(n), center(n);
  for (size_t i = 0; i < n; ++i) {
    t[i] = keyframes_[i].t;
    zoom[i] = nodes_[i].zoom;
    eye[i] = keyframes_[i].camera.eye;
    center[i] = keyframes_[i].camera.center;
  }
  const std::vector<glm::dvec3> eye_m = tangents(eye, t, options_.loop, holdLimit);
  const std::vector<glm::dvec3> center_m = tangents(center, t, options_.loop, holdLimit);
  const std::vector<double> zoom_m = tangents(zoom, t, options_.loop, monotoneLimit);
  for (size_t i = 0; i < n; ++i) {
    nodes_[i].eye_tangent = eye_m[i];
    nodes_[i].center_tangent = center_m[i];
    nodes_[i].zoom_tangent = zoom_m[i];
  }
}

CameraPath CameraPath::load(const std::string& path) {
  const std::string text = readTextFile(path, "camera path");
  return fromJson(text, path, std::filesystem::path(path).parent_path().string());
}

CameraPath CameraPath::fromJson(std::string_view text, const std::string& source,
                                const std::string& base_dir) {
  const Reader r(source);
  const json doc = parseJsonTextStrict(text, source);
  if (!doc.is_object())
    r.fail("", "expected a JSON object with \"keyframes\" at the top level, found " + describe(doc));
  r.reportUnknownKeys(doc);

  CameraPathOptions options;
  bool orthographic = false;
  double near_dist = 0;
  if (doc.contains("fps")) options.fps = r.number(doc["fps"], "fps", "frames per second");
  if (doc.contains("loop")) options.loop = r.boolean(doc["loop"], "loop");
  if (doc.contains("orientation")) {
    const std::string o = r.string(doc["orientation"], "orientation", "how the view turns");
    if (o == "look_at")
      options.orientation = PathOrientation::LookAt;
    else if (o == "slerp")
      options.orientation = PathOrientation::Slerp;
    else
      r.fail("orientation", "must be \"look_at\" or \"slerp\", found \"" + o + "\"");
  }
  if (doc.contains("orthographic")) orthographic = r.boolean(doc["orthographic"], "orthographic");
  if (doc.contains("near")) {
    near_dist = r.number(doc["near"], "near", "near-plane distance");
    if (!(near_dist >= 0)) r.fail("near", "the near distance must be >= 0, found " + number(near_dist));
  }
  if (doc.contains("comment")) r.string(doc["comment"], "comment", "a note");

  if (!doc.contains("keyframes"))
    r.fail("keyframes", "missing required key \"keyframes\": an array of {\"t\", \"eye\", \"center\", ...}");
  const json& list = doc["keyframes"];
  if (!list.is_array()) r.fail("keyframes", "expected an array of keyframes, found " + describe(list));

  std::vector<CameraKeyframe> keyframes;
  Camera previous;  // up and fovy carry over from the previous keyframe when not given
  previous.orthographic = orthographic;
  previous.near_dist = near_dist;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = keyframePath(i);
    const json& k = list[i];
    if (!k.is_object())
      r.fail(at, "expected a keyframe object {\"t\", \"eye\", \"center\", ...}, found " + describe(k));
    auto required = [&](const char* key) -> const json& {
      if (!k.contains(key)) r.fail(at, std::string("missing required key \"") + key + "\"");
      return k[key];
    };
    CameraKeyframe kf;
    kf.t = r.number(required("t"), at + ".t", "seconds");
    Camera& c = kf.camera;
    c = previous;
    c.eye = r.vec3(required("eye"), at + ".eye", "the eye position");
    c.center = r.vec3(required("center"), at + ".center", "the point looked at");
    if (k.contains("up")) c.up = r.vec3(k["up"], at + ".up", "the up direction");
    if (k.contains("fovy")) {
      if (orthographic)
        r.fail(at + ".fovy",
               "the path is orthographic (\"orthographic\": true): give \"height\", not \"fovy\"");
      c.fovy_deg = r.number(k["fovy"], at + ".fovy", "vertical field of view in degrees");
    }
    if (k.contains("height")) {
      if (!orthographic)
        r.fail(at + ".height",
               "\"height\" is the canvas height of an orthographic path (\"orthographic\": true at the top "
               "level); a perspective keyframe gives \"fovy\"");
      c.ortho_height = r.number(k["height"], at + ".height", "object-space canvas height");
    } else if (orthographic && i == 0) {
      r.fail(at,
             "missing required key \"height\": the first keyframe of an orthographic path sets the canvas "
             "height");
    }
    SceneChanges& s = kf.scene;
    if (k.contains("field")) s.field = r.string(k["field"], at + ".field", "a field name");
    if (k.contains("tf"))
      s.tf = resolveTf(r.string(k["tf"], at + ".tf", "a preset name or a file"), base_dir, r, at + ".tf");
    if (k.contains("level")) {
      const double v = r.integer(k["level"], at + ".level", "the sub-pixel level L");
      checkLevel(v, source, at + ".level");
      s.level = int(v);
    }
    if (k.contains("repeat")) {
      const double v = r.integer(k["repeat"], at + ".repeat", "the repetition count R");
      checkRepetitions(v, source, at + ".repeat");
      s.repetitions = int(v);
    }
    if (k.contains("comment")) r.string(k["comment"], at + ".comment", "a note");
    previous = c;
    keyframes.push_back(std::move(kf));
  }

  CameraPath path(std::move(keyframes), options, source);
  // Load every TF once now, so that a bad one stops the run before the first frame, not minutes in.
  for (size_t i = 0; i < path.keyframes_.size(); ++i) {
    const auto& tf = path.keyframes_[i].scene.tf;
    if (!tf) continue;
    try {
      (void)TransferFunction::load(*tf);
    } catch (const InputError& e) {
      r.fail(keyframePath(i) + ".tf",
             "transfer function \"" + list[i]["tf"].get<std::string>() + "\": " + e.what());
    }
  }
  return path;
}

// --- evaluation -------------------------------------------------------------------------------------

double CameraPath::lapTime(double t) const {
  if (!options_.loop) return std::clamp(t, startTime(), endTime());
  double lap = std::fmod(t - startTime(), duration());
  if (lap < 0) lap += duration();
  return startTime() + lap;
}

Camera CameraPath::cameraAt(double t) const {
  TESSERA_CHECK(std::isfinite(t));
  const double tau = lapTime(t);
  // The segment [t_i, t_i+1) holding tau.
  const auto next = std::upper_bound(keyframes_.begin(), keyframes_.end(), tau,
                                     [](double v, const CameraKeyframe& k) { return v < k.t; });
  const size_t i = size_t(next - keyframes_.begin()) - 1;
  if (keyframes_[i].t == tau || i + 1 == keyframes_.size()) return keyframes_[i].camera;

  const Node &a = nodes_[i], &b = nodes_[i + 1];
  const Camera &ka = keyframes_[i].camera, &kb = keyframes_[i + 1].camera;
  const double dt = keyframes_[i + 1].t - keyframes_[i].t;
  const double s = (tau - keyframes_[i].t) / dt;

  Camera c = ka;
  c.eye = hermite(ka.eye, a.eye_tangent * dt, kb.eye, b.eye_tangent * dt, s);
  const glm::dvec3 center = hermite(ka.center, a.center_tangent * dt, kb.center, b.center_tangent * dt, s);
  const glm::dquat q = glm::slerp(a.orientation, b.orientation, s);
  const glm::dvec3 forward = q * glm::dvec3(0, 0, -1), up = q * glm::dvec3(0, 1, 0);
  // A spline centre on top of the eye gives no direction; the keyframes' distances, interpolated, do.
  const double fallback = (1 - s) * a.distance + s * b.distance;
  const glm::dvec3 view = center - c.eye;
  const double distance = glm::length(view);
  const bool aimable = distance > 1e-9 * fallback;
  if (options_.orientation == PathOrientation::LookAt && aimable) {
    // Look at the centre (the view direction follows the splines, C1) with an up hint that turns from
    // one keyframe's up to the next's by slerp along the shortest arc. A lookAt with a hint adds no
    // roll the keyframes do not have: with the same up everywhere the horizon stays level, which a
    // slerp of whole frames that also turn and pitch does not keep (it rolls by a degree or so). Where
    // the view comes close to the hint, the hint says little, so blend towards the slerped frame
    // turned by the smallest rotation onto the view.
    const glm::dvec3 w = view / distance;
    const glm::dvec3 hint_up = turnTowards(a.up, b.up, s, w);
    const glm::dvec3 hinted = hint_up - glm::dot(hint_up, w) * w;
    const double hint = glm::length(hinted);  // sine of the angle between view and hint
    glm::dvec3 u = hint > 0 ? hinted / hint : glm::dvec3(0);
    if (hint < 0.1) {
      const glm::dvec3 turned = rotationBetween(forward, w, up) * up;
      const glm::dvec3 blend = glm::mix(turned, u, glm::smoothstep(0.0, 0.1, hint));
      u = glm::length(blend) > 1e-6 ? glm::normalize(blend - glm::dot(blend, w) * w) : turned;
    }
    c.center = center;
    c.up = u;
  } else {
    c.center = c.eye + (aimable ? distance : fallback) * forward;
    c.up = up;
  }
  const double zoom = hermite(a.zoom, a.zoom_tangent * dt, b.zoom, b.zoom_tangent * dt, s);
  if (c.orthographic)
    c.ortho_height = std::exp(zoom);
  else
    c.fovy_deg = std::atan(std::exp(zoom)) * 360 / kPi;
  return c;
}

SceneChanges CameraPath::sceneAt(double t) const {
  TESSERA_CHECK(std::isfinite(t));
  const double tau = lapTime(t);
  const auto next = std::upper_bound(keyframes_.begin(), keyframes_.end(), tau,
                                     [](double v, const CameraKeyframe& k) { return v < k.t; });
  return nodes_[size_t(next - keyframes_.begin()) - 1].scene;
}

std::vector<double> CameraPath::frameTimes(double fps) const {
  if (!(fps > 0 && fps <= kMaxPathFps))
    throw InputError("the frame rate must be in (0, " + number(kMaxPathFps) + "] frames per second, found " +
                     number(fps));
  // Frame k at t0 + k / fps (not a running sum, which would drift); the last on or before the end.
  const double last = std::floor((duration() + kTimeEpsilon) * fps);
  if (last + 2 > double(kMaxPathFrames))
    throw InputError("the path's " + number(duration()) + " s at " + number(fps) +
                     " frames per second would be " + number(last + 1) + " frames; at most " +
                     std::to_string(kMaxPathFrames) + " are supported");
  std::vector<double> times;
  times.reserve(size_t(last) + 2);
  for (size_t k = 0; k <= size_t(last); ++k) {
    double t = startTime() + double(k) / fps;
    // A frame on a keyframe shows that keyframe exactly, camera and scene changes alike.
    const auto it = std::lower_bound(keyframes_.begin(), keyframes_.end(), t - kTimeEpsilon,
                                     [](const CameraKeyframe& kf, double v) { return kf.t < v; });
    if (it != keyframes_.end() && std::abs(it->t - t) <= kTimeEpsilon) t = it->t;
    times.push_back(t);
  }
  if (options_.loop) {
    if (times.back() >= endTime()) times.pop_back();
  } else if (times.back() != endTime()) {
    times.push_back(endTime());  // the final shot is the one the author composed
  }
  return times;
}

std::vector<std::string> CameraPath::fields() const {
  std::vector<std::string> out;
  for (const CameraKeyframe& k : keyframes_)
    if (k.scene.field && std::find(out.begin(), out.end(), *k.scene.field) == out.end())
      out.push_back(*k.scene.field);
  return out;
}

}  // namespace tessera
