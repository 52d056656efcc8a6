// The tessera command-line front end: dispatches to a command and converts exceptions to exit codes
// (the one place where that happens).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <thread>

#include "common/base/error.h"
#include "display/app/commands.h"

namespace {

// Under mpirun every rank parses the same command line: an error in it is printed by rank 0 only.
const char* launcherRank() {
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* v = std::getenv(var)) return v;
  return nullptr;
}

// An input error found before MPI starts. mpirun ends the whole job as soon as one rank exits with an
// error, so a quiet rank that exits first can take rank 0 down before its message is out (seen about
// once in 30 runs on 2 oversubscribed cores). The other ranks therefore wait for rank 0 to end the job;
// one still running after the wait met an error of its own, and prints it.
void reportInputError(const char* what) {
  const char* rank = launcherRank();
  if (rank && std::strcmp(rank, "0") != 0) {
    std::this_thread::sleep_for(std::chrono::seconds(3));
    std::fprintf(stderr, "tessera: error (rank %s): %s\n", rank, what);
    return;
  }
  std::fprintf(stderr, "tessera: error: %s\n", what);
}

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

const Command kCommands[] = {
    {"generate", tessera::cli::runGenerate, "write the synthetic airflow dataset as .pvtu + .vtu pieces"},
    {"info", tessera::cli::runInfo, "describe a dataset: files, cells by type, fields, bounds, ranges"},
    {"render", tessera::cli::runRender, "particle-based volume rendering to a PNG"},
    {"reference", tessera::cli::runReference, "reference emission-absorption ray casting to a PNG"},
    {"compare", tessera::cli::runCompare, "compare two PNGs: RMSE, PSNR, max abs difference"},
    {"serve", tessera::cli::runServe,
     "the live wall: command channel, control window, progressive refinement"},
    {"play", tessera::cli::runPlay, "play a camera path on the wall, frame-locked; record it for a movie"},
    {"bench", tessera::cli::runBench,
     "error against run time over L and R (CSV, gnuplot plots); --model: the performance model"},
};

void printUsage(FILE* out) {
  std::fprintf(
      out, "usage: tessera <command> [options]   (tessera <command> --help for its options)\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "help") == 0) {
    printUsage(argc < 2 ? stderr : stdout);
    return argc < 2 ? tessera::kExitInputError : 0;
  }
  for (const auto& c : kCommands) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    try {
      return c.run(argc, argv);
    } catch (const tessera::InputError& e) {
      reportInputError(e.what());
      return tessera::kExitInputError;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tessera: error: %s\n", e.what());
      return tessera::kExitRuntimeError;
    }
  }
  std::fprintf(stderr, "tessera: unknown command '%s'\n", argv[1]);
  printUsage(stderr);
  return tessera::kExitInputError;
}
