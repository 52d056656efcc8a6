// `tessera render --wall`: the distributed pipeline from the command line, under mpirun (one role per
// rank) or in one process (every role a thread of an in-process group).
#pragma once

#include "display/app/args.h"

namespace tessera::cli {

// Declares --wall, --poster, --tiles-dir, --stats, --timeout, --ranks, --map, --windows, --hold.
void addWallOptions(Args& args);
// Runs the wall job described by the parsed options. Returns the exit status.
int runWallRender(const Args& args, int argc, char** argv);

}  // namespace tessera::cli
