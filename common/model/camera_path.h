// Camera paths for scripted presentations (`tessera play`): keyframes in time with a camera and
// optional scene changes, a smooth camera between them, and the times of the frames to render.
// The format and the interpolation are documented in docs/PRESENTATIONS.md.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "common/model/camera.h"

namespace tessera {

// What a keyframe may change besides the camera. Unset: the keyframe leaves it as it is. Along a
// path each is a step function (CameraPath::sceneAt).
struct SceneChanges {
  std::optional<std::string> field;
  std::optional<std::string> tf;   // a preset name, or a file path resolved against the path file's folder
  std::optional<int> level;        // sub-pixel level L, as --level
  std::optional<int> repetitions;  // R, as --repeat ("repeat" in the file)

  bool empty() const { return !field && !tf && !level && !repetitions; }
  bool operator==(const SceneChanges&) const = default;
};

struct CameraKeyframe {
  double t = 0;   // seconds from the start of the path
  Camera camera;  // as given: `up` need not be orthogonal to the view direction
  SceneChanges scene;
};

// How the view direction between keyframes is found.
enum class PathOrientation {
  // Towards the interpolated centre, with the keyframes' ups slerped as the up hint. Keeps a fixed
  // target exactly in the middle of the canvas along an orbit, the view direction C1, and the horizon
  // level when the keyframes' ups agree.
  LookAt,
  // The whole orientation slerped; the centre at the interpolated eye-centre distance along it. Turns
  // at constant angular speed, also where the centre's spline passes close to the eye (turning on
  // the spot).
  Slerp,
};

struct CameraPathOptions {
  double fps = 30;  // frames per second of path time (--fps overrides)
  bool loop = false;
  PathOrientation orientation = PathOrientation::LookAt;
};

// Largest frame rate a path accepts, and the most frames frameTimes() returns.
inline constexpr double kMaxPathFps = 1000;
inline constexpr size_t kMaxPathFrames = 10'000'000;

class CameraPath {
 public:
  // Checks the keyframes as load() does (times, cameras, L and R, the loop's closure) and throws
  // InputError with `source` as the file and the keyframe's key path. Every keyframe must agree on
  // `orthographic` and `near_dist`. TF names are taken as they are (not loaded).
  CameraPath(std::vector<CameraKeyframe> keyframes, const CameraPathOptions& options,
             const std::string& source = "camera path");

  // Reads a path file (docs/PRESENTATIONS.md). Errors name the file and the key path, e.g.
  // "flythrough.json: key 'keyframes[2].eye': ..."; syntax errors the line and column. Every TF is
  // loaded once to check it; relative TF paths are resolved against the path file's folder.
  static CameraPath load(const std::string& path);
  // The same from text; relative TF paths resolve against `base_dir` (empty: the working directory).
  static CameraPath fromJson(std::string_view text, const std::string& source,
                             const std::string& base_dir = "");

  // The camera at time t (seconds). Exactly keyframe k's camera at t == keyframes()[k].t. Before the
  // first keyframe and after the last the path holds still; a looping path repeats with period
  // duration().
  Camera cameraAt(double t) const;
  // The scene at time t: each of field, tf, level and repetitions as the last keyframe at or before t
  // (within the lap, for a loop) that sets it; unset before the first one that does.
  SceneChanges sceneAt(double t) const;

  // The times of the frames of one pass at `fps` frames per second: t0, t0 + 1/fps, ... up to the
  // last keyframe's time, which is always the last frame (appended when it is off the 1/fps grid).
  // A looping path leaves out the end time (it is the next lap's first frame), so repeating the list
  // plays seamlessly. Times within 1e-9 s of a keyframe's are that keyframe's exactly. InputError if
  // fps is not in (0, kMaxPathFps] or there would be more than kMaxPathFrames frames.
  std::vector<double> frameTimes(double fps) const;
  std::vector<double> frameTimes() const { return frameTimes(options_.fps); }

  std::span<const CameraKeyframe> keyframes() const { return keyframes_; }
  const CameraPathOptions& options() const { return options_; }
  double startTime() const { return keyframes_.front().t; }
  double endTime() const { return keyframes_.back().t; }
  double duration() const { return endTime() - startTime(); }
  // Every field the path names, each once, in order of first use (to check them against the data
  // before the first frame).
  std::vector<std::string> fields() const;

 private:
  // What the interpolation needs at a keyframe, computed once. Tangents are per second of path time.
  struct Node {
    glm::dquat orientation;  // basis (right, up, -forward); the same hemisphere as the previous node's
    glm::dvec3 up{0, 1, 0};  // the keyframe's up, normalised (LookAt's up hint)
    glm::dvec3 eye_tangent{0}, center_tangent{0};
    double distance = 1;  // |center - eye|
    double zoom = 0;      // log tan(fovy / 2), or log(ortho_height): zooming reads as a ratio
    double zoom_tangent = 0;
    SceneChanges scene;  // in effect from this keyframe on (the step functions)
  };
  std::vector<CameraKeyframe> keyframes_;
  CameraPathOptions options_;
  std::vector<Node> nodes_;

  double lapTime(double t) const;  // t folded into [start, end] (clamped, or modulo for a loop)
};

}  // namespace tessera
