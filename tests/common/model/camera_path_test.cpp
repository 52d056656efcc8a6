// Camera paths: exact keyframes, a smooth camera between them (C1 positions, shortest-arc slerp, unit
// orthogonal frames), step-function scene changes, frame times, and errors that name file and key.
#include "common/model/camera_path.h"

#include "support/catch.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "common/base/error.h"
#include "support/test_paths.h"

using namespace tessera;
using Catch::Matchers::Contains;

namespace {

constexpr double kPi = 3.14159265358979323846;

CameraPath fromText(const std::string& text) {
  return CameraPath::fromJson(text, "test.json");
}

// The orthonormal frame a View builds from a camera.
struct Frame {
  glm::dvec3 forward, right, up;
};
Frame frameOf(const Camera& c) {
  Frame f;
  f.forward = glm::normalize(c.center - c.eye);
  f.right = glm::normalize(glm::cross(f.forward, c.up));
  f.up = glm::cross(f.right, f.forward);
  return f;
}
double angleDeg(const glm::dvec3& a, const glm::dvec3& b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180 / kPi;
}

void requireError(const std::string& text, const std::string& key,
                  std::initializer_list<std::string> fragments) {
  INFO("path: " << text);
  try {
    fromText(text);
  } catch (const InputError& e) {
    INFO("message: " << e.what());
    CHECK(e.loc().file == "test.json");
    CHECK(e.loc().key == key);
    CHECK_THAT(e.what(), Contains("test.json"));
    if (!key.empty()) CHECK_THAT(e.what(), Contains("key '" + key + "'"));
    for (const std::string& f : fragments) CHECK_THAT(e.what(), Contains(f));
    return;
  }
  FAIL("the path was accepted");
}

// A flight with a corner, uneven times, a roll, a zoom and a stored up that is not orthogonal to the
// view direction.
const char* kFlight = R"({"keyframes": [
  {"t": 0,   "eye": [0, 0, 5],   "center": [0, 0, 0],   "up": [0, 1, 0],      "fovy": 30},
  {"t": 1.5, "eye": [4, 1, 4],   "center": [0, 0, 0],   "up": [0.2, 1, 0.3],  "fovy": 45},
  {"t": 2,   "eye": [5, 2, -1],  "center": [1, 0, 0],   "up": [0, 1, 0]},
  {"t": 4,   "eye": [0, 3, -5],  "center": [0, 0.5, 0], "up": [0.5, 1, 0],    "fovy": 20},
  {"t": 4.5, "eye": [-2, 0, -2], "center": [0, 0, 1],   "up": [0, 0.2, 1]}
]})";

std::string withOrientation(const std::string& text, const char* orientation) {
  return "{\"orientation\": \"" + std::string(orientation) + "\", " + text.substr(1);
}

// Scene changes with the given values set (field, tf, level, repetitions).
SceneChanges changes(std::optional<std::string> field, std::optional<std::string> tf,
                     std::optional<int> level, std::optional<int> repetitions) {
  SceneChanges s;
  s.field = std::move(field), s.tf = std::move(tf), s.level = level, s.repetitions = repetitions;
  return s;
}

// A temporary folder of this test's own.
std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::path(test::binaryPath("camera_path_test")) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}
void writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

}  // namespace

TEST_CASE("at a keyframe's time the camera is exactly that keyframe's camera") {
  for (const char* orientation : {"look_at", "slerp"}) {
    INFO(orientation);
    const CameraPath path = fromText(withOrientation(kFlight, orientation));
    REQUIRE(path.keyframes().size() == 5);
    for (const CameraKeyframe& k : path.keyframes()) {
      INFO("t = " << k.t);
      const Camera c = path.cameraAt(k.t);
      CHECK(c.eye == k.camera.eye);
      CHECK(c.center == k.camera.center);
      CHECK(c.up == k.camera.up);
      CHECK(c.fovy_deg == k.camera.fovy_deg);
    }
  }
  // Values given in the file are kept as given; fovy and up carry over when a keyframe omits them.
  const CameraPath path = fromText(kFlight);
  CHECK(path.keyframes()[1].camera.up == glm::dvec3(0.2, 1, 0.3));
  CHECK(path.keyframes()[2].camera.fovy_deg == 45);
  CHECK(path.keyframes()[4].camera.fovy_deg == 20);
  CHECK(path.cameraAt(4.5).up == glm::dvec3(0, 0.2, 1));
}

TEST_CASE("before the first keyframe and after the last the camera holds still") {
  const CameraPath path = fromText(kFlight);
  CHECK(path.cameraAt(-3).eye == path.keyframes().front().camera.eye);
  CHECK(path.cameraAt(100).eye == path.keyframes().back().camera.eye);
  CHECK(path.startTime() == 0);
  CHECK(path.endTime() == 4.5);
}

