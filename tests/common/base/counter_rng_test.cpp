#include "common/base/counter_rng.h"

#include <set>

#include "support/catch.h"

using namespace tessera;

TEST_CASE("Philox4x32-10 matches the Random123 known-answer vectors") {
  // Known-answer tests from Random123's kat_vectors (philox4x32 10 rounds).
  CHECK(philox4x32({0, 0, 0, 0}, {0, 0}) ==
        std::array<uint32_t, 4>{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u});
  CHECK(philox4x32({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu}) ==
        std::array<uint32_t, 4>{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu});
  CHECK(philox4x32({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u}) ==
        std::array<uint32_t, 4>{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u});
}

TEST_CASE("a cell's random stream depends only on seed, cell and repetition") {
  CellRandom a(7, 123456789012ull, 3), b(7, 123456789012ull, 3);
  for (int i = 0; i < 100; ++i) CHECK(a.uniform() == b.uniform());
  CellRandom other_cell(7, 123456789013ull, 3), other_rep(7, 123456789012ull, 4),
      other_seed(8, 123456789012ull, 3);
  CellRandom ref(7, 123456789012ull, 3);
  const double r = ref.uniform();
  CHECK(other_cell.uniform() != r);
  CHECK(other_rep.uniform() != r);
  CHECK(other_seed.uniform() != r);
}

TEST_CASE("uniforms lie in the open unit interval and have mean one half") {
  CellRandom rng(1, 2, 0);
  double sum = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    REQUIRE(u > 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  // Standard error of the mean is sqrt(1/12 / n); 5 sigma: false-alarm rate below 1e-6.
  CHECK(std::abs(sum / n - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
}
