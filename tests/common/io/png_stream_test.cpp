// Pre-compressed PNG data: rows filtered, cut into pieces deflated on their own, joined by the
// writer, read back by libpng as the very image.
#include "common/io/png_stream.h"

#include "tests/support/catch.h"

#include <fstream>
#include <random>

#include "common/base/error.h"
#include "common/model/image.h"
#include "tests/support/test_paths.h"

using namespace tessera;

TEST_CASE("segments deflated apart and joined in row order read back as the image") {
  std::mt19937 rng(3);
  for (auto [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {37, 23}, {300, 97}}) {
    INFO(w << "x" << h);
    Image image(w, h);
    // Smooth with noise, so the up filter has something to do.
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
          image.pixel(x, y)[c] = uint8_t((x * 3 + y * 5 + c * 40) % 256 + rng() % 4);
    const std::string path = test::binaryPath("test-output/png_stream.png");
    {
      PngStreamWriter writer(path, w, h);
      RowDeflater deflater;
      std::vector<uint8_t> filtered(size_t(w) * 3), out;
      for (int y = 0; y < h; ++y) {
        const PngFilter f = y % 3 == 0 ? PngFilter::None : PngFilter::Up;
        const uint8_t type = uint8_t(f);
        out.clear();
        uint32_t a = deflater.deflate(&type, 1, out);
        writer.append(out.data(), out.size(), a, 1);
        filterRow(f, image.pixel(0, y), y ? image.pixel(0, y - 1) : nullptr, filtered.size(),
                  filtered.data());
        // The row in three pieces (the wall's tiles side by side), each deflated on its own.
        const size_t cut1 = filtered.size() / 3, cut2 = 2 * filtered.size() / 3;
        for (auto [a0, a1] : {std::pair{size_t(0), cut1}, {cut1, cut2}, {cut2, filtered.size()}}) {
          out.clear();
          a = deflater.deflate(filtered.data() + a0, a1 - a0, out);
          writer.append(out.data(), out.size(), a, a1 - a0);
        }
      }
      writer.finish();
    }
    const Image back = readPng(path);
    REQUIRE(back.width == w);
    REQUIRE(back.height == h);
    CHECK(back.rgb == image.rgb);
  }
}

TEST_CASE("an incomplete stream is refused and leaves no file behind") {
  const std::string path = test::binaryPath("test-output/png_stream_short.png");
  {
    PngStreamWriter writer(path, 4, 4);
    RowDeflater deflater;
    std::vector<uint8_t> out;
    const uint8_t row[13] = {0};
    const uint32_t a = deflater.deflate(row, 13, out);
    writer.append(out.data(), out.size(), a, 13);
    CHECK_THROWS_WITH(writer.finish(), Catch::Contains("PNG incomplete"));
  }
  CHECK(!std::ifstream(path).good());
}