TEST_CASE("the camera changes by a small amount between close times, also across keyframes") {
  for (const char* orientation : {"look_at", "slerp"}) {
    INFO(orientation);
    const CameraPath path = fromText(withOrientation(kFlight, orientation));
    // Bounds from the keyframes: the spline's speed stays within a small multiple of the fastest
    // secant, and the view turns at a bounded rate. A jump of 1e-3 anywhere would exceed them by 10x.
    const double dt = 1e-4;
    const double max_speed = 4 * glm::length(glm::dvec3(5, 2, -1) - glm::dvec3(4, 1, 4)) / 0.5;
    const double max_turn_deg = 4 * 180 / 0.5;
    Camera before = path.cameraAt(0);
    Frame fb = frameOf(before);
    for (double t = dt; t <= 4.5; t += dt) {
      const Camera c = path.cameraAt(t);
      const Frame f = frameOf(c);
      INFO("t = " << t);
      REQUIRE(glm::length(c.eye - before.eye) <= max_speed * dt);
      REQUIRE(angleDeg(f.forward, fb.forward) <= max_turn_deg * dt);
      REQUIRE(angleDeg(f.up, fb.up) <= max_turn_deg * dt);
      REQUIRE(std::abs(c.fovy_deg - before.fovy_deg) <= 200 * dt);
      before = c, fb = f;
    }
    // Just before and after a keyframe whose stored up is not orthogonal to the view: the same frame.
    for (const CameraKeyframe& k : path.keyframes()) {
      const Frame at = frameOf(k.camera);
      for (double d : {-1e-9, 1e-9}) {
        const Frame near = frameOf(path.cameraAt(k.t + d));
        CHECK(glm::length(near.forward - at.forward) < 1e-6);
        CHECK(glm::length(near.up - at.up) < 1e-6);
      }
    }
  }
}

TEST_CASE("the spline's velocity is continuous across a keyframe") {
  // A right-angle corner at uneven times: interpolating linearly would turn the velocity by 90 degrees
  // and change its speed at t = 3.
  const CameraPath path = fromText(R"({"keyframes": [
    {"t": 0, "eye": [0, 0, 10], "center": [0, 0, 0]},
    {"t": 3, "eye": [6, 0, 10], "center": [1, 0, 0]},
    {"t": 4, "eye": [6, 5, 10], "center": [1, 2, 0]},
    {"t": 7, "eye": [0, 5, 12], "center": [0, 0, 0]}]})");
  const double h = 1e-6;
  for (double tk : {3.0, 4.0}) {
    INFO("keyframe at t = " << tk);
    for (bool eye : {true, false}) {
      auto p = [&](double t) { return eye ? path.cameraAt(t).eye : path.cameraAt(t).center; };
      const glm::dvec3 v_before = (p(tk) - p(tk - h)) / h, v_after = (p(tk + h) - p(tk)) / h;
      CHECK(glm::length(v_after - v_before) < 1e-3 * glm::length(v_after));
      CHECK(glm::length(v_after) > 0.5);
    }
    // With look_at the view direction follows the splines, so it turns smoothly too.
    auto f = [&](double t) { return frameOf(path.cameraAt(t)).forward; };
    const glm::dvec3 w_before = (f(tk) - f(tk - h)) / h, w_after = (f(tk + h) - f(tk)) / h;
    CHECK(glm::length(w_after - w_before) < 1e-3 * glm::length(w_after) + 1e-6);
  }
}

TEST_CASE("a uniformly accelerating move is followed exactly between interior keyframes, however spaced") {
  // eye(t) = (t^2, 2t, 1 - t^2 / 2) sampled at uneven times: the tangents at the knots' times are the
  // exact derivatives of a quadratic, so the cubic pieces are the quadratic itself (the end pieces,
  // with their natural ends, are not).
  const std::vector<double> times = {0, 0.5, 2, 2.3, 4, 6.5};
  auto exact = [](double t) { return glm::dvec3(t * t, 2 * t, 1 - t * t / 2); };
  std::string text = R"({"keyframes": [)";
  for (size_t k = 0; k < times.size(); ++k) {
    const glm::dvec3 e = exact(times[k]);
    text += std::string(k ? "," : "") + "{\"t\": " + std::to_string(times[k]) + ", \"eye\": [" +
            std::to_string(e.x) + ", " + std::to_string(e.y) + ", " + std::to_string(e.z) +
            "], \"center\": [0, 10, 0]}";
  }
  const CameraPath path = fromText(text + "]}");
  for (double t = 0.5; t <= 4; t += 0.05) {
    INFO("t = " << t);
    CHECK(glm::length(path.cameraAt(t).eye - exact(t)) < 1e-9);
  }
}

