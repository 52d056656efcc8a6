// Strip-by-strip PNG writing: bit-exact against the whole image, row-count errors, wide rows, and a
// poster whose peak memory stays at the size of one strip.
#include "common/io/png_strip_writer.h"

#include "support/catch.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/base/error.h"
#include "common/model/image.h"
#include "tests/support/test_paths.h"

using Catch::Matchers::Contains;
using tessera::Image;
using tessera::PngStripWriter;

namespace {

std::string outPath(const std::string& name) {
  const std::filesystem::path dir = tessera::test::binaryPath("test_output/png_strip_writer_test");
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Channel values that differ per pixel, channel and row, so swapped rows or a wrong stride show.
uint8_t patternByte(int x, int y, int c) {
  return static_cast<uint8_t>(x * (3 + c) + y * (7 + 2 * c) + ((x ^ y) >> 3) * c);
}

void fillRows(std::vector<uint8_t>& rgb, int width, int first_row, int rows) {
  rgb.resize(size_t(width) * size_t(rows) * 3);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(size_t(y) * size_t(width) + size_t(x)) * 3 + c] = patternByte(x, first_row + y, c);
}

Image pattern(int width, int height) {
  Image img(width, height);
  fillRows(img.rgb, width, 0, height);
  return img;
}

// Big-endian 32-bit integer at `offset` of a file (the IHDR width is at 16, the height at 20).
uint32_t readBigEndian32(const std::string& path, std::streamoff offset) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(offset);
  unsigned char b[4] = {0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(b), 4);
  return uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | uint32_t(b[3]);
}

// Resident set size now, in KiB (from /proc/self/statm), as the baseline for ru_maxrss growth: the
// process's earlier peak may be higher than what it holds now, and ru_maxrss never goes down.
long currentRssKib() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return pages_resident * (sysconf(_SC_PAGESIZE) / 1024);
}

long peakRssKib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;  // KiB on Linux
}

}  // namespace

TEST_CASE("Strips of varying heights make the same PNG pixels as the whole image", "[png][strip]") {
  const int width = 173, height = 211;  // odd sizes catch stride mistakes
  const Image full = pattern(width, height);
  const std::vector<int> strip_heights =
      GENERATE(std::vector<int>{211}, std::vector<int>{1, 2, 3, 50, 155}, std::vector<int>{64, 64, 64, 19},
               std::vector<int>{0, 1, 0, 210});
  const std::string path = outPath("strips.png");
  {
    PngStripWriter writer(path, width, height);
    int row = 0;
    for (int rows : strip_heights) {
      writer.writeRows(full.pixel(0, row), rows);
      row += rows;
      CHECK(writer.rowsWritten() == row);
    }
    writer.finish();
  }
  const Image back = tessera::readPng(path);
  REQUIRE(back.width == width);
  REQUIRE(back.height == height);
  CHECK(back.rgb == full.rgb);
}

TEST_CASE("Finishing before every row was written throws and leaves no file", "[png][strip]") {
  const std::string path = outPath("too_few.png");
  const Image img = pattern(16, 10);
  {
    PngStripWriter writer(path, 16, 10);
    writer.writeRows(img.pixel(0, 0), 9);
    CHECK_THROWS_WITH(writer.finish(), Contains(path) && Contains("9 of 10 rows"));
    CHECK(std::filesystem::exists(path));
  }
  CHECK_FALSE(std::filesystem::exists(path));
}

TEST_CASE("Writing more rows than the image has throws without writing them", "[png][strip]") {
  const std::string path = outPath("too_many.png");
  const Image img = pattern(16, 12);
  PngStripWriter writer(path, 16, 10);
  writer.writeRows(img.pixel(0, 0), 8);
  CHECK_THROWS_WITH(writer.writeRows(img.pixel(0, 8), 3),
                    Contains(path) && Contains("3 rows at row 8") && Contains("only 10 rows"));
  CHECK(writer.rowsWritten() == 8);
  CHECK_THROWS_AS(writer.writeRows(img.pixel(0, 8), -1), tessera::RuntimeError);
  // The rejected strip left the writer usable: the right number of rows completes the image.
  writer.writeRows(img.pixel(0, 8), 2);
  writer.finish();
  const Image back = tessera::readPng(path);
  CHECK(std::equal(back.rgb.begin(), back.rgb.end(), img.rgb.begin()));
  CHECK_THROWS_WITH(writer.writeRows(img.pixel(0, 0), 1), Contains("finished"));
}

TEST_CASE("A writer destroyed without finish removes the incomplete file", "[png][strip]") {
  const std::string path = outPath("abandoned.png");
  const Image img = pattern(8, 8);
  {
    PngStripWriter writer(path, 8, 8);
    writer.writeRows(img.pixel(0, 0), 4);
  }
  CHECK_FALSE(std::filesystem::exists(path));
}

TEST_CASE("Unwritable paths and empty sizes are errors naming the path", "[png][strip]") {
  const std::string missing_dir = outPath("no_such_dir") + "/x.png";
  CHECK_THROWS_WITH(PngStripWriter(missing_dir, 4, 4), Contains(missing_dir) && Contains("cannot open"));
  const std::string path = outPath("empty.png");
  CHECK_THROWS_WITH(PngStripWriter(path, 0, 4), Contains(path) && Contains("empty image (0x4)"));
  CHECK_THROWS_WITH(PngStripWriter(path, 4, -1), Contains(path) && Contains("empty image (4x-1)"));
}

TEST_CASE("A 16384-pixel-wide strip is written and read back exactly", "[png][strip]") {
  const int width = 16384, height = 64;
  const Image full = pattern(width, height);
  const std::string path = outPath("wide.png");
  PngStripWriter writer(path, width, height);
  writer.writeRows(full.pixel(0, 0), 40);
  writer.writeRows(full.pixel(0, 40), 24);
  writer.finish();
  const Image back = tessera::readPng(path);
  REQUIRE(back.width == width);
  REQUIRE(back.height == height);
  CHECK(back.rgb == full.rgb);
  std::filesystem::remove(path);
}

TEST_CASE("A 16384 x 16384 poster written in 256-row strips needs about one strip of memory",
          "[png][strip][memory]") {
  const int side = 16384, strip_rows = 256;
  const std::string path = outPath("poster.png");
  std::vector<uint8_t> strip;
  strip.reserve(size_t(side) * strip_rows * 3);  // 12 MiB, part of the measured growth
  const long baseline_kib = currentRssKib();
  const auto start = std::chrono::steady_clock::now();
  {
    PngStripWriter writer(path, side, side);
    for (int row = 0; row < side; row += strip_rows) {
      fillRows(strip, side, row, strip_rows);
      writer.writeRows(strip.data(), strip_rows);
    }
    writer.finish();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const long growth_kib = peakRssKib() - baseline_kib;
  const double full_image_mib = double(side) * side * 3 / (1024.0 * 1024.0);
  INFO("peak RSS growth " << double(growth_kib) / 1024.0 << " MiB (the whole image is " << full_image_mib
                          << " MiB), written in " << seconds << " s");
  CHECK(growth_kib < 40 * 1024);
  CHECK(readBigEndian32(path, 16) == uint32_t(side));
  CHECK(readBigEndian32(path, 20) == uint32_t(side));
  std::filesystem::remove(path);
}
