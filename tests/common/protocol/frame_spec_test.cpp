// The frame spec broadcast: bit-exact round trips and rejection of malformed messages
// (common/frame_spec.cpp).
#include "common/protocol/frame_spec.h"

#include "support/catch.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/protocol/message_kind.h"
#include "common/protocol/wire.h"

using namespace tessera;

namespace {

bool sameBits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}
bool sameBits(const glm::dvec3& a, const glm::dvec3& b) {
  return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z);
}

void requireIdentical(const FrameSpec& a, const FrameSpec& b) {
  CHECK(a.frame_id == b.frame_id);
  CHECK(a.quit == b.quit);
  CHECK(sameBits(a.camera.eye, b.camera.eye));
  CHECK(sameBits(a.camera.center, b.camera.center));
  CHECK(sameBits(a.camera.up, b.camera.up));
  CHECK(sameBits(a.camera.fovy_deg, b.camera.fovy_deg));
  CHECK(a.camera.orthographic == b.camera.orthographic);
  CHECK(sameBits(a.camera.ortho_height, b.camera.ortho_height));
  CHECK(sameBits(a.camera.near_dist, b.camera.near_dist));
  CHECK(a.tf.name == b.tf.name);
  CHECK(a.tf.relative == b.tf.relative);
  CHECK(sameBits(a.tf.dt, b.tf.dt));
  REQUIRE(a.tf.background.has_value() == b.tf.background.has_value());
  if (a.tf.background) CHECK(sameBits(*a.tf.background, *b.tf.background));
  REQUIRE(a.tf.color.size() == b.tf.color.size());
  for (size_t i = 0; i < a.tf.color.size(); ++i) {
    CHECK(sameBits(a.tf.color[i].s, b.tf.color[i].s));
    CHECK(sameBits(a.tf.color[i].rgb, b.tf.color[i].rgb));
  }
  REQUIRE(a.tf.opacity.size() == b.tf.opacity.size());
  for (size_t i = 0; i < a.tf.opacity.size(); ++i) {
    CHECK(sameBits(a.tf.opacity[i].s, b.tf.opacity[i].s));
    CHECK(sameBits(a.tf.opacity[i].alpha, b.tf.opacity[i].alpha));
  }
  CHECK(a.field == b.field);
  CHECK(a.level == b.level);
  CHECK(a.repetitions == b.repetitions);
  CHECK(a.seed == b.seed);
  CHECK(sameBits(a.dt, b.dt));
  CHECK(sameBits(a.background, b.background));
  CHECK(a.tiles_dir == b.tiles_dir);
  CHECK(a.first_repetition == b.first_repetition);
  CHECK(a.accumulate == b.accumulate);
  CHECK(sameBits(a.preview_scale, b.preview_scale));
  CHECK(a.track_noise == b.track_noise);
  CHECK(a.count == b.count);
}

// Values whose decimal printing would lose bits: a text format would not round-trip these.
FrameSpec awkwardSpec() {
  FrameSpec s;
  s.frame_id = 0xfedcba9876543210ull;
  s.camera.eye = {0.1, -0.0, 1e7 + 1.0 / 3.0};
  s.camera.center = {std::nextafter(1.0, 2.0), 5e-324, -1e308};
  s.camera.up = {0, 1.0 / 3.0, std::sqrt(2.0)};
  s.camera.fovy_deg = 33.333333333333336;
  s.camera.ortho_height = 2.5e-9;
  s.camera.near_dist = 1e-300;
  s.tf.name = "airflow pressure \xe2\x80\x94 ünïcode";
  s.tf.relative = false;
  s.tf.dt = 0.0123456789012345678;
  s.tf.background = glm::dvec3{0.2, 0.3, 0.4};
  s.tf.color = {{-1.5, {0, 0.5, 1}}, {0.7, {1.0 / 7.0, 2.0 / 7.0, 3.0 / 7.0}}, {12345.678, {1, 1, 1}}};
  s.tf.opacity = {{-1.5, 0}, {0.7, 0.7}, {0.7, 0.9999999999999999}, {12345.678, 1}};
  s.field = "rho";
  s.level = 16;
  s.repetitions = 10000;
  s.seed = 0xffffffffffffffffull;
  s.dt = 0.1 + 0.2;
  s.background = {1.0 / 255.0, 0.5, 1};
  s.tiles_dir = "out/tiles/0042";
  s.first_repetition = 12;
  s.accumulate = true;
  s.preview_scale = 1.0 / 3.0;
  s.track_noise = true;
  s.count = CountMode::Paper;
  return s;
}

}  // namespace

TEST_CASE("A frame spec round-trips bit for bit") {
  SECTION("perspective camera, data-unit TF with background") {
    const FrameSpec s = awkwardSpec();
    requireIdentical(s, decodeFrameSpec(encodeFrameSpec(s)));
  }
  SECTION("orthographic camera, relative TF without background, quit") {
    FrameSpec s = awkwardSpec();
    s.quit = true;
    s.camera.orthographic = true;
    s.tf.relative = true;
    s.tf.background.reset();
    s.tf.name.clear();
    s.field.clear();
    requireIdentical(s, decodeFrameSpec(encodeFrameSpec(s)));
  }
  SECTION("a default spec") {
    const FrameSpec s;
    requireIdentical(s, decodeFrameSpec(encodeFrameSpec(s)));
  }
}

