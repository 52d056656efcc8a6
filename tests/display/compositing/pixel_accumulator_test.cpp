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

TEST_CASE("the mean's rounding by a reciprocal is the integer division's, up to the largest total") {
  const auto exact = [](uint64_t sum, uint64_t total) { return uint8_t((2 * sum + total) / (2 * total)); };
  std::mt19937_64 rng(11);
  for (const uint64_t total : {uint64_t(1), uint64_t(2), uint64_t(3), uint64_t(4), uint64_t(7), uint64_t(16),
                               uint64_t(255), uint64_t(1000), uint64_t(65535), uint64_t(1) << 20,
                               (uint64_t(1) << 24) + 1, kMaxSamplesPerPixel - 1, kMaxSamplesPerPixel}) {
    INFO("total " << total);
    const MeanRounding round(total);
    std::vector<uint64_t> sums = {0, 255 * total};
    for (uint64_t s = 0; s <= std::min<uint64_t>(255 * total, 5000); ++s) sums.push_back(s);
    // Around every rounding boundary (k + 1/2) total and every exact multiple k total.
    for (uint64_t k = 0; k <= 255; ++k)
      for (const uint64_t base : {k * total + total / 2, k * total})
        for (int d = -2; d <= 2; ++d)
          if (int64_t(base) + d >= 0 && base + uint64_t(int64_t(d)) <= 255 * total)
            sums.push_back(base + uint64_t(int64_t(d)));
    std::uniform_int_distribution<uint64_t> any(0, 255 * total);
    for (int i = 0; i < 2000; ++i) sums.push_back(any(rng));
    int wrong = 0;
    for (const uint64_t s : sums) wrong += round(s) != exact(s, total);
    CHECK(wrong == 0);
  }
  // Every total up to 2000 at its exact halves, where the quotient is an integer k and a product that
  // rounds below it would floor to k - 1 (total 98 = 7^2 x 2 does without the 2^-30).
  int wrong = 0;
  for (uint64_t total = 2; total <= 2000; total += 2) {
    const MeanRounding round(total);
    for (uint64_t k = 1; k <= 255; ++k) {
      const uint64_t s = (2 * k - 1) * (total / 2);
      wrong += round(s) != exact(s, total) || round(s - 1) != exact(s - 1, total);
    }
  }
  CHECK(wrong == 0);
}

TEST_CASE("resolve is each pixel's mean over its L^2 R samples, background included, rounded to nearest") {
  const uint32_t bg = 0x80ff01;
  const int bgc[3] = {0x80, 0xff, 0x01};
  for (int level : {1, 2, 3}) {
    for (int reps : {1, 2, 5}) {
      INFO("L = " << level << ", R = " << reps);
      std::mt19937 rng(uint32_t(level * 10 + reps));
      PixelAccumulator acc(0, 0, 5, 4, level);
      std::vector<Repetition> all;
      for (int r = 0; r < reps; ++r) {
        all.push_back(randomRepetition(rng, level, 0.6));
        acc.add(bufferOf(all.back(), level));
      }
      const Image img = acc.resolve(bg);
      const uint64_t total = uint64_t(level * level * reps);
      int wrong = 0;
      for (int py = 0; py < 4; ++py)
        for (int px = 0; px < 5; ++px)
          for (int c = 0; c < 3; ++c) {
            uint64_t sum = 0;
            for (const Repetition& r : all)
              for (int sy = 0; sy < level; ++sy)
                for (int sx = 0; sx < level; ++sx) {
                  const Subpixel& s = r.subpixels[size_t((py * level + sy) * 5 * level + px * level + sx)];
                  sum +=
                      s.depth == SubpixelBuffer::kEmpty ? uint64_t(bgc[c]) : (s.rgb >> (16 - 8 * c)) & 0xff;
                }
            wrong += img.pixel(px, py)[c] != uint8_t((2 * sum + total) / (2 * total));
          }
      CHECK(wrong == 0);
    }
  }
}

TEST_CASE("an accumulator started over, and an image resolved into old memory, are as if new") {
  for (const bool tracked : {false, true}) {
    INFO((tracked ? "noise tracked" : "no noise tracking"));
    const std::optional<uint32_t> noise = tracked ? std::optional<uint32_t>(0x102030) : std::nullopt;
    std::mt19937 rng(tracked ? 21 : 22);
    PixelAccumulator reused(0, 0, 5, 4, 2, noise), fresh(0, 0, 5, 4, 2, noise);
    CHECK(reused.matches(2, noise));
    CHECK(!reused.matches(3, noise));
    CHECK(!reused.matches(2, tracked ? std::nullopt : std::optional<uint32_t>(0)));
    for (int r = 0; r < 3; ++r) reused.add(bufferOf(randomRepetition(rng, 2, 0.8), 2));
    reused.restart();
    CHECK(reused.repetitions() == 0);
    for (int r = 0; r < 4; ++r) {
      const Repetition rep = randomRepetition(rng, 2, 0.4);
      reused.add(bufferOf(rep, 2));
      fresh.add(bufferOf(rep, 2));
    }
    CHECK(reused.repetitions() == 4);
    Image into(7, 9);  // another size, other content
    std::fill(into.rgb.begin(), into.rgb.end(), uint8_t(77));
    reused.resolve(0x405060, into);
    const Image expected = fresh.resolve(0x405060);
    CHECK(into.width == expected.width);
    CHECK(into.height == expected.height);
    CHECK(into.rgb == expected.rgb);
    if (tracked) {
      REQUIRE(reused.noise());
      REQUIRE(fresh.noise());
      CHECK(reused.noise()->sum_squared_error == fresh.noise()->sum_squared_error);
    }
  }
}
