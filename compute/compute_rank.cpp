#include "compute/compute_rank.h"

#include <cmath>

#include "common/base/error.h"
#include "common/base/parallel.h"
#include "common/base/timing.h"
#include "common/protocol/message_kind.h"
#include "compute/model/optical_depth_table.h"
#include "compute/sampling/particle_generator.h"
#include "compute/sampling/plan_cache.h"

namespace tessera {

namespace {

// Loads the share and summarises it for the master: bounds frame the camera, the field's range
// resolves a relative transfer function.
std::vector<Partition> loadShare(const ComputeRankSpec& spec, const std::string& field,
                                 DataSummary& summary) {
  // The units are read in parallel (reading and decompressing is CPU work too), kept in their order.
  std::vector<Partition> parts(spec.work.size());
  forEachOnThreads(spec.work.size(), std::min<int>(workerThreads(spec.threads), int(spec.work.size())),
                   [&](size_t i) { parts[i] = spec.load(spec.work[i], field); });
  Bounds bounds;
  summary.smin = INFINITY;
  summary.smax = -INFINITY;
  for (const Partition& p : parts) {
    bounds.extend(p.bounds());
    summary.cells += p.cellCount();
    summary.memory_bytes += p.memoryBytes();
    for (float v : p.scalars)
      if (std::isfinite(v))
        summary.smin = std::min(summary.smin, double(v)), summary.smax = std::max(summary.smax, double(v));
  }
  summary.partitions = parts.size();
  for (int a = 0; a < 3; ++a) summary.lo[a] = bounds.lo[a], summary.hi[a] = bounds.hi[a];
  return parts;
}

}  // namespace

void runComputeRank(Communicator& comm, const ComputeRankSpec& spec, ComputeOutput& output) {
  TESSERA_CHECK(spec.layout != nullptr);
  const wall::TileLayout& layout = *spec.layout;
  std::string field = spec.field;
  std::vector<Partition> parts;
  std::vector<Bounds> bounds;  // per partition, for culling whole partitions
  double load_seconds = 0;     // reported with the next frame
  // Cell summaries kept across frames (while the data and the TF stay), and each frame's plan kept
  // across its repetitions: neither changes the image.
  CellCache cell_cache(spec.cache_bytes);
  FramePlan frame_plan;
  auto load = [&] {
    cell_cache.clear();
    const auto t0 = Clock::now();
    DataSummary summary;
    summary.rank = comm.rank();
    parts.clear();
    parts = loadShare(spec, field, summary);
    bounds.clear();
    for (const Partition& p : parts) bounds.push_back(p.bounds());
    summary.load_seconds = secondsSince(t0);
    load_seconds += summary.load_seconds;
    comm.send(0, kTagToMaster, summary.encode());
  };
  load();

  for (;;) {
    const Message m = receiveOrThrow(comm, kTagFrame, spec.timeout_s, "the next frame spec from the master");
    if (peekMessageKind(m.payload) == MessageKind::DataRequest) {
      field = DataRequest::decode(m.payload).field;
      load();
      continue;
    }
    const FrameSpec frame = decodeFrameSpec(m.payload);
    if (frame.quit) break;
    if (frame.field != field)
      throw RuntimeError("the master asked for field '" + frame.field + "', but this compute rank loaded '" +
                         field + "'");
    FrameStats stats;
    stats.frame_id = frame.frame_id;
    stats.rank = comm.rank();
    stats.role = RankRole::Compute;
    stats.seconds.load = load_seconds;
    load_seconds = 0;
    const uint64_t sent_before = comm.bytesSent(), received_before = comm.bytesReceived();

    // The view's near plane comes with the camera (the master fixed it from the whole scene).
    const View view(frame.camera, layout.canvasWidth(), layout.canvasHeight(), Bounds{});
    const OpticalDepthTable tau(frame.tf);
    GeneratorSettings settings;
    settings.level = frame.level;
    settings.dt = frame.dt;
    settings.seed = frame.seed;
    settings.count_mode = frame.count;
    const ParticleGenerator generator(tau, view, settings);
    ParticlePipeline pipeline(view, frame.level, frame.tf, layout, spec.threads, spec.buffer_budget_bytes);
    cell_cache.prepare(parts, tau);
    PlanReuse reuse{&cell_cache, nullptr};
    if (frame.repetitions > 1) {
      frame_plan.reset(parts, uint32_t(frame.first_repetition), uint32_t(frame.repetitions));
      reuse.frame = &frame_plan;
    }

    output.beginFrame(frame);
    GenerationStats generation;
    PipelineStats times;
    for (int rep = frame.first_repetition; rep < frame.first_repetition + frame.repetitions; ++rep) {
      const uint64_t before = generation.particles;
      GenerationStats rep_stats;
      PipelineStats rep_times;
      output.beginRepetition(uint32_t(rep));
      pipeline.run(parts, bounds, generator, uint32_t(rep), output, rep_stats, rep_times, reuse);
      times.generate += rep_times.generate;
      times.project += rep_times.project;
      times.merge += rep_times.merge;
      // What is known of the cells is the same in every repetition: keep the first's.
      if (rep == frame.first_repetition) {
        generation = rep_stats;
        stats.partitions_culled = rep_times.partitions_culled;
        stats.cells = rep_times.cells_culled_with_partitions;
        stats.cells_culled = rep_times.cells_culled_with_partitions;
      } else {
        generation.particles += rep_stats.particles;
      }
      output.endRepetition(uint32_t(rep), generation.particles - before);
    }
    stats.seconds.generate = times.generate;
    stats.seconds.project = times.project + times.merge;
    stats.particles = generation.particles;
    stats.cells += generation.cells;
    stats.cells_culled += generation.cells_culled;
    stats.cells_empty = generation.cells_empty;
    stats.cells_clamped = generation.cells_clamped;
    stats.cells_extreme = generation.cells_extreme;
    stats.level_unclamped = generation.level_unclamped;
    stats.expected_particles = generation.expected_particles;
    stats.expected_particles_clamped = generation.expected_particles_clamped;
    output.addStats(stats);
    comm.flushSends();
    stats.bytes_sent = comm.bytesSent() - sent_before;
    stats.bytes_received = comm.bytesReceived() - received_before;
    stats.peak_rss_bytes = peakRssBytes();
    comm.send(0, kTagToMaster, stats.encode());
  }
  comm.flushSends();
}

}  // namespace tessera