TEST_CASE("A decoded frame spec evaluates its transfer function like the original") {
  const FrameSpec s = awkwardSpec();
  const FrameSpec d = decodeFrameSpec(encodeFrameSpec(s));
  for (const double v : {-2.0, 0.0, 0.7, 100.0, 20000.0}) {
    CHECK(sameBits(s.tf.alphaAt(v), d.tf.alphaAt(v)));
    CHECK(sameBits(s.tf.colorAt(v), d.tf.colorAt(v)));
  }
}

TEST_CASE("A truncated frame spec is rejected at every length") {
  const auto bytes = encodeFrameSpec(awkwardSpec());
  for (size_t n = 0; n < bytes.size(); ++n) {
    INFO("prefix of " << n << " of " << bytes.size() << " bytes");
    CHECK_THROWS_WITH(decodeFrameSpec(std::span<const uint8_t>(bytes.data(), n)),
                      Catch::Contains("malformed frame spec message"));
  }
}

TEST_CASE("A frame spec with trailing bytes is rejected") {
  auto bytes = encodeFrameSpec(awkwardSpec());
  bytes.push_back(0);
  CHECK_THROWS_WITH(decodeFrameSpec(bytes),
                    Catch::Contains("frame spec") && Catch::Contains("1 trailing bytes"));
}

TEST_CASE("A frame spec with impossible values is rejected") {
  SECTION("a flag byte that is neither 0 nor 1") {
    auto bytes = encodeFrameSpec(FrameSpec{});
    bytes[9] = 2;  // the quit flag follows the kind byte and the frame id
    CHECK_THROWS_WITH(decodeFrameSpec(bytes),
                      Catch::Contains("quit flag") && Catch::Contains("expected 0 or 1"));
  }
  SECTION("a point count larger than the message") {
    FrameSpec s;
    s.tf.color.clear();
    s.tf.opacity.clear();
    auto bytes = encodeFrameSpec(s);
    // Layout: kind 1, frame id 8, quit 1, camera 3*24 + 8 + 1 + 8 + 8, name length 4 (empty), relative 1,
    // dt 8, background flag 1, then the colour point count.
    const size_t at = 1 + 8 + 1 + 72 + 8 + 1 + 8 + 8 + 4 + 1 + 8 + 1;
    REQUIRE(bytes[at] == 0);
    for (int i = 0; i < 4; ++i) bytes[at + i] = 0xff;
    CHECK_THROWS_WITH(decodeFrameSpec(bytes), Catch::Contains("colour point count"));
  }
  SECTION("no repetitions unless accumulating") {
    FrameSpec s;
    s.accumulate = true;
    s.repetitions = 0;
    s.first_repetition = 7;
    const FrameSpec d = decodeFrameSpec(encodeFrameSpec(s));
    CHECK(d.repetitions == 0);
    CHECK(d.first_repetition == 7);
    CHECK(d.accumulate);
    auto bytes = encodeFrameSpec(s);
    const size_t at = bytes.size() - (1 + 8 + 8 + 24 + 4 + 8 + 1 + 1);  // the accumulate flag
    REQUIRE(bytes[at] == 1);
    bytes[at] = 0;
    CHECK_THROWS_WITH(decodeFrameSpec(bytes),
                      Catch::Contains("repetition count") && Catch::Contains("at least 1"));
  }
  SECTION("a preview scale outside [0, 1]") {
    auto bytes = encodeFrameSpec(FrameSpec{});
    const double two = 2.0;
    std::memcpy(bytes.data() + bytes.size() - 10, &two, 8);
    CHECK_THROWS_WITH(decodeFrameSpec(bytes), Catch::Contains("preview scale"));
  }
  SECTION("another message kind") {
    auto bytes = encodeFrameSpec(FrameSpec{});
    bytes[0] = uint8_t(MessageKind::Swap);
    CHECK_THROWS_WITH(decodeFrameSpec(bytes), Catch::Contains("kind byte is 4 (swap), expected 9"));
  }
  SECTION("a sub-pixel level below 1") {
    FrameSpec s;
    auto bytes = encodeFrameSpec(s);
    // level i32, repetitions i32, first repetition i32, accumulate u8, seed u64, dt f64, background
    // 3 x f64, the tiles directory (length 4, empty) and the preview scale f64 end the message.
    const size_t at = bytes.size() - (4 + 4 + 4 + 1 + 8 + 8 + 24 + 4 + 8 + 1 + 1);
    REQUIRE(bytes[at] == 1);
    bytes[at] = 0;
    CHECK_THROWS_WITH(decodeFrameSpec(bytes),
                      Catch::Contains("sub-pixel level") && Catch::Contains("at least 1"));
  }
}
