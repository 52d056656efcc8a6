// The tessera command-line front end: dispatches to a command and converts exceptions to exit codes
// (the one place where that happens).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "common/base/error.h"
#include "display/app/commands.h"

namespace {

// Under mpirun every rank parses the same command line: an error in it is printed by rank 0 only.
bool quietRank() {
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* v = std::getenv(var)) return std::strcmp(v, "0") != 0;
  return false;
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
      if (!quietRank()) std::fprintf(stderr, "tessera: error: %s\n", e.what());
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
