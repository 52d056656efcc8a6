// PNG input/output and image comparison.
#include "common/model/image.h"

#include "support/catch.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <png.h>

#include "common/base/error.h"
#include "tests/support/test_paths.h"

using Catch::Matchers::Contains;
using tessera::Image;

namespace {

std::string outPath(const std::string& name) {
  const std::filesystem::path dir = tessera::test::binaryPath("test_output/image_test");
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// A pattern that uses every byte value and differs between channels and rows.
Image pattern(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<uint8_t>(x * 7 + y * 13);
      p[1] = static_cast<uint8_t>(x * y + 3);
      p[2] = static_cast<uint8_t>(255 - x - 2 * y);
    }
  return img;
}

// Writes `pixels` (row-major, `channels` bytes per pixel) with libpng's simplified API, as the
// colour type `format` (PNG_FORMAT_GRAY, PNG_FORMAT_RGBA, ...), to test reading foreign PNGs.
void writeForeignPng(const std::string& path, int w, int h, uint32_t format,
                     const std::vector<uint8_t>& pixels) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = format;
  REQUIRE(png_image_write_to_file(&image, path.c_str(), 0, pixels.data(), 0, nullptr) != 0);
}

std::vector<char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const std::string& path, const char* data, size_t n) {
  std::ofstream(path, std::ios::binary).write(data, static_cast<std::streamsize>(n));
}

}  // namespace

TEST_CASE("A PNG written and read back is bit-exact", "[image][png]") {
  const Image img = pattern(37, 23);  // odd sizes catch stride mistakes
  const std::string path = outPath("round_trip.png");
  tessera::writePng(path, img);
  const Image back = tessera::readPng(path);
  CHECK(back.width == 37);
  CHECK(back.height == 23);
  CHECK(back.rgb == img.rgb);
}

TEST_CASE("A gray PNG is read as RGB with equal channels", "[image][png]") {
  const int w = 5, h = 3;
  std::vector<uint8_t> gray(w * h);
  for (size_t i = 0; i < gray.size(); ++i) gray[i] = static_cast<uint8_t>(i * 17);
  const std::string path = outPath("gray.png");
  writeForeignPng(path, w, h, PNG_FORMAT_GRAY, gray);
  const Image img = tessera::readPng(path);
  REQUIRE(img.width == w);
  REQUIRE(img.height == h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t v = gray[size_t(y) * w + x];
      CHECK(img.pixel(x, y)[0] == v);
      CHECK(img.pixel(x, y)[1] == v);
      CHECK(img.pixel(x, y)[2] == v);
    }
}

TEST_CASE("An RGBA PNG is read as RGB with the alpha channel dropped", "[image][png]") {
  const int w = 4, h = 2;
  std::vector<uint8_t> rgba(w * h * 4);
  for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = static_cast<uint8_t>(i * 9 + 1);
  const std::string path = outPath("rgba.png");
  writeForeignPng(path, w, h, PNG_FORMAT_RGBA, rgba);
  const Image img = tessera::readPng(path);
  REQUIRE(img.width == w);
  REQUIRE(img.height == h);
  for (size_t p = 0; p < size_t(w * h); ++p)
    for (int c = 0; c < 3; ++c) CHECK(img.rgb[p * 3 + c] == rgba[p * 4 + c]);
}

TEST_CASE("A 16-bit PNG is read as 8-bit RGB keeping the high byte", "[image][png]") {
  const int w = 3, h = 1;
  const std::vector<png_uint_16> gray16 = {0x0000, 0x12ff, 0xff01};
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = w;
  image.height = h;
  image.format = PNG_FORMAT_LINEAR_Y;  // 16-bit gray, written without conversion
  const std::string path = outPath("gray16.png");
  REQUIRE(png_image_write_to_file(&image, path.c_str(), 0, gray16.data(), 0, nullptr) != 0);
  const Image img = tessera::readPng(path);
  REQUIRE(img.width == w);
  CHECK(img.pixel(0, 0)[0] == 0x00);
  CHECK(img.pixel(1, 0)[1] == 0x12);
  CHECK(img.pixel(2, 0)[2] == 0xff);
}

