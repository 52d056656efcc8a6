// Runs the ranks of a job as threads of one process over an in-process communicator group (the
// single-process mode of the wall pipeline, and its tests).
#pragma once

#include <functional>

#include "common/comm/communicator.h"

namespace tessera {

// Calls body(comm, rank) on its own thread for every rank of a group of `size`. The first exception
// (other than the GroupAborted that follows it on the other ranks) aborts the group, so no rank is
// left waiting, and is rethrown here with the rank that threw it in `failed_rank`.
void runLocalJob(int size, const std::function<void(Communicator& comm, int rank)>& body,
                 int* failed_rank = nullptr);

}  // namespace tessera
