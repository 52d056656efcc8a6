// Image comparison for rendering tests: RMSE against a reference, and on failure the reference, the
// result and their difference written as PNGs next to the test output (build/test-output/).
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>

#include "common/model/image.h"
#include "tests/support/test_paths.h"

namespace tessera::test {

// Number of pixels that differ (SIZE_MAX when the sizes differ): a readable failure for exact image
// comparisons instead of a dump of bytes.
inline size_t differingPixels(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height) return SIZE_MAX;
  size_t n = 0;
  for (size_t i = 0; i < a.rgb.size(); i += 3) n += !std::equal(&a.rgb[i], &a.rgb[i] + 3, &b.rgb[i]);
  return n;
}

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