TEST_CASE("A palette PNG is read as RGB", "[image][png]") {
  // The simplified API writes a colour-mapped PNG from an index image plus a colour map.
  const int w = 3, h = 2;
  const std::vector<uint8_t> index = {0, 1, 2, 2, 1, 0};
  const std::vector<uint8_t> colormap = {255, 0, 0, 0, 255, 0, 0, 0, 255};
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = w;
  image.height = h;
  image.format = PNG_FORMAT_RGB_COLORMAP;
  image.colormap_entries = 3;
  const std::string path = outPath("palette.png");
  REQUIRE(png_image_write_to_file(&image, path.c_str(), 0, index.data(), 0, colormap.data()) != 0);
  const Image img = tessera::readPng(path);
  REQUIRE(img.width == w);
  CHECK(img.pixel(0, 0)[0] == 255);
  CHECK(img.pixel(1, 0)[1] == 255);
  CHECK(img.pixel(2, 0)[2] == 255);
  CHECK(img.pixel(0, 1)[2] == 255);
}

TEST_CASE("A truncated PNG is an InputError naming the file", "[image][png]") {
  const std::string good = outPath("for_truncation.png");
  tessera::writePng(good, pattern(64, 64));
  const std::vector<char> bytes = readBytes(good);
  REQUIRE(bytes.size() > 100);

  SECTION("cut in the pixel data") {
    const std::string path = outPath("truncated.png");
    writeBytes(path, bytes.data(), bytes.size() / 2);
    CHECK_THROWS_AS(tessera::readPng(path), tessera::InputError);
    CHECK_THROWS_WITH(tessera::readPng(path), Contains(path) && Contains("truncated"));
  }
  SECTION("cut before the end chunk") {
    const std::string path = outPath("no_iend.png");
    writeBytes(path, bytes.data(), bytes.size() - 12);
    CHECK_THROWS_WITH(tessera::readPng(path), Contains(path) && Contains("PNG"));
  }
  SECTION("cut inside the signature") {
    const std::string path = outPath("four_bytes.png");
    writeBytes(path, bytes.data(), 4);
    CHECK_THROWS_WITH(tessera::readPng(path), Contains(path) && Contains("not a PNG"));
  }
  SECTION("empty") {
    const std::string path = outPath("empty.png");
    writeBytes(path, bytes.data(), 0);
    CHECK_THROWS_WITH(tessera::readPng(path), Contains(path) && Contains("empty"));
  }
}

TEST_CASE("Reading a missing file or writing into a missing directory names the path", "[image][png]") {
  CHECK_THROWS_AS(tessera::readPng("no/such/image.png"), tessera::InputError);
  CHECK_THROWS_WITH(tessera::readPng("no/such/image.png"), Contains("no/such/image.png"));
  CHECK_THROWS_AS(tessera::writePng("no/such/dir/out.png", pattern(2, 2)), tessera::RuntimeError);
  CHECK_THROWS_WITH(tessera::writePng("no/such/dir/out.png", pattern(2, 2)), Contains("no/such/dir/out.png"));
}

TEST_CASE("One channel of one pixel off by 10 gives the exact RMSE, PSNR, max and mean", "[image][compare]") {
  const Image a = pattern(4, 3);
  Image b = a;
  b.pixel(2, 1)[1] = static_cast<uint8_t>(a.pixel(2, 1)[1] + 10);
  const tessera::ImageDifference d = tessera::compareImages(a, b);
  const double n = 4 * 3 * 3;
  CHECK(d.rmse == Approx(std::sqrt(100.0 / n)).epsilon(1e-12));
  CHECK(d.psnr == Approx(20.0 * std::log10(255.0 / std::sqrt(100.0 / n))).epsilon(1e-12));
  CHECK(d.max_abs == 10);
  CHECK(d.mean_abs == Approx(10.0 / n).epsilon(1e-12));
}