TEST_CASE("two keyframes move the eye along a straight line at constant speed") {
  const CameraPath path = fromText(R"({"keyframes": [
    {"t": 1, "eye": [0, 0, 4], "center": [0, 0, 0]}, {"t": 3, "eye": [8, 0, 4], "center": [0, 0, 0]}]})");
  CHECK(glm::length(path.cameraAt(1.5).eye - glm::dvec3(2, 0, 4)) < 1e-12);
  CHECK(glm::length(path.cameraAt(2.5).eye - glm::dvec3(6, 0, 4)) < 1e-12);
}

TEST_CASE("a keyframe repeated is a hold: the camera stands still, without overshooting") {
  const CameraPath path = fromText(R"({"keyframes": [
    {"t": 0, "eye": [0, 0, 4], "center": [0, 0, 0]},
    {"t": 2, "eye": [4, 0, 4], "center": [0, 0, 0]},
    {"t": 5, "eye": [4, 0, 4], "center": [0, 0, 0]},
    {"t": 6, "eye": [4, 4, 4], "center": [0, 1, 0]}]})");
  for (double t = 2; t <= 5; t += 0.125) {
    INFO("t = " << t);
    CHECK(path.cameraAt(t).eye == glm::dvec3(4, 0, 4));
    CHECK(glm::length(path.cameraAt(t).center) < 1e-15);
  }
  // The approach does not overshoot the hold's position along x.
  for (double t = 0; t <= 2; t += 0.01) CHECK(path.cameraAt(t).eye.x <= 4 + 1e-12);
}

TEST_CASE("interpolated frames are unit and orthogonal") {
  for (const char* orientation : {"look_at", "slerp"}) {
    INFO(orientation);
    const CameraPath path = fromText(withOrientation(kFlight, orientation));
    for (double t = 0.01; t < 4.5; t += 0.0173) {
      if (std::any_of(path.keyframes().begin(), path.keyframes().end(),
                      [&](const CameraKeyframe& k) { return k.t == t; }))
        continue;  // a keyframe's up is kept as given
      INFO("t = " << t);
      const Camera c = path.cameraAt(t);
      const glm::dvec3 forward = glm::normalize(c.center - c.eye);
      CHECK(std::abs(glm::length(c.up) - 1) < 1e-12);
      CHECK(std::abs(glm::dot(c.up, forward)) < 1e-12);
    }
  }
}

TEST_CASE("slerp takes the shorter arc") {
  SECTION("a roll of the stored up by 270 degrees turns by 90 the other way") {
    // Looking down -z, up turns from +y to +x: 90 degrees one way, 270 the other.
    const CameraPath path = fromText(R"({"keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 1, 0]},
      {"t": 1, "eye": [0, 0, 5], "center": [0, 0, 0], "up": [1, 0, 0]}]})");
    for (double t = 0; t <= 1; t += 0.05) {
      const glm::dvec3 up = path.cameraAt(t).up;
      CHECK(angleDeg(up, {0, 1, 0}) <= 90 * t + 1e-9);
      CHECK(angleDeg(up, {0, 1, 0}) >= 90 * t - 1e-9);
      CHECK(angleDeg(up, {1, 0, 0}) == Approx(90 * (1 - t)).margin(1e-9));
    }
  }
  SECTION("a turn in steps of 100 degrees turns 100 degrees per step, never the long way") {
    // Four keyframes 100 degrees apart about +y: the quaternions of 200 and 300 degrees lie in
    // opposite hemispheres, so an unguarded interpolation would turn 260 degrees between them.
    std::string text = R"({"orientation": "slerp", "keyframes": [)";
    for (int k = 0; k < 4; ++k) {
      const double a = k * 100 * kPi / 180;
      text += std::string(k ? "," : "") + "{\"t\": " + std::to_string(k) +
              ", \"eye\": [0, 0, 0], \"center\": [" + std::to_string(-std::sin(a)) + ", 0, " +
              std::to_string(-std::cos(a)) + "]}";
    }
    const CameraPath path = fromText(text + "]}");
    for (int k = 0; k < 3; ++k) {
      INFO("segment " << k);
      const glm::dvec3 f0 = frameOf(path.cameraAt(k)).forward, f1 = frameOf(path.cameraAt(k + 1)).forward;
      const Frame mid = frameOf(path.cameraAt(k + 0.5));
      CHECK(angleDeg(mid.forward, f0) == Approx(50).margin(1e-4));
      CHECK(angleDeg(mid.forward, f1) == Approx(50).margin(1e-4));
      CHECK(angleDeg(mid.up, {0, 1, 0}) < 1e-6);
    }
  }
}

