#include "compute/work/particle_pipeline.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "common/base/error.h"
#include "common/base/timing.h"

namespace tessera {

namespace {

// Cells a worker takes at a time: large enough that the shared counter is not contended, small enough
// that workers finish a repetition together.
constexpr size_t kChunkCells = 512;
// Particles generated before they are projected in one go: the two stages are timed apart without a
// clock read per particle, and the batch bounds the memory.
constexpr size_t kBatch = 8192;

// Calls body(t) on `threads` threads (t = 0 on the calling thread). The first exception stops the
// others at their next check of `failed` and is rethrown here.
template <class Body>
void onThreads(int threads, std::atomic<bool>& failed, Body&& body) {
  std::exception_ptr failure;
  std::mutex mutex;
  auto guarded = [&](int t) {
    try {
      body(t);
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace

int workerThreads(int threads) {
  return std::max(1, threads > 0 ? threads : int(std::thread::hardware_concurrency()));
}

ParticlePipeline::ParticlePipeline(const View& view, int level, const TransferFunction& tf,
                                   const wall::TileLayout& layout, int threads, size_t budget_bytes)
    : view_(view), layout_(layout) {
  const int n = workerThreads(threads);
  budget_per_thread_ = budget_bytes == 0 ? SIZE_MAX : std::max<size_t>(1, budget_bytes / size_t(n));
  for (int t = 0; t < n; ++t) routers_.push_back(std::make_unique<TileRouter>(view, level, tf, layout));
}

ParticlePipeline::~ParticlePipeline() = default;

void ParticlePipeline::run(std::span<const Partition> parts, std::span<const Bounds> bounds,
                           const ParticleGenerator& generator, uint32_t repetition, TileSink& sink,
                           GenerationStats& stats, PipelineStats& times) {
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
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  onThreads(n, failed, [&](int t) {
    TileRouter& router = *routers_[size_t(t)];
    GenerationStats& st = thread_stats[size_t(t)];
    PipelineStats& tt = thread_times[size_t(t)];
    std::vector<Particle> batch;
    batch.reserve(kBatch);
    auto route_batch = [&] {
      const auto t0 = Clock::now();
      for (const Particle& p : batch) router.route(p);
      tt.project += secondsSince(t0);
      batch.clear();
    };
    for (size_t i; !failed && (i = next.fetch_add(1)) < chunks.size();) {
      const Chunk& ch = chunks[i];
      const auto t0 = Clock::now();
      const double projected_before = tt.project;
      for (size_t c = ch.begin; c < ch.end; ++c)
        generator.generate(parts[ch.part], c, repetition, st, [&](const Particle& p) {
          batch.push_back(p);
          if (batch.size() == kBatch) route_batch();
        });
      route_batch();
      // generate is timed around the chunk, which includes the batches routed inside it.
      tt.generate += secondsSince(t0) - (tt.project - projected_before);
      if (router.memoryBytes() > budget_per_thread_) {
        const auto t1 = Clock::now();
        router.drain([&](int tile, const SubpixelBuffer& b) { sink.take(repetition, tile, b); });
        tt.sink += secondsSince(t1);
      }
      if (t == 0) sink.poll();
    }
  });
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
