// 8-bit RGB images, PNG input/output (libpng) and image comparison.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tessera {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, top row first, 3 bytes per pixel

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0) {}
  uint8_t* pixel(int x, int y) { return rgb.data() + (size_t(y) * size_t(width) + size_t(x)) * 3; }
  const uint8_t* pixel(int x, int y) const {
    return rgb.data() + (size_t(y) * size_t(width) + size_t(x)) * 3;
  }
};

// Writes an 8-bit RGB PNG. Throws RuntimeError naming the path on failure.
void writePng(const std::string& path, const Image& image);
// Reads a PNG (any bit depth / colour type is converted to 8-bit RGB). Throws InputError naming the path.
Image readPng(const std::string& path);

struct ImageDifference {
  double rmse = 0;  // root mean square difference over all channels, in 8-bit units
  double psnr = 0;  // 20 log10(255 / rmse) in dB; +infinity for identical images
  int max_abs = 0;  // largest channel difference
  double mean_abs = 0;
};
// Throws InputError if the sizes differ.
ImageDifference compareImages(const Image& a, const Image& b);
// |a - b| per channel, scaled by `gain` and clamped, for looking at.
Image differenceImage(const Image& a, const Image& b, double gain = 4.0);

}  // namespace tessera