TEST_CASE("look_at keeps a fixed centre in the middle of the canvas along an orbit; slerp does not") {
  // Four keyframes 90 degrees apart: the eye's spline is not a circle, so a slerped view direction
  // misses the centre by several degrees between keyframes.
  std::string keys;
  for (int k = 0; k <= 4; ++k) {
    const double a = k * kPi / 2;
    keys += std::string(k ? "," : "") + "{\"t\": " + std::to_string(k) + ", \"eye\": [" +
            std::to_string(6 * std::sin(a)) + ", 1, " + std::to_string(6 * std::cos(a)) +
            "], \"center\": [0, 1, 0]}";
  }
  const CameraPath look = fromText(R"({"loop": true, "keyframes": [)" + keys + "]}");
  const CameraPath slerp = fromText(R"({"loop": true, "orientation": "slerp", "keyframes": [)" + keys + "]}");
  double slerp_miss_deg = 0;
  for (double t = 0; t < 4; t += 0.01) {
    const Camera c = look.cameraAt(t);
    CHECK(glm::length(c.center - glm::dvec3(0, 1, 0)) < 1e-12);
    CHECK(glm::dot(c.up, glm::dvec3(0, 1, 0)) > 1 - 1e-12);  // a level orbit does not roll
    const Camera s = slerp.cameraAt(t);
    slerp_miss_deg = std::max(slerp_miss_deg, angleDeg(s.center - s.eye, glm::dvec3(0, 1, 0) - s.eye));
  }
  CHECK(slerp_miss_deg > 1);
}

TEST_CASE("look_at keeps the horizon level when every keyframe has the same up; slerping frames rolls") {
  // The camera turns and pitches between keyframes; none of them is rolled.
  const std::string keys = R"("keyframes": [
    {"t": 0, "eye": [2, 2.4, 6], "center": [2, 0.5, 0.5]},
    {"t": 4, "eye": [-2.2, 1.5, 3.2], "center": [1, 0.5, 0.5]},
    {"t": 8, "eye": [-0.6, 0.55, 0.6], "center": [1.5, 0.5, 0.5]},
    {"t": 11, "eye": [4, 3, -2], "center": [1.6, -1, 0.5]}]})";
  const CameraPath look = fromText("{" + keys), slerp = fromText(R"({"orientation": "slerp", )" + keys);
  double slerp_roll_deg = 0;
  for (double t = 0; t <= 11; t += 0.01) {
    INFO("t = " << t);
    CHECK(std::abs(frameOf(look.cameraAt(t)).right.y) < 1e-12);
    slerp_roll_deg =
        std::max(slerp_roll_deg, std::asin(std::abs(frameOf(slerp.cameraAt(t)).right.y)) * 180 / kPi);
  }
  CHECK(slerp_roll_deg > 0.5);
}

TEST_CASE("a loop closes smoothly: the velocity at the end is the velocity at the start") {
  const CameraPath path = fromText(R"({"loop": true, "keyframes": [
    {"t": 0, "eye": [6, 0, 0], "center": [0, 0, 0]},
    {"t": 1, "eye": [0, 0, 6], "center": [0, 0, 0]},
    {"t": 3, "eye": [-6, 1, 0], "center": [0, 0, 0]},
    {"t": 4, "eye": [6, 0, 0], "center": [0, 0, 0]}]})");
  const double h = 1e-6;
  const glm::dvec3 v_end = (path.cameraAt(4).eye - path.cameraAt(4 - h).eye) / h;
  const glm::dvec3 v_start = (path.cameraAt(h).eye - path.cameraAt(0).eye) / h;
  CHECK(glm::length(v_end - v_start) < 1e-3 * glm::length(v_start));
  // Periodic: lap 3 is lap 1.
  CHECK(glm::length(path.cameraAt(8.7).eye - path.cameraAt(0.7).eye) < 1e-9);
}

TEST_CASE("the field of view zooms smoothly and never overshoots the keyframes' values") {
  const CameraPath path = fromText(R"({"keyframes": [
    {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "fovy": 30},
    {"t": 1, "eye": [0, 0, 4], "center": [0, 0, 0], "fovy": 60},
    {"t": 1.2, "eye": [0, 0, 3], "center": [0, 0, 0], "fovy": 61},
    {"t": 3, "eye": [0, 0, 2], "center": [0, 0, 0], "fovy": 20},
    {"t": 4, "eye": [0, 0, 1], "center": [0, 0, 0]}]})");
  double previous = 30;
  for (double t = 0; t <= 4; t += 0.01) {
    const double f = path.cameraAt(t).fovy_deg;
    INFO("t = " << t << " fovy " << f);
    CHECK(f >= 20 - 1e-9);
    CHECK(f <= 61 + 1e-9);
    if (t < 1.2) CHECK(f >= previous - 1e-9);        // rising to 61 without a dip
    if (t > 3) CHECK(f == Approx(20).margin(1e-9));  // a constant field of view stays constant
    previous = f;
  }
}

