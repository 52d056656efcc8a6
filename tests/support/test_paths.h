// Paths the tests use: the repository, the build tree, and the shared real datasets beside the checkout.
#pragma once

#include <string>

namespace tessera::test {
inline std::string sourcePath(const std::string& rel) {
  return std::string(TESSERA_SOURCE_DIR) + "/" + rel;
}
inline std::string binaryPath(const std::string& rel) {
  return std::string(TESSERA_BINARY_DIR) + "/" + rel;
}
// The read-only real datasets in ../shared/data (see its README).
inline std::string sharedData(const std::string& rel) {
  return std::string(TESSERA_SOURCE_DIR) + "/../shared/data/" + rel;
}
}  // namespace tessera::test
