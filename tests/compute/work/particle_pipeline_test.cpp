// The shared particle pipeline: any thread count and any memory budget give the same sub-pixels
// (counter-based random numbers per cell and an order-independent depth test).
#include "compute/work/particle_pipeline.h"

#include "support/catch.h"

#include <map>
#include <mutex>

#include "common/datasets/airflow.h"
#include "compute/model/optical_depth_table.h"

using namespace tessera;

namespace {

// Collects every tile's sub-pixels of one repetition, merged with the depth test (as a display rank).
class CollectSink final : public TileSink {
 public:
  explicit CollectSink(const wall::TileLayout& layout, int level) : layout_(layout), level_(level) {}
  void take(uint32_t, int tile, const SubpixelBuffer& b) override {
    std::lock_guard lock(mutex_);
    auto it = tiles_.find(tile);
    if (it == tiles_.end()) {
      const wall::PixelRect& r = layout_.tileRectAt(tile);
      it = tiles_.emplace(tile, SubpixelBuffer::forPixels(r.x, r.y, r.width, r.height, level_)).first;
    }
    it->second.mergeFrom(b);
    ++takes;
  }
  void poll() override { ++polls; }
  // Every active sub-pixel as (tile, x, y) -> (depth, rgb).
  std::map<std::tuple<int, int64_t, int64_t>, std::pair<float, uint32_t>> contents() const {
    std::map<std::tuple<int, int64_t, int64_t>, std::pair<float, uint32_t>> out;
    for (const auto& [tile, b] : tiles_)
      b.forEachActive([&, t = tile](int64_t x, int64_t y, const Subpixel& s) {
        out[{t, x, y}] = {s.depth, s.rgb};
      });
    return out;
  }
  int takes = 0, polls = 0;

 private:
  const wall::TileLayout& layout_;
  int level_;
  std::mutex mutex_;
  std::map<int, SubpixelBuffer> tiles_;
};

}  // namespace

TEST_CASE("any thread count and memory budget give the same sub-pixels in every tile") {
  AirflowParams ap;
  ap.cells = 3000;
  ap.parts = 3;
  std::vector<Partition> parts;
  for (int p = 0; p < ap.parts; ++p) parts.push_back(makeAirflowPartition(ap, p, "pressure"));
  Bounds bounds;
  for (const auto& p : parts) bounds.extend(p.bounds());
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(-1, 1);
  const wall::TileLayout layout(150, 90,
                                {{0, 0, 70, 90}, {80, 0, 70, 45}, {80, 45, 70, 45}});  // a gap at 70..80
  Camera cam = Camera::framing(bounds, 150.0 / 90.0, 30, 20);
  const View view(cam, 150, 90, bounds);
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = 2;
  gs.dt = bounds.diagonal() / 50;
  const ParticleGenerator generator(tau, view, gs);

  auto run = [&](int threads, size_t budget, CollectSink& sink) {
    ParticlePipeline pipeline(view, 2, tf, layout, threads, budget);
    GenerationStats stats;
    PipelineStats times;
    pipeline.run(parts, {}, generator, 1, sink, stats, times);
    return stats.particles;
  };
  CollectSink reference(layout, 2);
  const uint64_t particles = run(1, 0, reference);
  REQUIRE(particles > 1000);
  const auto expected = reference.contents();
  REQUIRE(!expected.empty());
  for (const auto& [threads, budget] :
       std::vector<std::pair<int, size_t>>{{2, 0}, {3, 0}, {1, 1}, {3, 1}, {2, 1 << 16}}) {
    INFO(threads << " threads, budget " << budget);
    CollectSink sink(layout, 2);
    CHECK(run(threads, budget, sink) == particles);
    CHECK(sink.contents() == expected);
    CHECK(sink.polls >= 1);
    // A tiny budget hands buffers over many times mid-repetition.
    if (budget == 1) CHECK(sink.takes > int(layout.tileCount()));
  }
}

TEST_CASE("partitions outside the view are left out whole, and the sub-pixels stay the same") {
  AirflowParams ap;
  ap.cells = 4000;
  ap.parts = 8;
  std::vector<Partition> parts;
  std::vector<Bounds> bounds;
  Bounds all;
  for (int p = 0; p < ap.parts; ++p) {
    parts.push_back(makeAirflowPartition(ap, p, "pressure"));
    bounds.push_back(parts.back().bounds());
    all.extend(bounds.back());
  }
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(-1, 1);
  // Zoomed in on one end of the channel: most partitions are off screen.
  Camera cam = Camera::framing(all, 1.0, 0, 0, 4.0);
  cam.center = bounds.front().center();
  cam.eye = cam.center + glm::dvec3(0, 0, 3 * all.diagonal() / 8);
  const View view(cam, 96, 96, all);
  const wall::TileLayout layout(96, 96, {{0, 0, 96, 96}});
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = 2;
  gs.dt = all.diagonal() / 50;
  const ParticleGenerator generator(tau, view, gs);
  auto run = [&](std::span<const Bounds> b, CollectSink& sink, PipelineStats& times) {
    ParticlePipeline pipeline(view, 2, tf, layout, 2, 0);
    GenerationStats stats;
    pipeline.run(parts, b, generator, 0, sink, stats, times);
    return stats.particles;
  };
  CollectSink every(layout, 2), culled(layout, 2);
  PipelineStats t_every, t_culled;
  const uint64_t n = run({}, every, t_every);
  CHECK(run(bounds, culled, t_culled) == n);
  CHECK(t_every.partitions_culled == 0);
  CHECK(t_culled.partitions_culled > 0);
  CHECK(t_culled.partitions_culled < uint64_t(ap.parts));
  CHECK(n > 0);
  CHECK(culled.contents() == every.contents());
}

TEST_CASE("cells with extreme counts are drawn in pieces by every worker, with the same sub-pixels") {
  AirflowParams ap;
  ap.cells = 300;  // big cells, many particles each
  ap.parts = 2;
  std::vector<Partition> parts;
  Bounds all;
  for (int p = 0; p < ap.parts; ++p)
    parts.push_back(makeAirflowPartition(ap, p, "pressure")), all.extend(parts.back().bounds());
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(-1, 1);
  const View view(Camera::framing(all, 1.0, 20, 10), 64, 64, all);
  const wall::TileLayout layout(64, 64, {{0, 0, 32, 64}, {32, 0, 32, 64}});
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = 2;
  gs.dt = all.diagonal() / 50;
  const ParticleGenerator generator(tau, view, gs);
  auto run = [&](int threads, uint64_t extreme, CollectSink& sink, PipelineStats& times) {
    ParticlePipeline pipeline(view, 2, tf, layout, threads, 0, extreme);
    GenerationStats stats;
    pipeline.run(parts, {}, generator, 2, sink, stats, times);
    return stats.particles;
  };
  CollectSink whole(layout, 2);
  PipelineStats t_whole;
  const uint64_t n = run(1, UINT64_MAX, whole, t_whole);
  REQUIRE(n > 10000);
  CHECK(t_whole.extreme_pieces == 0);
  for (int threads : {1, 3}) {
    INFO(threads << " threads");
    CollectSink pieces(layout, 2);
    PipelineStats t;
    CHECK(run(threads, 200, pieces, t) == n);  // cells above 200 particles go in pieces of 50
    CHECK(t.extreme_pieces > 10);
    CHECK(pieces.contents() == whole.contents());
  }
}