TEST_CASE("an orthographic path interpolates the canvas height between the keyframes'") {
  const CameraPath path = fromText(R"({"orthographic": true, "near": 0.5, "keyframes": [
    {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "height": 2},
    {"t": 2, "eye": [5, 0, 0], "center": [0, 0, 0], "height": 8}]})");
  for (double t = 0; t <= 2; t += 0.1) {
    const Camera c = path.cameraAt(t);
    CHECK(c.orthographic);
    CHECK(c.near_dist == 0.5);
    CHECK(c.ortho_height >= 2 - 1e-12);
    CHECK(c.ortho_height <= 8 + 1e-12);
  }
  CHECK(path.cameraAt(1).ortho_height == Approx(4));  // the geometric mean: zooming is a ratio
}

TEST_CASE("scene changes are step functions: the last keyframe at or before t that sets each value") {
  const CameraPath path = fromText(R"({"keyframes": [
    {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "level": 2},
    {"t": 1, "eye": [1, 0, 5], "center": [0, 0, 0], "tf": "pressure"},
    {"t": 2, "eye": [2, 0, 5], "center": [0, 0, 0], "level": 3, "field": "velocity"},
    {"t": 3, "eye": [3, 0, 5], "center": [0, 0, 0], "repeat": 4},
    {"t": 4, "eye": [4, 0, 5], "center": [0, 0, 0], "tf": "grayscale"}]})");
  auto at = [&](double t) { return path.sceneAt(t); };
  CHECK(at(-1) == changes({}, {}, 2, {}));
  CHECK(at(0) == changes({}, {}, 2, {}));
  CHECK(at(std::nextafter(1.0, 0.0)) == changes({}, {}, 2, {}));
  CHECK(at(1) == changes({}, "pressure", 2, {}));
  CHECK(at(2.5) == changes("velocity", "pressure", 3, {}));
  CHECK(at(3) == changes("velocity", "pressure", 3, 4));
  CHECK(at(4) == changes("velocity", "grayscale", 3, 4));
  CHECK(at(99) == at(4));
  CHECK(path.fields() == std::vector<std::string>{"velocity"});

  SECTION("unset until a keyframe sets it: the command line's value then") {
    const CameraPath p = fromText(R"({"keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]},
      {"t": 1, "eye": [1, 0, 5], "center": [0, 0, 0], "repeat": 8}]})");
    CHECK(p.sceneAt(0.5).empty());
    CHECK(p.sceneAt(1).repetitions == 8);
  }
  SECTION("every lap of a loop starts from the first keyframe's scene") {
    const CameraPath p = fromText(R"({"loop": true, "keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "level": 2},
      {"t": 1, "eye": [5, 0, 0], "center": [0, 0, 0], "tf": "spike", "level": 4},
      {"t": 2, "eye": [0, 0, 5], "center": [0, 0, 0]}]})");
    CHECK(p.sceneAt(1.5) == changes({}, "spike", 4, {}));
    CHECK(p.sceneAt(2) == changes({}, {}, 2, {}));
    CHECK(p.sceneAt(2.5) == changes({}, {}, 2, {}));
    CHECK(p.sceneAt(3.5) == p.sceneAt(1.5));
  }
}

TEST_CASE("frame times: every 1/fps from the first keyframe, ending on the last") {
  SECTION("a duration on the frame grid ends on it") {
    const CameraPath path = fromText(R"({"fps": 24, "keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]}, {"t": 2, "eye": [1, 0, 5], "center": [0, 0, 0]}]})");
    const std::vector<double> t = path.frameTimes();
    REQUIRE(t.size() == 49);
    CHECK(t.front() == 0);
    CHECK(t.back() == 2);
    for (size_t k = 0; k < t.size(); ++k) CHECK(t[k] == Approx(double(k) / 24).margin(1e-12));
    CHECK(path.frameTimes(30).size() == 61);
  }
  SECTION("off the grid the last keyframe is appended; times start at the first keyframe") {
    const CameraPath path = fromText(R"({"keyframes": [
      {"t": 0.5, "eye": [0, 0, 5], "center": [0, 0, 0]}, {"t": 1.55, "eye": [1, 0, 5], "center": [0, 0, 0]}]})");
    const std::vector<double> t = path.frameTimes(10);
    REQUIRE(t.size() == 12);
    CHECK(t[0] == 0.5);
    CHECK(t[10] == Approx(1.5).margin(1e-12));
    CHECK(t[11] == 1.55);
  }
  SECTION("a frame on a keyframe is at the keyframe's time exactly") {
    // 0.1 + 2 / 10.0 is 0.30000000000000004 in binary floating point, one step after 0.3.
    const CameraPath path = fromText(R"({"keyframes": [
      {"t": 0.1, "eye": [0, 0, 5], "center": [0, 0, 0]},
      {"t": 0.3, "eye": [1, 0, 5], "center": [0, 0, 0], "tf": "spike"},
      {"t": 0.7, "eye": [2, 0, 5], "center": [0, 0, 0]}]})");
    REQUIRE(0.1 + 2 / 10.0 != 0.3);
    const std::vector<double> t = path.frameTimes(10);
    REQUIRE(t.size() == 7);
    CHECK(t[2] == 0.3);
    CHECK(path.cameraAt(t[2]).eye == glm::dvec3(1, 0, 5));
    CHECK(t[6] == 0.7);
  }
  SECTION("a loop leaves out the end, which is the next lap's first frame") {
    const CameraPath path = fromText(R"({"loop": true, "keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]}, {"t": 1, "eye": [5, 0, 0], "center": [0, 0, 0]},
      {"t": 2, "eye": [0, 0, 5], "center": [0, 0, 0]}]})");
    const std::vector<double> t = path.frameTimes(30);
    REQUIRE(t.size() == 60);
    CHECK(t.back() < 2);
  }
  SECTION("one keyframe is a still: one frame") {
    const CameraPath path = fromText(R"({"keyframes": [{"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]}]})");
    CHECK(path.frameTimes(30) == std::vector<double>{0});
    CHECK(path.cameraAt(12).eye == glm::dvec3(0, 0, 5));
  }
  SECTION("a frame rate out of range, or too many frames, is an input error") {
    const CameraPath path = fromText(R"({"keyframes": [
      {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]}, {"t": 100000, "eye": [1, 0, 5], "center": [0, 0, 0]}]})");
    for (double fps : {0.0, -1.0, 1001.0, std::nan("")}) CHECK_THROWS_AS(path.frameTimes(fps), InputError);
    CHECK_THROWS_WITH(path.frameTimes(500), Contains("at most 10000000"));
    CHECK(path.frameTimes(1).size() == 100001);
  }
}

