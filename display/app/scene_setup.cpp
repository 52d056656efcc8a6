// Loading a scene from the shared command-line options (see scene_setup.h).
#include "display/app/scene_setup.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "common/io/dataset.h"
#include "common/base/error.h"

namespace tessera::cli {
namespace {

// "r,g,b" with each component in [0, 1].
glm::dvec3 parseColor(const std::string& option, const std::string& text) {
  glm::dvec3 c;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &c.x, &c.y, &c.z, &extra) != 3)
    throw InputError("option '--" + option + "' expects r,g,b such as 0.1,0.1,0.2, found '" + text + "'");
  for (int i = 0; i < 3; ++i)
    if (!(c[i] >= 0 && c[i] <= 1))
      throw InputError("option '--" + option + "' expects components in [0, 1], found '" + text + "'");
  return c;
}

double positiveOption(const Args& args, const std::string& name) {
  const double v = args.getDouble(name);
  if (!(v > 0) || !std::isfinite(v))
    throw InputError("option '--" + name + "' expects a positive number, found '" + args.get(name) + "'");
  return v;
}

// The field to render when --field is not given: the first field of the first file.
std::string defaultField(const PartitionSource& first) {
  const PartitionInfo info = describePartition(first);
  for (const FieldInfo& f : info.fields)
    if (f.point_data) return f.name;
  if (!info.fields.empty()) return info.fields.front().name;
  throw InputError(FileLoc{first.path, -1, -1, ""},
                   "the file has no point or cell field to render; expected at "
                   "least one data array");
}

}  // namespace

void addSceneOptions(Args& args) {
  args.option("data", "PATH",
              "dataset: a .vtk/.vtu/.pvtu file or a directory of partition files (repeatable)", "", true)
      .option("field", "NAME",
              "field to render (vectors as magnitude); default: the first field of the first file")
      .option("tf", "NAME|FILE", "transfer function: a preset name or a JSON file (own or ParaView format)",
              "default")
      .option("size", "WxH", "image size in pixels", "512x512")
      .option("camera", "FILE", "camera JSON (eye, center, up, fovy | orthographic, height, near)")
      .option("azimuth", "DEG", "framing camera: rotation about +y (0 looks along -z)", "0")
      .option("elevation", "DEG", "framing camera: elevation above the x-z plane", "0")
      .option("zoom", "F", "framing camera: zoom factor (> 1 is closer)", "1")
      .flag("ortho", "framing camera: orthographic projection")
      .option("dt", "LENGTH",
              "object-space reference length of the TF opacity (default: the TF's, else "
              "bounding-box diagonal / 100)")
      .option("background", "R,G,B",
              "background colour, components in [0, 1] (default: the TF's, else black)")
      .option("out", "FILE", "output PNG", "out.png");
}

Scene loadScene(const Args& args) {
  Scene scene;
  const std::vector<std::string> data = args.getAll("data");
  if (data.empty()) throw InputError("option '--data' is required: give a dataset file or directory");
  const std::vector<PartitionSource> sources = resolveDataset(data);

  ReadOptions read;
  read.field = args.has("field") ? args.get("field") : defaultField(sources.front());
  for (const PartitionSource& s : sources) scene.parts.push_back(readPartition(s, read));

  bool any_value = false;
  scene.smin = 0;
  scene.smax = 0;
  for (const Partition& p : scene.parts) {
    scene.bounds.extend(p.bounds());
    for (float v : p.scalars) {
      if (!std::isfinite(v)) continue;
      if (!any_value) scene.smin = scene.smax = v;
      scene.smin = std::min(scene.smin, double(v));
      scene.smax = std::max(scene.smax, double(v));
      any_value = true;
    }
  }
  if (scene.bounds.empty()) throw InputError("the dataset given by --data has no cells to render");

  scene.tf = TransferFunction::load(args.get("tf"));
  scene.tf.resolveRange(scene.smin, scene.smax);

  const auto [w, h] = args.getSize("size");
  scene.width = w;
  scene.height = h;

  if (args.has("camera")) {
    for (const char* framing : {"azimuth", "elevation", "zoom", "ortho"})
      if (args.has(framing))
        throw InputError(std::string("option '--") + framing +
                         "' sets up the framing camera and cannot be combined with '--camera'");
    scene.camera = Camera::load(args.get("camera"));
  } else {
    scene.camera =
        Camera::framing(scene.bounds, double(w) / double(h), args.getDouble("azimuth"),
                        args.getDouble("elevation"), positiveOption(args, "zoom"), args.has("ortho"));
  }

  if (args.has("dt"))
    scene.dt = positiveOption(args, "dt");
  else if (scene.tf.dt > 0)
    scene.dt = scene.tf.dt;
  else
    scene.dt = scene.bounds.diagonal() / 100.0;
  if (!(scene.dt > 0)) scene.dt = 1.0;  // a single point: any length will do

  if (args.has("background"))
    scene.background = parseColor("background", args.get("background"));
  else if (scene.tf.background)
    scene.background = *scene.tf.background;
  return scene;
}

std::optional<glm::dvec3> backgroundOption(const Args& args) {
  if (!args.has("background")) return std::nullopt;
  return parseColor("background", args.get("background"));
}

}  // namespace tessera::cli