TEST_CASE("Identical images have zero error and infinite PSNR", "[image][compare]") {
  const Image a = pattern(8, 8);
  const tessera::ImageDifference d = tessera::compareImages(a, a);
  CHECK(d.rmse == 0.0);
  CHECK(d.max_abs == 0);
  CHECK(d.mean_abs == 0.0);
  CHECK(d.psnr == std::numeric_limits<double>::infinity());
}

TEST_CASE("Comparing images of different sizes is an InputError giving both sizes", "[image][compare]") {
  CHECK_THROWS_WITH(tessera::compareImages(pattern(4, 3), pattern(3, 4)), Contains("4x3") && Contains("3x4"));
  CHECK_THROWS_AS(tessera::differenceImage(pattern(4, 3), pattern(3, 4)), tessera::InputError);
}

TEST_CASE("The difference image is |a - b| times the gain, clamped to 255", "[image][compare]") {
  Image a(2, 1), b(2, 1);
  a.pixel(0, 0)[0] = 100;
  b.pixel(0, 0)[0] = 90;  // difference 10
  a.pixel(1, 0)[2] = 0;
  b.pixel(1, 0)[2] = 200;  // difference 200, clamped when amplified
  const Image d4 = tessera::differenceImage(a, b, 4.0);
  CHECK(d4.pixel(0, 0)[0] == 40);
  CHECK(d4.pixel(0, 0)[1] == 0);
  CHECK(d4.pixel(1, 0)[2] == 255);
  const Image d1 = tessera::differenceImage(a, b, 1.0);
  CHECK(d1.pixel(1, 0)[2] == 200);
}

// Found by fuzzing PNG input (tests/fuzz/fuzz_png.cpp, docs/ROBUSTNESS.md): the header's size was
// allocated before any pixel was read, so a few hundred bytes claiming 100000 x 100000 pixels made
// `tessera compare` ask for 30 GB.
TEST_CASE("A PNG header claiming more pixels than its file can hold is an InputError", "[image][png]") {
  const std::string good = outPath("for_header.png");
  tessera::writePng(good, pattern(8, 8));
  std::vector<char> bytes = readBytes(good);
  // IHDR: length at 8, type at 12, width and height (big-endian) at 16 and 20, CRC of type + data at 29.
  REQUIRE(std::string(bytes.data() + 12, 4) == "IHDR");
  for (int at : {16, 20}) {
    const uint32_t v = 100000;
    for (int i = 0; i < 4; ++i) bytes[size_t(at + i)] = char((v >> (24 - 8 * i)) & 0xff);
  }
  uint32_t crc = 0xffffffffu;
  for (int i = 12; i < 29; ++i) {
    crc ^= uint8_t(bytes[size_t(i)]);
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  crc ^= 0xffffffffu;
  for (int i = 0; i < 4; ++i) bytes[size_t(29 + i)] = char((crc >> (24 - 8 * i)) & 0xff);
  const std::string path = outPath("lying_header.png");
  writeBytes(path, bytes.data(), bytes.size());
  CHECK_THROWS_WITH(tessera::readPng(path),
                    Contains(path) && Contains("100000x100000 pixels cannot be stored"));

  // An honest image that deflate shrinks a thousandfold still reads.
  const std::string flat = outPath("flat.png");
  writeForeignPng(flat, 3000, 3000, PNG_FORMAT_GRAY, std::vector<uint8_t>(size_t(3000) * 3000, 7));
  REQUIRE(std::filesystem::file_size(flat) < 20000);
  const Image image = tessera::readPng(flat);
  CHECK(image.width == 3000);
  CHECK(image.rgb[size_t(3000) * 3000 * 3 - 1] == 7);
}
