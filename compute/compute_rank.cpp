#include "compute/compute_rank.h"

#include <cmath>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "common/protocol/message_kind.h"
#include "compute/model/optical_depth_table.h"
#include "compute/sampling/particle_generator.h"

namespace tessera {

namespace {

// Loads the share and summarises it for the master: bounds frame the camera, the field's range
// resolves a relative transfer function.
std::vector<Partition> loadShare(const ComputeRankSpec& spec, DataSummary& summary) {
  std::vector<Partition> parts;
  Bounds bounds;
  summary.smin = INFINITY;
  summary.smax = -INFINITY;
  for (const WorkUnit& unit : spec.work) {
    parts.push_back(spec.load(unit));
    const Partition& p = parts.back();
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
  const auto t_load = Clock::now();
  DataSummary summary;
  summary.rank = comm.rank();
  const std::vector<Partition> parts = loadShare(spec, summary);
  summary.load_seconds = secondsSince(t_load);
  comm.send(0, kTagToMaster, summary.encode());

  for (bool first = true;; first = false) {
    const FrameSpec frame = receiveFrameSpec(comm, spec.timeout_s);
    if (frame.quit) break;
    if (frame.field != spec.field)
      throw RuntimeError("the master asked for field '" + frame.field + "', but this compute rank loaded '" +
                         spec.field + "'");
    FrameStats stats;
    stats.frame_id = frame.frame_id;
    stats.rank = comm.rank();
    stats.role = RankRole::Compute;
    if (first) stats.seconds.load = summary.load_seconds;
    const uint64_t sent_before = comm.bytesSent(), received_before = comm.bytesReceived();

    // The view's near plane comes with the camera (the master fixed it from the whole scene).
    const View view(frame.camera, layout.canvasWidth(), layout.canvasHeight(), Bounds{});
    const OpticalDepthTable tau(frame.tf);
    GeneratorSettings settings;
    settings.level = frame.level;
    settings.dt = frame.dt;
    settings.seed = frame.seed;
    const ParticleGenerator generator(tau, view, settings);
    ParticlePipeline pipeline(view, frame.level, frame.tf, layout, spec.threads, spec.buffer_budget_bytes);

    output.beginFrame(frame);
    GenerationStats generation;
    PipelineTimes times;
    for (int rep = 0; rep < frame.repetitions; ++rep) {
      const uint64_t before = generation.particles;
      pipeline.run(parts, generator, uint32_t(rep), output, generation, times);
      output.endRepetition(uint32_t(rep), generation.particles - before);
    }
    stats.seconds.generate = times.generate;
    stats.seconds.project = times.project + times.merge;
    stats.particles = generation.particles;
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
