// Fuzz target for PNG input (tessera compare, readPng): an InputError naming the file, or an image of
// consistent size that compares with itself as identical.
#include <cmath>
#include <cstdint>
#include <string>

#include "common/model/image.h"
#include "fuzz_support.h"

using namespace tessera;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::writeInput(data, size, "image.png");
  Image image;
  if (!fuzz::expectInputError(path, [&] { image = readPng(path); })) return 0;
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != size_t(image.width) * size_t(image.height) * 3)
    fuzz::finding("an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                  " with " + std::to_string(image.rgb.size()) + " bytes");
  const ImageDifference d = compareImages(image, image);
  if (d.rmse != 0 || d.max_abs != 0) fuzz::finding("an image differs from itself");
  return 0;
}
