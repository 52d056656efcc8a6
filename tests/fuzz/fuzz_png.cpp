// Fuzz target for PNG input (tessera compare, readPng): an InputError naming the file, or an image of
// consistent size that compares with itself as identical. Chunk CRCs are made valid first.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "common/model/image.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {
// libpng refuses a critical chunk whose CRC is wrong, which almost every mutation makes it: the CRCs
// are recomputed here, so mutations of the header and the data reach the decoder and readPng's checks.
std::vector<uint8_t> withValidCrcs(const uint8_t* data, size_t size) {
  std::vector<uint8_t> png(data, data + size);
  for (size_t at = 8; at + 12 <= png.size();) {
    const uint32_t length =
        uint32_t(png[at]) << 24 | uint32_t(png[at + 1]) << 16 | uint32_t(png[at + 2]) << 8 | png[at + 3];
    if (length > png.size() - at - 12) break;
    uint32_t crc = 0xffffffffu;
    for (size_t i = at + 4; i < at + 8 + length; ++i) {
      crc ^= png[i];
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    crc ^= 0xffffffffu;
    for (int i = 0; i < 4; ++i) png[at + 8 + length + size_t(i)] = uint8_t(crc >> (24 - 8 * i));
    at += 12 + length;
  }
  return png;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> png = withValidCrcs(data, size);
  const std::string path = fuzz::writeInput(png.data(), png.size(), "image.png");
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
