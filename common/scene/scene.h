// The one set of rules that turns what a user asked for into a scene: which data and field, the
// transfer function and its range, the camera, dt, L, R, seed and background. `render`, `reference`
// and the wall pipeline (under mpirun or in one process) all go through it, so the same options give
// the same scene, the same errors and the same exit status on every path.
//
// Two steps, because on a wall no single rank holds the data:
//   validateScene   options -> SceneRequest, before any data is loaded. Every rank runs it alike
//                   (it reads only the first file's header), so a bad option fails the same everywhere.
//   resolveScene    SceneRequest + the data's extent (bounds, field range) + the canvas -> Scene, the
//                   values one frame renders with. The master runs it from the compute ranks' summaries;
//                   a single process from the partitions it loaded.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "common/io/dataset.h"
#include "common/model/camera.h"
#include "common/model/count_mode.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"

namespace tessera {

// The framing camera's parameters (Camera::framing).
struct Framing {
  double azimuth_deg = 0, elevation_deg = 0, zoom = 1;
  bool orthographic = false;
};

// What the user asked for, as given (the command line fills it; nothing is checked yet).
struct SceneOptions {
  std::vector<std::string> data;  // files, .pvtu or directories
  std::string field;              // empty: the first field of the first file
  bool allow_nonfinite = false;
  std::string tf = "default";  // preset name or JSON file
  std::string camera_file;     // empty: the framing camera
  // The framing camera; each is "given" only when the user set it (they conflict with camera_file).
  std::optional<double> azimuth_deg, elevation_deg, zoom;
  bool orthographic = false;
  std::optional<double> dt;
  std::optional<glm::dvec3> background;
  int level = 1, repetitions = 1;
  uint64_t seed = 1;
  std::string count = "poisson";  // --count: poisson or paper
};

// Validated options: the dataset's files and field, the loaded transfer function (not yet resolved to
// the field's range), the camera or framing.
struct SceneRequest {
  std::vector<PartitionSource> sources;
  ReadOptions read;  // field chosen, whole files
  TransferFunction tf;
  std::optional<Camera> camera;  // from camera_file
  Framing framing;
  std::optional<double> dt;
  std::optional<glm::dvec3> background;
  int level = 1, repetitions = 1;
  uint64_t seed = 1;
  CountMode count = CountMode::Poisson;
};

// Largest sub-pixel level and repetition count accepted, and the largest L^2 R: the pixel accumulator
// (display/compositing/pixel_accumulator.h) keeps exact 32-bit sums of 8-bit values.
inline constexpr int kMaxLevel = 64;
inline constexpr int kMaxRepetitions = 1000000;
inline constexpr uint64_t kMaxSamplesPerPixel = 0xffffffffull / 255;

// Checks every option and resolves the dataset's files, the field (its default) and the TF. Throws
// InputError naming the option, or the file and place.
SceneRequest validateScene(const SceneOptions& options);

// What the loaded data spans: the union of the partitions' bounds and the finite range of the field.
struct DataExtent {
  Bounds bounds;
  double smin = INFINITY, smax = -INFINITY;  // smin > smax: no finite value
  void extend(const DataExtent& other);
};
DataExtent extentOf(std::span<const Partition> parts);

// One frame's resolved scene.
struct Scene {
  TransferFunction tf;  // in data units
  Camera camera;        // near plane fixed (never 0 in perspective), so every rank projects alike
  double dt = 1;
  glm::dvec3 background{0, 0, 0};
  int level = 1, repetitions = 1;
  uint64_t seed = 1;
  CountMode count = CountMode::Poisson;
};

// Resolves a request for a canvas of width x height pixels. Precedence: dt from the options, else the
// TF's, else the bounding-box diagonal / 100; background from the options, else the TF's, else
// `default_background` (a wall configuration's). `framing` replaces the request's framing (a frame of
// an orbit); it is ignored when the request has a camera file. Throws InputError if the data has no
// cells.
Scene resolveScene(const SceneRequest& request, const DataExtent& extent, int width, int height,
                   const glm::dvec3& default_background, const Framing& framing);
inline Scene resolveScene(const SceneRequest& request, const DataExtent& extent, int width, int height,
                          const glm::dvec3& default_background = glm::dvec3(0)) {
  return resolveScene(request, extent, width, height, default_background, request.framing);
}

// Loads every partition of the request in this process (the single-process paths), on all cores.
std::vector<Partition> loadPartitions(const SceneRequest& request);

}  // namespace tessera
