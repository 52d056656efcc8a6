// The pixel accumulator: the resolve of L^2 x R samples, and the noise estimate against the sample
// variance computed directly from the same repetitions.
#include "display/compositing/pixel_accumulator.h"

#include "support/catch.h"

#include <random>

using namespace tessera;

namespace {

// Random repetitions of a 5 x 4 pixel image at level L: each sub-pixel empty or a random colour.
struct Repetition {
  std::vector<Subpixel> subpixels;  // (5 L) x (4 L), row-major; depth kEmpty = empty
};

Repetition randomRepetition(std::mt19937& rng, int level, double coverage) {
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> c(0, 255);
  Repetition r;
  for (int i = 0; i < 5 * level * 4 * level; ++i)
    r.subpixels.push_back(u(rng) < coverage ? Subpixel{1.0f, uint32_t(c(rng) << 16 | c(rng) << 8 | c(rng))}
                                            : Subpixel{SubpixelBuffer::kEmpty, 0});
  return r;
}

SubpixelBuffer bufferOf(const Repetition& r, int level) {
  SubpixelBuffer b = SubpixelBuffer::forPixels(0, 0, 5, 4, level);
  for (int y = 0; y < 4 * level; ++y)
    for (int x = 0; x < 5 * level; ++x) {
      const Subpixel& s = r.subpixels[size_t(y * 5 * level + x)];
      if (s.depth != SubpixelBuffer::kEmpty) b.splat(x, y, s.depth, s.rgb);
    }
  return b;
}

}  // namespace

TEST_CASE("the noise estimate is the sample variance of every pixel's repetitions over R") {
  const uint32_t bg = 0x203040;
  for (int level : {1, 2, 3}) {
    for (double coverage : {0.0, 0.3, 1.0}) {
      INFO("L = " << level << ", coverage " << coverage);
      std::mt19937 rng(uint32_t(level * 100 + int(coverage * 10)));
      const int reps = 7;
      PixelAccumulator acc(0, 0, 5, 4, level, bg);
      std::vector<Repetition> all;
      for (int r = 0; r < reps; ++r) {
        all.push_back(randomRepetition(rng, level, coverage));
        if (coverage == 0 && r % 2)
          acc.addEmpty();  // also a repetition that the pipeline sends as nothing
        else
          acc.add(bufferOf(all.back(), level));
      }
      // Directly: each repetition's pixel value per channel, then the sample variance / R.
      double expected = 0;
      const int bgc[3] = {0x20, 0x30, 0x40};
      for (int py = 0; py < 4; ++py)
        for (int px = 0; px < 5; ++px)
          for (int c = 0; c < 3; ++c) {
            std::vector<double> values;
            for (const Repetition& r : all) {
              double sum = 0;
              for (int sy = 0; sy < level; ++sy)
                for (int sx = 0; sx < level; ++sx) {
                  const Subpixel& s = r.subpixels[size_t((py * level + sy) * 5 * level + px * level + sx)];
                  sum += s.depth == SubpixelBuffer::kEmpty ? bgc[c] : double((s.rgb >> (16 - 8 * c)) & 0xff);
                }
              values.push_back(sum / (level * level));
            }
            double mean = 0, var = 0;
            for (double v : values) mean += v / reps;
            for (double v : values) var += (v - mean) * (v - mean) / (reps - 1);
            expected += var / reps;
          }
      const auto noise = acc.noise();
      REQUIRE(noise);
      CHECK(noise->samples == 5 * 4 * 3);
      CHECK(noise->sum_squared_error == Approx(expected).margin(1e-9));
      if (coverage == 0) CHECK(noise->sum_squared_error == 0);
    }
  }
}

TEST_CASE("noise needs tracking and two repetitions, and tracking does not change the image") {
  std::mt19937 rng(5);
  PixelAccumulator plain(0, 0, 5, 4, 2), tracked(0, 0, 5, 4, 2, 0x000000);
  const Repetition r = randomRepetition(rng, 2, 0.5);
  plain.add(bufferOf(r, 2));
  tracked.add(bufferOf(r, 2));
  CHECK(!plain.noise());
  CHECK(!tracked.noise());  // one repetition: no variance yet
  const Repetition s = randomRepetition(rng, 2, 0.5);
  plain.add(bufferOf(s, 2));
  tracked.add(bufferOf(s, 2));
  CHECK(tracked.noise());
  CHECK(plain.resolve(0).rgb == tracked.resolve(0).rgb);
}
