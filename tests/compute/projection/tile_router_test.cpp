#include "compute/projection/tile_router.h"

#include "support/catch.h"

#include <random>
#include <vector>

#include "compute/projection/projector.h"

#include "wallconfig/wall_config.h"

using namespace tessera;

namespace {

// An orthographic camera over the canvas such that the point (x, y, 0) projects to canvas pixel
// (x, height - y):
// a particle's canvas position can be placed exactly on a tile or bezel edge.
Camera pixelCamera(int width, int height) {
  Camera c;
  c.eye = {width / 2.0, height / 2.0, 10.0};
  c.center = {width / 2.0, height / 2.0, 0.0};
  c.up = {0, 1, 0};  // canvas y = height - y: the rows used here are symmetric
  c.orthographic = true;
  c.ortho_height = height;
  return c;
}

TransferFunction white() {
  TransferFunction tf;
  tf.relative = false;
  tf.color = {{0.0, {1, 1, 1}}};
  tf.opacity = {{0.0, 0.5}};
  return tf;
}

}  // namespace

TEST_CASE("particles exactly on tile and bezel edges land in exactly one tile or none") {
  // Two tiles of 10 x 6 pixels with a 3-pixel mullion: tile 0 is x in [0, 10), tile 1 is [13, 23).
  const wall::WallConfig cfg = wall::parseWallConfig(
      R"({"grid": {"columns": 2, "rows": 1, "tile_width": 10, "tile_height": 6, "bezel_x": 3, "bezel_y": 0},
          "windows": {"mode": "none"}})",
      "edges.json");
  const wall::TileLayout layout(cfg);
  const int L = 2;
  const View view(pixelCamera(23, 6), 23, 6, Bounds{});
  const TransferFunction tf = white();
  struct Case {
    double x;
    int tile;  // -1: hidden
  };
  // Half-open edges at sub-pixel resolution: x = 10 is the first bezel sub-pixel, x = 13 tile 1's first.
  for (const Case& k : {Case{0.0, 0}, Case{9.75, 0}, Case{9.999, 0}, Case{10.0, -1}, Case{12.5, -1},
                        Case{12.999, -1}, Case{13.0, 1}, Case{22.75, 1}, Case{23.0, -1}, Case{-0.001, -1}}) {
    INFO("x = " << k.x);
    TileRouter router(view, L, tf, layout);
    router.route(Particle{{k.x, 3.0, 0.0}, 0.0});
    int hits = 0, tile = -1;
    router.drain([&](int t, const SubpixelBuffer& b) {
      hits += int(b.activeCount());
      tile = t;
    });
    CHECK(hits == (k.tile >= 0 ? 1 : 0));
    CHECK(tile == k.tile);
  }
}

TEST_CASE("tiles a rank does not touch get no buffer and no memory") {
  const wall::WallConfig cfg = wall::parseWallConfig(
      R"({"grid": {"columns": 3, "rows": 1, "tile_width": 64, "tile_height": 64, "bezel_x": 0, "bezel_y": 0},
          "windows": {"mode": "none"}})",
      "three.json");
  const wall::TileLayout layout(cfg);
  const View view(pixelCamera(192, 64), 192, 64, Bounds{});
  const TransferFunction tf = white();
  TileRouter router(view, 4, tf, layout);
  CHECK(router.memoryBytes() == 0);
  for (int i = 0; i < 100; ++i)
    router.route(Particle{{70.0 + i * 0.5, 10.0 + i * 0.3, 0.0}, 0.0});  // all in tile 1
  std::vector<int> drained;
  router.drain([&](int t, const SubpixelBuffer&) { drained.push_back(t); });
  CHECK(drained == std::vector<int>{1});
}

TEST_CASE("a batch routed with prefetching leaves what one projector's depth test leaves, tile by tile") {
  // Two 40 x 30 tiles with a 5-pixel mullion; 5000 particles, many on few sub-pixels (the depth test
  // decides), some off the canvas, in the mullion or behind the near plane, routed as one batch (78
  // rounds of 64 and a remainder). Reference: Projector::project into one canvas-wide buffer.
  const wall::WallConfig cfg = wall::parseWallConfig(
      R"({"grid": {"columns": 2, "rows": 1, "tile_width": 40, "tile_height": 30, "bezel_x": 5, "bezel_y": 0},
          "windows": {"mode": "none"}})",
      "batch.json");
  const wall::TileLayout layout(cfg);
  const int L = 3;
  const View view(pixelCamera(85, 30), 85, 30, Bounds{});
  TransferFunction tf = white();
  tf.color = {{0.0, {1, 0, 0}}, {1.0, {0, 0, 1}}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-5, 90), y(-3, 33), z(-5, 12), s(0, 1);
  std::vector<Particle> particles;
  for (int i = 0; i < 5000; ++i) {
    // Every fourth on a 2 x 2 pixel patch in each tile, to make sub-pixels compete.
    const bool crowd = i % 4 == 0;
    const double px = crowd ? (i % 8 == 0 ? 20.0 : 60.0) + 2 * s(rng) : x(rng);
    particles.push_back({{px, crowd ? 15.0 + 2 * s(rng) : y(rng), z(rng)}, s(rng)});
  }
  TileRouter router(view, L, tf, layout);
  router.route(particles);
  const Projector projector(view, L, tf);
  SubpixelBuffer canvas(0, 0, 85 * L, 30 * L);
  for (const Particle& p : particles) projector.project(p, canvas);

  std::vector<uint64_t> in_tile(2, 0);
  canvas.forEachActive([&](int64_t sx, int64_t, const Subpixel&) {
    const int64_t px = sx / L;
    if (px < 40) ++in_tile[0];
    if (px >= 45) ++in_tile[1];
  });
  REQUIRE(in_tile[0] > 100);
  REQUIRE(in_tile[1] > 100);
  int drained = 0;
  router.drain([&](int t, const SubpixelBuffer& b) {
    ++drained;
    CHECK(b.activeCount() == in_tile[size_t(t)]);
    bool same = true;
    b.forEachActive([&](int64_t lx, int64_t ly, const Subpixel& v) {
      const Subpixel ref = canvas.at(lx + b.x0(), ly + b.y0());
      same = same && ref.depth == v.depth && ref.rgb == v.rgb;
    });
    CHECK(same);
  });
  CHECK(drained == 2);
}
