#include "compute/projection/tile_router.h"

#include "support/catch.h"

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
