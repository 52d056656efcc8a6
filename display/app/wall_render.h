// `tessera render --wall`: the distributed pipeline from the command line, under mpirun (one role per
// rank) or in one process (every role a thread of an in-process group).
#pragma once

#include <functional>
#include <memory>

#include "display/app/args.h"
#include "display/frame_source.h"
#include "display/wall_job.h"

namespace tessera::cli {

// Declares --wall, --poster, --tiles-dir, --stats, --timeout, --ranks, --map, --windows, --hold.
void addWallOptions(Args& args);
// `render --wall`: the orbit of --frames / --orbit. Returns the exit status.
int runWallRender(const Args& args, int argc, char** argv);

// What a command's frames may depend on: the validated job, whether this process plays the master,
// whether every rank is a thread of this process, whether tile windows open.
struct WallJobContext {
  WallJobSpec& spec;
  bool master = false;
  bool one_process = false;
  bool tile_windows = false;
};
// Builds the master's frame source on every rank (so bad options fail alike everywhere; non-master
// ranks may return null). InputErrors are reported like the other set-up errors.
using FramesFactory = std::function<std::shared_ptr<FrameSource>(WallJobContext& job)>;
// Runs a wall job (render, serve, play) under mpirun or in one process. `live`: ranks wait for frames
// without a time limit.
int runWallJob(const Args& args, int argc, char** argv, bool live, const FramesFactory& make_frames);

}  // namespace tessera::cli
