// The scene rules (scene.h): validation before loading, resolution once the data's extent is known.
#include "common/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include "common/base/error.h"
#include "common/base/parallel.h"
#include "common/io/reader_support.h"

namespace tessera {
namespace {

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

void requireFinite(const std::optional<double>& v, const char* option) {
  if (v && !std::isfinite(*v))
    throw InputError(std::string("option '--") + option + "' expects a finite number, found " + number(*v));
}

void requirePositive(const std::optional<double>& v, const char* option) {
  if (v && !(*v > 0 && std::isfinite(*v)))
    throw InputError(std::string("option '--") + option + "' expects a positive number, found " + number(*v));
}

// The field to render: the one named, which the first file must have (so a misspelt name fails at once
// and alike on every rank, not later on whichever ranks load a file), else the first point field of the
// first file, else its first cell field.
std::string chooseField(const PartitionSource& first, const std::string& named) {
  const PartitionInfo info = describePartition(first);
  if (!named.empty()) {
    for (const FieldInfo& f : info.fields)
      if (f.name == named) return named;
    throw InputError(FileLoc{first.path, -1, -1, ""}, "no field named '" + named +
                                                          "' in point or cell data; fields in this file: " +
                                                          reader::fieldListText(info.fields));
  }
  for (const FieldInfo& f : info.fields)
    if (f.point_data) return f.name;
  if (!info.fields.empty()) return info.fields.front().name;
  throw InputError(FileLoc{first.path, -1, -1, ""},
                   "the file has no point or cell field to render; expected at least one data array");
}

}  // namespace

SceneRequest validateScene(const SceneOptions& o) {
  // Options that need no file first, so a typo is reported before a slow dataset is touched.
  if (o.level < 1 || o.level > kMaxLevel)
    throw InputError("option '--level' expects an integer in [1, " + std::to_string(kMaxLevel) + "], found " +
                     std::to_string(o.level));
  if (o.repetitions < 1 || o.repetitions > kMaxRepetitions)
    throw InputError("option '--repeat' expects an integer in [1, " + std::to_string(kMaxRepetitions) +
                     "], found " + std::to_string(o.repetitions));
  const uint64_t samples = uint64_t(o.level) * uint64_t(o.level) * uint64_t(o.repetitions);
  if (samples > kMaxSamplesPerPixel)
    throw InputError("--level " + std::to_string(o.level) + " with --repeat " +
                     std::to_string(o.repetitions) + " averages " + std::to_string(samples) +
                     " samples per pixel; at most " + std::to_string(kMaxSamplesPerPixel) + " are supported");
  requireFinite(o.azimuth_deg, "azimuth");
  requireFinite(o.elevation_deg, "elevation");
  requirePositive(o.zoom, "zoom");
  requirePositive(o.dt, "dt");
  if (o.background)
    for (int i = 0; i < 3; ++i)
      if (!((*o.background)[i] >= 0 && (*o.background)[i] <= 1))
        throw InputError("option '--background' expects components in [0, 1]");
  if (!o.camera_file.empty()) {
    const std::pair<const char*, bool> framing[] = {{"azimuth", o.azimuth_deg.has_value()},
                                                    {"elevation", o.elevation_deg.has_value()},
                                                    {"zoom", o.zoom.has_value()},
                                                    {"ortho", o.orthographic}};
    for (const auto& [name, given] : framing)
      if (given)
        throw InputError(std::string("option '--") + name +
                         "' sets up the framing camera and cannot be combined with '--camera'");
  }

  const std::optional<CountMode> count = countModeFromString(o.count);
  if (!count) throw InputError("option '--count' must be poisson or paper, found '" + o.count + "'");

  SceneRequest r;
  r.count = *count;
  r.level = o.level;
  r.repetitions = o.repetitions;
  r.seed = o.seed;
  r.dt = o.dt;
  r.background = o.background;
  r.framing.azimuth_deg = o.azimuth_deg.value_or(0);
  r.framing.elevation_deg = o.elevation_deg.value_or(0);
  r.framing.zoom = o.zoom.value_or(1);
  r.framing.orthographic = o.orthographic;
  r.tf = TransferFunction::load(o.tf);
  if (!o.camera_file.empty()) r.camera = Camera::load(o.camera_file);

  if (o.data.empty()) throw InputError("option '--data' is required: give a dataset file or directory");
  r.sources = resolveDataset(o.data);
  r.read.field = chooseField(r.sources.front(), o.field);
  r.read.allow_nonfinite = o.allow_nonfinite;
  return r;
}

void DataExtent::extend(const DataExtent& other) {
  if (!other.bounds.empty()) bounds.extend(other.bounds);
  smin = std::min(smin, other.smin);
  smax = std::max(smax, other.smax);
}

DataExtent extentOf(std::span<const Partition> parts) {
  DataExtent e;
  for (const Partition& p : parts) {
    e.bounds.extend(p.bounds());
    for (float v : p.scalars)
      if (std::isfinite(v)) e.smin = std::min(e.smin, double(v)), e.smax = std::max(e.smax, double(v));
  }
  return e;
}

Scene resolveScene(const SceneRequest& request, const DataExtent& extent, int width, int height,
                   const glm::dvec3& default_background, const Framing& framing) {
  if (extent.bounds.empty()) throw InputError("the dataset has no cells to render");
  Scene s;
  s.count = request.count;
  s.level = request.level;
  s.repetitions = request.repetitions;
  s.seed = request.seed;
  s.tf = request.tf;
  // No finite value anywhere: nothing will be visible; any range will do.
  const bool any_value = extent.smin <= extent.smax;
  s.tf.resolveRange(any_value ? extent.smin : 0.0, any_value ? extent.smax : 0.0);

  const double aspect = double(width) / double(height);
  s.camera = request.camera ? *request.camera
                            : Camera::framing(extent.bounds, aspect, framing.azimuth_deg,
                                              framing.elevation_deg, framing.zoom, framing.orthographic);
  // Every rank must use the same near plane; it is derived from the whole scene, which a compute rank
  // of a wall does not see.
  if (s.camera.near_dist == 0 && !s.camera.orthographic)
    s.camera.near_dist = View(s.camera, width, height, extent.bounds).nearDistance();

  s.dt = request.dt ? *request.dt : s.tf.dt > 0 ? s.tf.dt : extent.bounds.diagonal() / 100.0;
  if (!(s.dt > 0)) s.dt = 1.0;  // a single point: any length will do
  s.background = request.background ? *request.background
                 : s.tf.background  ? *s.tf.background
                                    : default_background;
  return s;
}

std::vector<Partition> loadPartitions(const SceneRequest& request) {
  // In parallel: reading and decompressing the pieces is CPU work.
  std::vector<Partition> parts(request.sources.size());
  const int threads = std::max(1, int(std::thread::hardware_concurrency()));
  forEachOnThreads(parts.size(), std::min(threads, int(parts.size())),
                   [&](size_t i) { parts[i] = readPartition(request.sources[i], request.read); });
  return parts;
}

}  // namespace tessera
