// The threaded particle pipeline every driver shares: the single-process renderer and the compute rank
// of a wall run the same code, so their images agree bit for bit by construction.
//
// For one repetition, worker threads take chunks of cells, generate their particles (the particle
// generator), project each particle once and route it into the worker's own per-tile buffers
// (TileRouter). Buffers leave through a TileSink: mid-repetition when a worker's buffers exceed its
// share of the memory budget, and at the end of the repetition merged over the workers. The depth test
// is order-independent and the random numbers are keyed by cell, so the result does not depend on the
// thread count or on which worker took which cells.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/model/camera.h"
#include "common/model/mesh.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/projection/tile_router.h"
#include "compute/sampling/particle_generator.h"
#include "compute/sampling/plan_cache.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

class TileSink {
 public:
  virtual ~TileSink() = default;
  // One tile's sub-pixels of repetition `repetition` (the buffer is cleared after the call). Called
  // from worker threads, possibly at the same time for different tiles or for the same tile: with part
  // of a repetition when a worker's buffers go over budget, and once per touched tile at the end of
  // the repetition.
  virtual void take(uint32_t repetition, int tile, const SubpixelBuffer& buffer) = 0;
  // Called on the thread that called run(), between chunks of cells and once after the last take():
  // work that must stay on that thread (sending over MPI) is done here.
  virtual void poll() {}
};

// Seconds per stage of one run, summed over the workers and divided by their number (so a stage's
// figure is comparable with wall time), and what was left out before any cell was looked at.
struct PipelineStats {
  double generate = 0, project = 0, sink = 0, merge = 0;
  uint64_t partitions_culled = 0;  // whole partitions outside the view frustum
  uint64_t cells_culled_with_partitions = 0;
  uint64_t extreme_pieces = 0;  // pieces of cells with extreme counts, shared by the workers
};

class ParticlePipeline {
 public:
  // `threads` workers (0: one per core). Each may hold budget_bytes / threads of tile buffers before
  // handing them to the sink; budget_bytes = 0: no limit (buffers leave only at the end). A cell with
  // more than `extreme_particles` particles is drawn in pieces by all workers.
  ParticlePipeline(const View& view, int level, const TransferFunction& tf, const wall::TileLayout& layout,
                   int threads, size_t budget_bytes, uint64_t extreme_particles = kExtremeCellParticles);
  ~ParticlePipeline();

  int threads() const { return int(routers_.size()); }

  // Generates repetition `repetition` of every cell of `parts`; adds to `stats` and `times`. With
  // `bounds` (one per partition), a partition whose box is outside the view frustum is left out without
  // looking at its cells (each of them would be culled: the image is the same). `reuse`: summaries kept
  // across frames (reuse.cells, prepared for `parts` and the generator's table) and the frame's plan
  // kept across its repetitions (reuse.frame, reset for `parts`: the first run fills it, later runs of
  // the same frame read it). Neither changes the image; cell statistics are then counted by the run
  // that fills the frame plan only, as without it they are the same in every repetition.
  void run(std::span<const Partition> parts, std::span<const Bounds> bounds,
           const ParticleGenerator& generator, uint32_t repetition, TileSink& sink, GenerationStats& stats,
           PipelineStats& times, const PlanReuse& reuse = {});

 private:
  void mergeAndDrain(uint32_t repetition, TileSink& sink, PipelineStats& times);

  const View& view_;
  const wall::TileLayout& layout_;
  size_t budget_per_thread_;
  uint64_t extreme_particles_;
  std::vector<std::unique_ptr<TileRouter>> routers_;  // one per worker
};

// Worker threads for `threads` (0: one per core).
int workerThreads(int threads);

}  // namespace tessera