TEST_CASE("every error names the file and the key") {
  const std::string k0 = R"({"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]})";
  const std::string k1 = R"({"t": 1, "eye": [1, 0, 5], "center": [0, 0, 0]})";
  auto path = [&](const std::string& top, const std::string& keyframes) {
    return "{" + top + (top.empty() ? "" : ", ") + "\"keyframes\": [" + keyframes + "]}";
  };
  auto kf = [](const std::string& extra) {  // keyframe 1 with extra keys
    return R"({"t": 1, "eye": [1, 0, 5], "center": [0, 0, 0], )" + extra + "}";
  };

  SECTION("the document") {
    requireError("[1]", "", {"expected a JSON object", "found an array"});
    requireError("{}", "keyframes", {"missing required key \"keyframes\""});
    requireError(R"({"keyframes": {}})", "keyframes", {"expected an array of keyframes"});
    requireError(R"({"keyframes": []})", "keyframes", {"at least one keyframe"});
    requireError(path("", k0 + ", 3"), "keyframes[1]", {"expected a keyframe object", "found 3"});
  }
  SECTION("syntax errors carry the line") {
    try {
      fromText("{\"keyframes\": [\n  {\"t\": 0,}\n]}");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(e.loc().file == "test.json");
      CHECK(e.loc().line == 2);
      CHECK_THAT(e.what(), Contains("test.json:2") && Contains("invalid JSON at column"));
    }
    requireError(path("", k0 + ", " + kf(R"("eye": [2, 0, 5])")), "keyframes[1].eye", {"duplicate key"});
  }
  SECTION("unknown keys, with what was meant and the valid keys") {
    requireError(path(R"("fsp": 30)", k0), "fsp",
                 {"unknown key \"fsp\" (did you mean \"fps\"? valid keys at the top level: fps, loop,",
                  "orientation, orthographic, near, keyframes, comment)"});
    requireError(path("", k0 + ", " + kf(R"("fov": 40)")), "keyframes[1].fov",
                 {"did you mean \"fovy\"?",
                  "valid keys in keyframes[1]: t, eye, center, up, fovy, height, field, "
                  "tf, level, repeat, comment"});
    requireError(path("", k0 + ", " + kf(R"("target": [0, 0, 0])")), "keyframes[1].target",
                 {"did you mean \"center\"?"});
    requireError(path("", k0 + ", " + kf(R"("repetitions": 4)")), "keyframes[1].repetitions",
                 {"did you mean \"repeat\"?"});
    requireError(path("", kf(R"("fps": 30)")), "keyframes[0].fps", {"belongs at the top level"});
    requireError(path(R"("eye": [0, 0, 1])", k0), "eye", {"belongs in each keyframe"});
    requireError(path(R"("speed": 2)", k0 + ", " + kf(R"("zzz": 1)")), "speed",
                 {"2 unknown keys", "\"speed\" (valid keys at the top level", "\"keyframes[1].zzz\""});
  }
  SECTION("options of the path") {
    requireError(path(R"("fps": "fast")", k0), "fps", {"expected a number", "the string \"fast\""});
    requireError(path(R"("fps": 0)", k0), "fps", {"frame rate must be in (0, 1000]"});
    requireError(path(R"("fps": 5000)", k0), "fps", {"found 5000"});
    requireError(path(R"("loop": "yes")", k0 + ", " + k1), "loop", {"expected true or false"});
    requireError(path(R"("loop": true)", k0), "loop", {"at least two keyframes"});
    requireError(path(R"("orientation": "spin")", k0), "orientation", {"\"look_at\" or \"slerp\"", "spin"});
    requireError(path(R"("near": -1)", k0), "near", {"near distance must be >= 0"});
    requireError(path(R"("comment": 3)", k0), "comment", {"expected a string"});
  }
  SECTION("times") {
    requireError(path("", R"({"eye": [0, 0, 5], "center": [0, 0, 0]})"), "keyframes[0]",
                 {"missing required key \"t\""});
    requireError(path("", R"({"t": "0", "eye": [0, 0, 5], "center": [0, 0, 0]})"), "keyframes[0].t",
                 {"expected a number (seconds)", "the string \"0\""});
    requireError(path("", R"({"t": -1, "eye": [0, 0, 5], "center": [0, 0, 0]})"), "keyframes[0].t",
                 {"must be >= 0", "-1"});
    requireError(path("", k0 + ", " + k1 + R"(, {"t": 1, "eye": [2, 0, 5], "center": [0, 0, 0]})"),
                 "keyframes[2].t", {"increase strictly", "keyframes[1].t is 1, this one 1"});
  }
  SECTION("cameras") {
    requireError(path("", R"({"t": 0, "center": [0, 0, 0]})"), "keyframes[0]",
                 {"missing required key \"eye\""});
    requireError(path("", k0 + R"(, {"t": 1, "eye": [1, 0], "center": [0, 0, 0]})"), "keyframes[1].eye",
                 {"expected an array of 3 numbers"});
    requireError(path("", k0 + R"(, {"t": 1, "eye": [1, 0, "5"], "center": [0, 0, 0]})"),
                 "keyframes[1].eye[2]", {"expected a number"});
    requireError(path("", k0 + R"(, {"t": 1, "eye": [1, 0, 5], "center": [1, 0, 5]})"), "keyframes[1].center",
                 {"eye and center must differ"});
    requireError(path("", k0 + ", " + kf(R"("up": [1, 0, 5])")), "keyframes[1].up",
                 {"must not be zero or parallel to the view direction"});
    // Keyframe 1 keeps keyframe 0's up (+y) and looks straight down.
    requireError(path("", k0 + R"(, {"t": 1, "eye": [0, 5, 0], "center": [0, 0, 0]})"), "keyframes[1].up",
                 {"parallel", "keeps the previous keyframe's"});
    requireError(path("", k0 + ", " + kf(R"("fovy": 180)")), "keyframes[1].fovy", {"(0, 180) degrees"});
    requireError(path("", k0 + ", " + kf(R"("height": 2)")), "keyframes[1].height", {"orthographic path"});
    requireError(path(R"("orthographic": true)", R"({"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0]})"),
                 "keyframes[0]", {"missing required key \"height\""});
    requireError(path(R"("orthographic": true)",
                      R"({"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "height": 1, "fovy": 30})"),
                 "keyframes[0].fovy", {"give \"height\""});
    requireError(
        path(R"("orthographic": true)", R"({"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "height": 0})"),
        "keyframes[0].height", {"must be > 0"});
  }
  SECTION("scene changes, with the command line's limits") {
    requireError(path("", k0 + ", " + kf(R"("level": 0)")), "keyframes[1].level", {"[1, 64]", "found 0"});
    requireError(path("", k0 + ", " + kf(R"("level": 65)")), "keyframes[1].level", {"found 65"});
    requireError(path("", k0 + ", " + kf(R"("level": 2.5)")), "keyframes[1].level", {"expected an integer"});
    requireError(path("", k0 + ", " + kf(R"("level": "2")")), "keyframes[1].level", {"expected an integer"});
    requireError(path("", k0 + ", " + kf(R"("repeat": 0)")), "keyframes[1].repeat", {"[1, 1000000]"});
    requireError(path("", k0 + ", " + kf(R"("repeat": 1000001)")), "keyframes[1].repeat", {"found 1000001"});
    requireError(path("", k0 + ", " + kf(R"("repeat": 1e30)")), "keyframes[1].repeat", {"[1, 1000000]"});
    // L = 64 from keyframe 0 with R = 100000 from keyframe 1 is more than the accumulator can sum.
    requireError(path("", R"({"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "level": 64})" +
                              std::string(", ") + kf(R"("repeat": 100000)")),
                 "keyframes[1].repeat", {"samples per pixel"});
    requireError(path("", k0 + ", " + kf(R"("field": "")")), "keyframes[1].field", {"non-empty string"});
    requireError(path("", k0 + ", " + kf(R"("field": 3)")), "keyframes[1].field", {"expected a string"});
    requireError(path("", k0 + ", " + kf(R"("tf": "nosuch")")), "keyframes[1].tf",
                 {"not a preset name; presets: default, grayscale, pressure"});
    requireError(path("", k0 + ", " + kf(R"("tf": "pressur")")), "keyframes[1].tf",
                 {"did you mean \"pressure\"?"});
  }
  SECTION("loops end where they start and change the scene only at the start") {
    const std::string back = R"({"t": 2, "eye": [0, 0, 5], "center": [0, 0, 0]})";
    CHECK_NOTHROW(fromText(path(R"("loop": true)", k0 + ", " + k1 + ", " + back)));
    requireError(path(R"("loop": true)", k0 + ", " + k1), "keyframes[1]", {"ends where it starts"});
    requireError(
        path(R"("loop": true)",
             k0 + ", " + k1 + R"(, {"t": 2, "eye": [0, 0, 5], "center": [0, 0, 0], "up": [1, 1, 0]})"),
        "keyframes[2]", {"ends where it starts"});
    requireError(path(R"("loop": true)",
                      k0 + ", " + k1 + R"(, {"t": 2, "eye": [0, 0, 5], "center": [0, 0, 0], "level": 2})"),
                 "keyframes[2]", {"cannot change the scene", "keyframes[0]"});
  }
}

