// Paths the tests use: the repository, the build tree, and the test data committed in tests/data.
#pragma once

#include <string>

namespace tessera::test {
inline std::string sourcePath(const std::string& rel) {
  return std::string(TESSERA_SOURCE_DIR) + "/" + rel;
}
inline std::string binaryPath(const std::string& rel) {
  return std::string(TESSERA_BINARY_DIR) + "/" + rel;
}
// The real datasets (spx.vtk, squareBend/) and VTK-written files in tests/data (see its README).
inline std::string testData(const std::string& rel) {
  return std::string(TESSERA_SOURCE_DIR) + "/tests/data/" + rel;
}
// The former name of testData(), from when the data lay in ../shared/data beside the checkout; kept so
// that tests written on other branches still build. Use testData().
inline std::string sharedData(const std::string& rel) {
  return testData(rel);
}
}  // namespace tessera::test
