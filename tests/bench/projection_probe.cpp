// projection_probe: projection + depth test alone, one thread, on particles kept in memory: the
// single-canvas projector (what `render` uses) and the tile router of a wall (what compute ranks use),
// on the 4x2 wall's canvas; then the routed tiles' run-length encoding (a compute rank's encode) and
// its depth-merge into empty tile buffers (a display rank's composite). Particles are spread over a box in
// front of the camera like a cell stream (consecutive particles close together), with scalars across the TF.
// Prints particles per second (median of --runs) and, run under `valgrind --tool=callgrind`, gives
// instructions per particle. Not a test: it asserts nothing (docs/BENCHMARKS.md has the figures).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "common/model/camera.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "common/protocol/tile_runs.h"
#include "compute/projection/projector.h"
#include "compute/projection/tile_router.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/wall_config.h"

using namespace tessera;
using Clock = std::chrono::steady_clock;

// Out of line, so an instruction count (callgrind --inclusive=yes) names each stage.
__attribute__((noinline)) void projectAll(const std::vector<Particle>& particles, const Projector& projector,
                                          SubpixelBuffer& buffer) {
  for (const Particle& p : particles) projector.project(p, buffer);
}
// One particle at a time, and in batches of 8192 as the pipeline routes them (prefetched slots).
__attribute__((noinline)) void routeEach(const std::vector<Particle>& particles, TileRouter& router) {
  for (const Particle& p : particles) router.route(p);
}
__attribute__((noinline)) void routeAll(const std::vector<Particle>& particles, TileRouter& router) {
  constexpr size_t kBatch = 8192;
  for (size_t i = 0; i < particles.size(); i += kBatch)
    router.route(std::span<const Particle>(particles).subspan(i, std::min(kBatch, particles.size() - i)));
}

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? std::stoul(argv[1]) : 4000000;
  const int runs = argc > 2 ? std::stoi(argv[2]) : 5;
  const int level = argc > 3 ? std::stoi(argv[3]) : 2;
  const wall::WallConfig wall =
      wall::loadWallConfig(std::string(TESSERA_SOURCE_DIR) + "/wallconfig/examples/wall-4x2-bezels.json");
  const Bounds box{{0, 0, 0}, {4, 1, 1}};
  const Camera cam = Camera::framing(box, double(wall.canvas_width) / wall.canvas_height, 20, 15);
  const View view(cam, wall.canvas_width, wall.canvas_height, box);
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(0, 1);
  // Cells of about 100 particles each, cells in a random order (as partitions are).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Particle> particles(n);
  for (size_t i = 0; i < n; i += 100) {
    const glm::dvec3 c(4 * u(rng), u(rng), u(rng));
    const double s = u(rng);
    for (size_t k = i; k < std::min(n, i + 100); ++k)
      particles[k] = {c + 0.01 * glm::dvec3(u(rng), u(rng), u(rng)), s + 0.01 * u(rng)};
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  {
    const Projector projector(view, level, tf);
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
      SubpixelBuffer buffer(0, 0, int64_t(wall.canvas_width) * level, int64_t(wall.canvas_height) * level);
      const auto t0 = Clock::now();
      projectAll(particles, projector, buffer);
      t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    std::printf("projector (one canvas %dx%d, L=%d): %.1f M particles/s\n", wall.canvas_width,
                wall.canvas_height, level, double(n) / median(t) * 1e-6);
  }
  // The router as a compute rank keeps it: its buffers drained after each run (a repetition), so the
  // runs after the first reuse freed memory. The two forms alternate, run by run.
  const wall::TileLayout layout(wall);
  TileRouter router(view, level, tf, layout);
  std::vector<double> each, batched;
  for (int r = 0; r < runs; ++r) {
    for (int form = 0; form < 2; ++form) {
      const auto t0 = Clock::now();
      form == 0 ? routeEach(particles, router) : routeAll(particles, router);
      (form == 0 ? each : batched).push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      router.drain([](int, const SubpixelBuffer&) {});
    }
  }
  std::printf("tile router (%d tiles, L=%d), one at a time: %.1f M particles/s\n", layout.tileCount(), level,
              double(n) / median(each) * 1e-6);
  std::printf("tile router (%d tiles, L=%d), batches of 8192: %.1f M particles/s\n", layout.tileCount(),
              level, double(n) / median(batched) * 1e-6);

  // The tiles as a repetition leaves them, encoded and merged --runs times (medians).
  routeAll(particles, router);
  size_t blocks = 0;
  for (int tile = 0; tile < layout.tileCount(); ++tile)
    if (const SubpixelBuffer* b = router.tileBuffer(tile)) blocks += b->allocatedBlocks();
  std::vector<double> encode, merge;
  uint64_t active = 0, bytes = 0;
  for (int r = 0; r < runs; ++r) {
    std::vector<std::vector<uint8_t>> messages;
    const auto t0 = Clock::now();
    for (int tile = 0; tile < layout.tileCount(); ++tile)
      if (const SubpixelBuffer* b = router.tileBuffer(tile))
        for (auto& m : encodeTileRuns(*b, 1, 0, uint32_t(tile))) messages.push_back(std::move(m));
    encode.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    std::vector<SubpixelBuffer> targets;
    for (int tile = 0; tile < layout.tileCount(); ++tile) {
      const SubpixelBuffer* b = router.tileBuffer(tile);
      targets.push_back(b ? SubpixelBuffer(b->x0(), b->y0(), b->width(), b->height())
                          : SubpixelBuffer(0, 0, 1, 1));
    }
    active = bytes = 0;
    const auto t1 = Clock::now();
    for (const auto& m : messages) {
      active += mergeTileRuns(m, targets[peekTileRunsHeader(m).tile]);
      bytes += m.size();
    }
    merge.push_back(std::chrono::duration<double>(Clock::now() - t1).count());
  }
  std::printf(
      "tile runs: %.2f M active sub-pixels in %.0f MiB of blocks, %.1f MB of messages: encode %.1f ms (%.1f "
      "M sub-pixels/s), merge %.1f ms\n",
      double(active) * 1e-6,
      double(blocks * SubpixelBuffer::kBlock * SubpixelBuffer::kBlock * sizeof(Subpixel)) / 1048576.0,
      double(bytes) * 1e-6, median(encode) * 1e3, double(active) / median(encode) * 1e-6,
      median(merge) * 1e3);
  return 0;
}
