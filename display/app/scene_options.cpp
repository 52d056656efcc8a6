#include "display/app/scene_options.h"

#include <cstdint>
#include <cstdio>
#include <string>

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

int intOption(const Args& args, const std::string& name) {
  const long long v = args.getInt(name);
  // Out-of-range values are refused by the scene rules with their valid range; keep them out of range.
  return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : int(v);
}

}  // namespace

void addSceneOptions(Args& args, bool quality) {
  args.option("data", "PATH",
              "dataset: a .vtk/.vtu/.pvtu file or a directory of partition files (repeatable)", "", true)
      .option("field", "NAME",
              "field to render (vectors as magnitude); default: the first field of the first file")
      .flag("allow-nonfinite",
            "skip (and count) cells with NaN/Inf field values instead of refusing the file")
      .option("tf", "NAME|FILE", "transfer function: a preset name or a JSON file (own or ParaView format)",
              "default")
      .option("camera", "FILE", "camera JSON (eye, center, up, fovy | orthographic, height, near)")
      .option("azimuth", "DEG", "framing camera: rotation about +y (0 looks along -z)", "0")
      .option("elevation", "DEG", "framing camera: elevation above the x-z plane", "0")
      .option("zoom", "F", "framing camera: zoom factor (> 1 is closer)", "1")
      .flag("ortho", "framing camera: orthographic projection")
      .option("dt", "LENGTH",
              "object-space reference length of the TF opacity (default: the TF's, else "
              "bounding-box diagonal / 100)")
      .option("background", "R,G,B",
              "background colour, components in [0, 1] (default: the TF's, else black)");
  if (quality)
    args.option("level", "L", "sub-pixel level: L x L sub-pixels per pixel, particle radius l/(2L)", "1")
        .option("repeat", "R", "repetitions (independent particle sets averaged)", "1")
        .option("seed", "N", "random seed (the same seed gives the same image, bit for bit)", "1")
        .option("count", "poisson|paper",
                "how a cell's particle count is drawn: Poisson (the opacity law's assumption) or the paper's "
                "rounding (eq. 9, too opaque where cells cover few sub-pixels)",
                "poisson");
}

SceneOptions sceneOptions(const Args& args) {
  SceneOptions o;
  o.data = args.getAll("data");
  o.field = args.get("field");
  o.allow_nonfinite = args.has("allow-nonfinite");
  o.tf = args.get("tf");
  o.camera_file = args.get("camera");
  if (args.has("azimuth")) o.azimuth_deg = args.getDouble("azimuth");
  if (args.has("elevation")) o.elevation_deg = args.getDouble("elevation");
  if (args.has("zoom")) o.zoom = args.getDouble("zoom");
  o.orthographic = args.has("ortho");
  if (args.has("dt")) o.dt = args.getDouble("dt");
  if (args.has("background")) o.background = parseColor("background", args.get("background"));
  if (args.declared("level")) {
    o.level = intOption(args, "level");
    o.repetitions = intOption(args, "repeat");
    const long long seed = args.getInt("seed");
    if (seed < 0) throw InputError("option '--seed' expects an integer >= 0, found " + args.get("seed"));
    o.seed = uint64_t(seed);
    o.count = args.get("count");
  }
  return o;
}

}  // namespace tessera::cli
