// What a cell's plan keeps between uses (issue 8: plan once, reuse):
// - CellCache: the view-independent summaries (cell_summary.h) of a rank's partitions, kept across
//   frames while the data and the transfer function stay the same, for as many cells as fit the
//   memory budget (`--cache-mb`), and the partitions' bounds (for culling whole partitions, whatever
//   the budget); cells beyond it are summarised again whenever they are planned. A
//   slot gets its shape on first use and its integrals when a frame first needs the cell's N (a cell
//   the bound of N settles in every frame so far never pays for them).
// - FramePlan: each cell's frame part (FrameCell: the expected count and the sampler's bounds), kept
//   across the repetitions of one frame (a cell that draws no particle in any of them by the bound
//   of N keeps N = 0).
// Neither changes a single particle: a cached summary is the one the cell would compute again, and a
// frame cell is what every repetition would compute again. Workers fill slots of different cells at
// the same time; a slot is only read after the run that filled it (FramePlan) or by the worker that
// filled it (CellCache, within a run; later runs start after it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/model/mesh.h"
#include "compute/model/cell_summary.h"
#include "compute/model/optical_depth_table.h"
#include "compute/sampling/particle_generator.h"

namespace tessera {

// The CellCache's budget unless the command line sets another (`--cache-mb`): 256 MiB, the summaries
// of about 5 million cells.
inline constexpr size_t kDefaultCacheBytes = size_t(256) << 20;

class CellCache {
 public:
  explicit CellCache(size_t budget_bytes) : budget_(budget_bytes) {}

  // Keeps the summaries if `parts` (their count and cell counts) and the optical-depth table are
  // those they were computed for; otherwise drops them and gives slots to the cells of `parts` in
  // order until the budget is spent. Call clear() when the partitions' contents change (a reload).
  void prepare(std::span<const Partition> parts, const OpticalDepthTable& tau);
  void clear();

  // Cell `cell` of partition `part`'s slot, or null beyond the budget. Status Unset until filled.
  CellSummary* slot(size_t part, size_t cell) {
    return part < slots_.size() && cell < slots_[part].size() ? &slots_[part][cell] : nullptr;
  }
  // Each partition's bounds, as prepare() last found them.
  std::span<const Bounds> partitionBounds() const { return bounds_; }
  size_t bytes() const { return cells_ * sizeof(CellSummary); }
  size_t cells() const { return cells_; }
  size_t budgetBytes() const { return budget_; }

 private:
  size_t budget_;
  size_t cells_ = 0;
  std::vector<size_t> sizes_;                    // cell count per partition the slots were made for
  std::vector<Bounds> bounds_;                   // per partition
  std::vector<double> knots_, values_;           // the table the summaries belong to
  std::vector<std::vector<CellSummary>> slots_;  // per partition, its first cells
};

class FramePlan {
 public:
  // Sized for `parts`, nothing planned, for the frame's repetitions [first, first + count): a cell whose
  // count is zero in each of them by the bound of N is settled without N (ParticleGenerator::frameCell).
  void reset(std::span<const Partition> parts, uint32_t first_repetition, uint32_t repetitions);
  uint32_t firstRepetition() const { return first_repetition_; }
  uint32_t repetitions() const { return repetitions_; }
  // True once a whole run has filled it: later repetitions read instead of planning.
  bool planned() const { return planned_; }
  void markPlanned() { planned_ = true; }

  FrameCell get(size_t part, size_t cell) const {
    const Packed& p = cells_[part][cell];
    return {std::abs(p.expected), std::signbit(p.expected), p.tau_max,        p.jacobian,
            p.subdivision,        p.zero_repetitions,       first_repetition_};
  }
  // `f` is frameCell's for this plan's repetitions.
  void set(size_t part, size_t cell, const FrameCell& f) {
    cells_[part][cell] = {f.split ? -f.expected : f.expected, f.tau_max, f.jacobian, f.subdivision,
                          f.zero_repetitions};
  }
  size_t bytes() const;

 private:
  struct Packed {
    double expected;  // N; negative: the cell is split near the eye
    float tau_max, jacobian;
    uint8_t subdivision;
    uint32_t zero_repetitions;
  };
  std::vector<std::vector<Packed>> cells_;
  uint32_t first_repetition_ = 0, repetitions_ = 0;
  bool planned_ = false;
};

// What a pipeline run may reuse (both optional).
struct PlanReuse {
  CellCache* cells = nullptr;
  FramePlan* frame = nullptr;
};

}  // namespace tessera
