#include "compute/work/particle_pipeline.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "common/base/error.h"
#include "common/base/parallel.h"
#include "common/base/timing.h"

namespace tessera {

namespace {

// Cells a worker takes at a time: large enough that the shared counter is not contended, small enough
// that workers finish a repetition together.
constexpr size_t kChunkCells = 512;
// Particles generated before they are projected in one go: the two stages are timed apart without a
// clock read per particle, and the batch bounds the memory.
constexpr size_t kBatch = 8192;

}  // namespace

int workerThreads(int threads) {
  return std::max(1, threads > 0 ? threads : int(std::thread::hardware_concurrency()));
}

ParticlePipeline::ParticlePipeline(const View& view, int level, const TransferFunction& tf,
                                   const wall::TileLayout& layout, int threads, size_t budget_bytes,
                                   uint64_t extreme_particles)
    : view_(view), layout_(layout), extreme_particles_(std::max<uint64_t>(1, extreme_particles)) {
  const int n = workerThreads(threads);
  budget_per_thread_ = budget_bytes == 0 ? SIZE_MAX : std::max<size_t>(1, budget_bytes / size_t(n));
  for (int t = 0; t < n; ++t) routers_.push_back(std::make_unique<TileRouter>(view, level, tf, layout));
}

ParticlePipeline::~ParticlePipeline() = default;

void ParticlePipeline::run(std::span<const Partition> parts, std::span<const Bounds> bounds,
                           const ParticleGenerator& generator, uint32_t repetition, TileSink& sink,
                           GenerationStats& stats, PipelineStats& times, const PlanReuse& reuse) {
  TESSERA_CHECK(bounds.empty() || bounds.size() == parts.size());
  struct Chunk {
    size_t part, begin, end;
  };
  std::vector<Chunk> chunks;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (!bounds.empty() && !bounds[p].empty()) {
      const Bounds& b = bounds[p];
      glm::dvec3 corners[8];
      for (int i = 0; i < 8; ++i)
        corners[i] = glm::dvec3(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
      if (view_.outsideFrustum(corners)) {
        ++times.partitions_culled;
        times.cells_culled_with_partitions += parts[p].cellCount();
        continue;
      }
    }
    for (size_t c = 0; c < parts[p].cellCount(); c += kChunkCells)
      chunks.push_back({p, c, std::min(parts[p].cellCount(), c + kChunkCells)});
  }

  const int n = threads();
  std::vector<GenerationStats> thread_stats(static_cast<size_t>(n));
  std::vector<PipelineStats> thread_times(static_cast<size_t>(n));
  std::atomic<bool> failed{false};
  // Cells whose count is extreme are not drawn by the worker that plans them: their particles are
  // cut into pieces that every worker shares once the ordinary cells are done (a cell needing 2^34
  // particles would otherwise hold one worker, and the rank, for an hour).
  std::mutex extreme_mutex;
  std::vector<CellPlan> extreme;

  // One worker's state: its router, statistics and a batch of particles between generation and routing.
  struct Worker {
    TileRouter& router;
    GenerationStats& stats;
    PipelineStats& times;
    std::vector<Particle> batch;
  };
  auto make_worker = [&](int t) {
    Worker w{*routers_[size_t(t)], thread_stats[size_t(t)], thread_times[size_t(t)], {}};
    w.batch.reserve(kBatch);
    return w;
  };
  auto route_batch = [](Worker& w) {
    const auto t0 = Clock::now();
    w.router.route(w.batch);
    w.times.project += secondsSince(t0);
    w.batch.clear();
  };
  // Runs `draw(Worker&, sink)` with generation and projection timed apart, then lets full buffers go.
  auto timed = [&](Worker& w, int t, auto&& draw) {
    const auto t0 = Clock::now();
    const double projected_before = w.times.project;
    draw([&](const Particle& p) {
      w.batch.push_back(p);
      if (w.batch.size() == kBatch) route_batch(w);
    });
    route_batch(w);
    w.times.generate += secondsSince(t0) - (w.times.project - projected_before);
    if (w.router.memoryBytes() > budget_per_thread_) {
      const auto t1 = Clock::now();
      w.router.drain([&](int tile, const SubpixelBuffer& b) { sink.take(repetition, tile, b); });
      w.times.sink += secondsSince(t1);
    }
    if (t == 0) sink.poll();
  };

  // A cell's plan for this repetition: its summary from the cache (its shape filled on first use, its
  // integrals once a frame needs them) or computed, its frame part from the frame plan (filled by the
  // first run) or computed.
  FramePlan* const frame = reuse.frame;
  const bool fill_frame = frame && !frame->planned();
  auto planCell = [&](size_t p, size_t c, CellPlan& plan, GenerationStats& cell_stats) {
    const Partition& part = parts[p];
    CellSummary* cached = reuse.cells ? reuse.cells->slot(p, c) : nullptr;
    if (cached && cached->status == CellSummary::Status::Unset) generator.summarizeShape(part, c, *cached);
    if (!frame) return generator.plan(part, c, repetition, plan, cell_stats, cached);
    if (fill_frame) {
      CellSummary computed;
      if (!cached) generator.summarizeShape(part, c, computed);
      frame->set(p, c,
                 generator.frameCell(part, c, cached ? *cached : computed, frame->firstRepetition(),
                                     frame->repetitions(), cell_stats));
    }
    return generator.planRepetition(part, c, frame->get(p, c), repetition, plan, cell_stats);
  };

  std::atomic<size_t> next{0};
  onThreads(n, failed, [&](int t) {
    Worker w = make_worker(t);
    CellPlan plan;  // its vectors keep their capacity from cell to cell
    for (size_t i; !failed && (i = next.fetch_add(1)) < chunks.size();) {
      const Chunk& ch = chunks[i];
      timed(w, t, [&](auto&& emit) {
        for (size_t c = ch.begin; c < ch.end; ++c) {
          if (!planCell(ch.part, c, plan, w.stats)) continue;
          if (plan.count > extreme_particles_) {
            std::lock_guard lock(extreme_mutex);
            extreme.push_back(plan);
            continue;
          }
          generator.generateRange(plan, 0, plan.count, w.stats, emit);
        }
      });
    }
  });
  if (!extreme.empty()) {
    struct Piece {
      size_t plan;
      uint64_t first, last;
    };
    std::vector<Piece> pieces;
    const uint64_t piece = std::max<uint64_t>(1, extreme_particles_ / 4);
    for (size_t e = 0; e < extreme.size(); ++e)
      for (uint64_t k = 0; k < extreme[e].count; k += piece)
        pieces.push_back({e, k, std::min(extreme[e].count, k + piece)});
    times.extreme_pieces += pieces.size();
    std::atomic<size_t> next_piece{0};
    onThreads(n, failed, [&](int t) {
      Worker w = make_worker(t);
      for (size_t i; !failed && (i = next_piece.fetch_add(1)) < pieces.size();) {
        const Piece& pc = pieces[i];
        timed(w, t, [&](auto&& emit) {
          generator.generateRange(extreme[pc.plan], pc.first, pc.last, w.stats, emit);
        });
      }
    });
  }
  if (fill_frame) frame->markPlanned();
  for (int t = 0; t < n; ++t) {
    stats.add(thread_stats[size_t(t)]);
    times.generate += thread_times[size_t(t)].generate / n;
    times.project += thread_times[size_t(t)].project / n;
    times.sink += thread_times[size_t(t)].sink / n;
  }
  mergeAndDrain(repetition, sink, times);
  sink.poll();
}

void ParticlePipeline::mergeAndDrain(uint32_t repetition, TileSink& sink, PipelineStats& times) {
  // Per tile, in parallel over tiles: merge every worker's buffer into the first one and hand it on.
  const int n = threads(), tiles = layout_.tileCount();
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::vector<PipelineStats> thread_times(static_cast<size_t>(n));
  onThreads(std::min(n, tiles), failed, [&](int t) {
    for (int tile; !failed && (tile = next.fetch_add(1)) < tiles;) {
      const auto t0 = Clock::now();
      SubpixelBuffer* target = nullptr;
      for (auto& router : routers_) {
        SubpixelBuffer* b = router->tileBuffer(tile);
        if (!b || b->allocatedBlocks() == 0) continue;
        if (!target) {
          target = b;
          continue;
        }
        target->mergeFrom(*b);
        b->clear();
      }
      const auto t1 = Clock::now();
      thread_times[size_t(t)].merge += std::chrono::duration<double>(t1 - t0).count();
      if (!target) continue;
      sink.take(repetition, tile, *target);
      target->clear();
      thread_times[size_t(t)].sink += secondsSince(t1);
    }
  });
  for (const PipelineStats& tt : thread_times) {
    times.merge += tt.merge / n;
    times.sink += tt.sink / n;
  }
}

}  // namespace tessera