TEST_CASE("keyframes built in code are checked alike") {
  CameraKeyframe a, b;
  a.camera.eye = b.camera.eye = {0, 0, 5};
  b.t = 1;
  b.camera.orthographic = true;
  try {
    CameraPath({a, b}, {}, "script");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().file == "script");
    CHECK(e.loc().key == "keyframes[1]");
    CHECK_THAT(e.what(), Contains("orthographic, or none"));
  }
  b.camera.orthographic = false;
  b.scene.level = 99;
  CHECK_THROWS_WITH(CameraPath({a, b}, {}), Contains("keyframes[1].level") && Contains("[1, 64]"));
  b.scene.level = 3;
  CHECK(CameraPath({a, b}, {}).sceneAt(1).level == 3);
}

TEST_CASE("a path file: TF paths are relative to its folder, and errors name it") {
  const auto dir = scratch("files");
  std::filesystem::create_directories(dir / "tfs");
  writeFile(dir / "tfs" / "mine.json", R"({"space": "relative", "color": [[0, 1, 1, 1], [1, 1, 0, 0]],
    "opacity": [[0, 0], [1, 0.5]]})");
  writeFile(dir / "bad_tf.json", R"({"space": "relative", "colour": []})");
  const std::string p = (dir / "path.json").string();
  writeFile(p, R"({"keyframes": [
    {"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "tf": "tfs/mine.json"},
    {"t": 1, "eye": [1, 0, 5], "center": [0, 0, 0], "tf": "pressure"}]})");
  const CameraPath path = CameraPath::load(p);
  CHECK(path.sceneAt(0).tf == (dir / "tfs" / "mine.json").string());
  CHECK(path.sceneAt(1).tf == "pressure");

  writeFile(p, R"({"keyframes": [{"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "tf": "bad_tf.json"}]})");
  try {
    CameraPath::load(p);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().file == p);
    CHECK(e.loc().key == "keyframes[0].tf");
    CHECK_THAT(e.what(), Contains("bad_tf.json") && Contains("transfer function"));
  }
  // Not next to the path file: the working directory is not searched.
  writeFile(p, R"({"keyframes": [{"t": 0, "eye": [0, 0, 5], "center": [0, 0, 0], "tf": "mine.json"}]})");
  CHECK_THROWS_WITH(CameraPath::load(p), Contains("keyframes[0].tf") && Contains("path file's folder"));
  CHECK_THROWS_WITH(CameraPath::load((dir / "missing.json").string()),
                    Contains("missing.json") && Contains("cannot open the camera path"));
}

TEST_CASE("the example paths load, and the flythrough flies around and into the airflow channel") {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::sourcePath("examples/paths"))) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    INFO(entry.path().string());
    const CameraPath path = CameraPath::load(entry.path().string());
    CHECK(path.keyframes().size() >= 2);
    CHECK(path.frameTimes().size() >= 60);
    for (double t : path.frameTimes()) {
      const Camera c = path.cameraAt(t);
      REQUIRE(std::isfinite(c.eye.x + c.eye.y + c.eye.z + c.center.x + c.center.y + c.center.z + c.fovy_deg));
    }
  }
  CHECK(count >= 2);

  // `tessera generate --kind airflow`: x in [0, 4], y and z in [0, 1].
  const CameraPath fly = CameraPath::load(test::sourcePath("examples/paths/flythrough.json"));
  bool inside = false, outside = false;
  for (double t : fly.frameTimes()) {
    const glm::dvec3 e = fly.cameraAt(t).eye;
    const bool in = e.x > 0 && e.x < 4 && e.y > 0 && e.y < 1 && e.z > 0 && e.z < 1;
    inside = inside || in;
    outside = outside || !in;
  }
  CHECK(inside);
  CHECK(outside);
}
