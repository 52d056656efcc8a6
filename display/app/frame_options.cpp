#include "display/app/frame_options.h"

#include <cmath>

#include "common/base/error.h"
#include "display/frame_source.h"

namespace tessera::cli {

void addFrameOptions(Args& args) {
  args.option("frames", "N", "render N frames (the data is loaded once); with --orbit a camera orbit", "1")
      .option("orbit", "DEG",
              "turn the framing camera about +y by DEG over the frames: frame k at azimuth + k * DEG / N",
              "0");
}

FrameOptions frameOptions(const Args& args, const SceneRequest& scene) {
  FrameOptions f;
  const long long frames = args.getInt("frames");
  if (frames < 1 || frames > 1000000)
    throw InputError("option '--frames' expects an integer in [1, 1000000], found " + args.get("frames"));
  f.frames = int(frames);
  f.orbit_deg = args.getDouble("orbit");
  if (!std::isfinite(f.orbit_deg))
    throw InputError("option '--orbit' expects a finite number of degrees, found " + args.get("orbit"));
  if (f.orbit_deg != 0 && scene.camera)
    throw InputError("option '--orbit' turns the framing camera and cannot be combined with '--camera'");
  return f;
}

std::string outputPattern(const Args& args, const std::string& option, int frames, bool directory) {
  if (!args.has(option)) return "";
  const std::string value = args.get(option);
  if (value.empty()) throw InputError("option '--" + option + "' expects a path, found an empty one");
  if (hasFrameNumber(value, option) || frames == 1) return value;
  if (directory) return value + "/%04d";
  throw InputError("option '--" + option + "' needs a frame number such as " + option +
                   "%04d.png with --frames " + std::to_string(frames) + ", found '" + value + "'");
}

}  // namespace tessera::cli
