#include "display/local_renderer.h"

#include <cmath>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "compute/model/optical_depth_table.h"
#include "compute/work/particle_pipeline.h"
#include "display/compositing/pixel_accumulator.h"

namespace tessera {

namespace {

// The whole canvas is one tile; its buffer comes once per repetition (no memory budget), merged over
// the workers, and goes straight into the accumulator.
class AccumulateSink final : public TileSink {
 public:
  explicit AccumulateSink(PixelAccumulator& acc) : acc_(acc) {}
  void take(uint32_t, int, const SubpixelBuffer& buffer) override { active += acc_.add(buffer), ++taken; }
  uint64_t active = 0;
  int taken = 0;

 private:
  PixelAccumulator& acc_;
};

}  // namespace

PbvrResult renderPbvr(std::span<const Partition> parts, const TransferFunction& tf, const View& view,
                      const glm::dvec3& background, const PbvrOptions& options, CellCache* cells) {
  TESSERA_CHECK(options.level >= 1 && options.repetitions >= 1);
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = options.level;
  gs.dt = options.dt;
  gs.seed = options.seed;
  gs.count_mode = options.count;
  const ParticleGenerator generator(tau, view, gs);
  const wall::TileLayout canvas(view.width(), view.height(),
                                {wall::PixelRect{0, 0, view.width(), view.height()}});
  ParticlePipeline pipeline(view, options.level, tf, canvas, options.threads, 0);
  const std::optional<uint32_t> noise =
      options.repetitions >= 2 ? std::optional(packRgb(background)) : std::nullopt;
  PixelAccumulator acc(0, 0, view.width(), view.height(), options.level, noise);
  AccumulateSink sink(acc);

  // The partitions' bounds, for culling whole partitions: the cache's, or computed.
  std::vector<Bounds> own_bounds;
  std::span<const Bounds> bounds;
  // The frame's plan, kept across its repetitions (the same image as planning every repetition).
  FramePlan frame_plan;
  PlanReuse reuse;
  if (cells) {
    cells->prepare(parts, tau);
    reuse.cells = cells;
    bounds = cells->partitionBounds();
  } else {
    for (const Partition& p : parts) own_bounds.push_back(p.bounds());
    bounds = own_bounds;
  }
  if (options.repetitions > 1) {
    frame_plan.reset(parts, 0, uint32_t(options.repetitions));
    reuse.frame = &frame_plan;
  }
  PbvrResult result;
  for (int rep = 0; rep < options.repetitions; ++rep) {
    const auto t0 = Clock::now();
    GenerationStats stats;
    PipelineStats times;
    sink.taken = 0;
    pipeline.run(parts, bounds, generator, uint32_t(rep), sink, stats, times, reuse);
    if (rep == 0) result.partitions_culled = times.partitions_culled;
    if (sink.taken == 0) acc.addEmpty();
    // What is known of the cells is the same in every repetition; the particles drawn are not.
    if (rep == 0)
      result.stats = stats;
    else
      result.stats.particles += stats.particles;
    result.seconds_generate_project += secondsSince(t0) - times.sink;
    result.seconds_resolve += times.sink;
  }
  result.active_subpixels = sink.active;
  const auto t1 = Clock::now();
  result.image = acc.resolve(packRgb(background));
  const auto n = acc.noise();
  result.error_estimate = n ? std::sqrt(n->sum_squared_error / double(n->samples)) : NAN;
  result.seconds_resolve += secondsSince(t1);
  return result;
}

}  // namespace tessera
