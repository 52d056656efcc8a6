// A job in which one rank ends abnormally while the others block in receive; run under mpirun by
// expect_job_end.sh, which passes when the whole job ends quickly with a non-zero status.
// Usage: mpi_abort_test abort   rank 1 calls Communicator::abort(3)
//        mpi_abort_test kill    rank 2 dies by SIGKILL (no MPI call, no clean-up: a crashed node)
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "common/mpi/mpi_communicator.h"

using namespace tessera;

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode != "abort" && mode != "kill") {
    std::fprintf(stderr, "usage: mpi_abort_test abort|kill (got '%s')\n", mode.c_str());
    return 2;
  }
  MpiSession session(argc, argv);
  MpiCommunicator comm;
  const int victim = mode == "abort" ? 1 : 2;
  if (comm.size() <= victim) {
    std::fprintf(stderr, "mpi_abort_test %s needs at least %d ranks\n", mode.c_str(), victim + 1);
    return 2;
  }
  comm.barrier();
  if (comm.rank() == victim) {
    // Give the others time to be blocked in their receive.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    // The wall-clock time lets expect_job_end.sh measure how long the job takes to end after this.
    const auto now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    std::fprintf(stderr, "rank %d: %s now\nend-of-job-trigger-ms=%lld\n", comm.rank(),
                 mode == "abort" ? "aborting with code 3" : "raising SIGKILL",
                 static_cast<long long>(now_ms));
    std::fflush(stderr);
    if (mode == "abort") comm.abort(3);
    std::raise(SIGKILL);
  }
  // Nobody sends tag 7: only the end of the job can end this wait early.
  Message m;
  comm.receive(7, m, 120.0);
  std::fprintf(stderr, "rank %d: FAILED: the receive returned; the job was not ended by rank %d\n",
               comm.rank(), victim);
  return 0;
}
