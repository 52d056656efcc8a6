// The frame-loop options of `tessera render`: --frames N --orbit DEG, and output paths that take the
// frame number (--out / --poster out/p%04d.png; --tiles-dir DIR gets DIR/%04d/ per frame).
#pragma once

#include <string>

#include "common/scene/scene.h"
#include "display/app/args.h"

namespace tessera::cli {

struct FrameOptions {
  int frames = 1;
  double orbit_deg = 0;
};

// Declares --frames and --orbit.
void addFrameOptions(Args& args);
// Reads and checks them against the scene (an orbit turns the framing camera, so not with --camera).
FrameOptions frameOptions(const Args& args, const SceneRequest& scene);

// The pattern of an output path option for `frames` frames: with more than one frame a file path must
// hold a frame number (%04d; InputError otherwise) and a directory without one gets "/%04d" appended.
// Empty if the option is not given.
std::string outputPattern(const Args& args, const std::string& option, int frames, bool directory);

}  // namespace tessera::cli
