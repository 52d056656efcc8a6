// Fuzz target for an index file (built twice: TESSERA_FUZZ_EXT ".pvtu" for parallel .vtu piece lists,
// ".vtm" for multiblock files): resolving it must give an InputError naming the file, or its pieces.
// The pieces the seeds list exist (empty) beside the input, so resolution gets past the existence check.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/io/dataset.h"
#include "common/io/vtm_reader.h"
#include "common/io/vtu_reader.h"
#include "fuzz_support.h"

using namespace tessera;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const auto& dir = fuzz::scratchDir();
  std::filesystem::create_directories(dir / "grid");
  for (const char* piece : {"grid_0.vtu", "grid_1.vtu", "grid/grid_0.vtu", "grid/grid_1.vtu"})
    std::ofstream(dir / piece).put('\n');
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::writeInput(data, size, "input" TESSERA_FUZZ_EXT);
  fuzz::expectInputError(path, [&] {
    if (std::string_view(TESSERA_FUZZ_EXT) == ".vtm")
      vtmLeaves(path);
    else
      pvtuPieces(path);
  });
  fuzz::expectInputError(path, [&] {
    const auto sources = resolveDataset({path});
    if (sources.empty()) fuzz::finding("an index file resolved to no partition without an error");
    for (size_t i = 0; i < sources.size(); ++i)
      if (sources[i].index != i) fuzz::finding("partition indices are not 0, 1, 2, ...");
  });
  return 0;
}
