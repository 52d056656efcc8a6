// Image comparison for rendering tests: RMSE against a reference, and on failure the reference, the
// result and their difference written as PNGs next to the test output (build/test-output/).
#pragma once

#include <filesystem>
#include <string>

#include "common/image.h"
#include "test_paths.h"

namespace tessera::test {

// Writes <name>-result.png, <name>-reference.png and <name>-diff.png into build/test-output/.
inline std::string saveImagesForInspection(const std::string& name, const Image& result,
                                           const Image& reference) {
  const std::string dir = binaryPath("test-output");
  std::filesystem::create_directories(dir);
  writePng(dir + "/" + name + "-result.png", result);
  writePng(dir + "/" + name + "-reference.png", reference);
  writePng(dir + "/" + name + "-diff.png", differenceImage(result, reference));
  return dir + "/" + name + "-*.png";
}

}  // namespace tessera::test
