// Cell-by-cell particle generation (paper sections 3.1 and 4.2 B), streaming: particles are handed to
// a sink as they are drawn and never stored, so memory does not grow with the particle count.
//
// Per cell and repetition, a plan: skip cells whose scalar range maps to zero opacity, invalid
// (inverted, degenerate, tangled) cells, cells with non-finite values and cells outside the view;
// count particles with eq. 8 (particle_count.h) and draw the count (Poisson by default, eq. 9 as an
// option) from the cell's own random stream. Then particle k of the cell is drawn from its own stream
// CellRandom(seed, cell id, repetition, k): uniformly in space and accepted with probability
// rho(x) / bound (rejection with rigorous bounds), or, where a narrow transfer-function feature would
// make rejection wasteful, exactly from straight tetrahedra (level and slice: tet_slice_sampler.h).
// Because every particle has its own stream, any split of [0, count) into ranges drawn by any threads
// gives the same particles as one thread drawing them in order.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "common/base/counter_rng.h"
#include "common/model/camera.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/cell_subdivision.h"
#include "compute/model/optical_depth_table.h"
#include "compute/model/particle_count.h"
#include "compute/model/tet_integral.h"
#include "compute/model/view_density.h"

namespace tessera {

struct GeneratorSettings {
  int level = 1;                              // sub-pixel level L
  double dt = 1;                              // reference length of the transfer function
  uint64_t seed = 1;                          // random seed (same seed -> same image, bit for bit)
  CountMode count_mode = CountMode::Poisson;  // how a cell's count is drawn (`--count poisson|paper`)
  // Bound on the rejection loop: attempts per particle before it is given up (and counted). With the
  // rigorous bounds and exact sampling below kMinAcceptance, giving up has probability < 1e-100.
  uint32_t max_attempts_per_particle = 4096;
};

// A cell whose drawn count exceeds this is reported as extreme (about 2 s on one thread): a pipeline
// should split its range [0, count) between threads (ParticleGenerator::generateRange).
inline constexpr uint64_t kExtremeCellParticles = uint64_t(1) << 26;

struct GenerationStats {
  uint64_t cells = 0;            // cells visited
  uint64_t cells_empty = 0;      // zero opacity over their scalar range (no work)
  uint64_t cells_invalid = 0;    // inverted, degenerate or tangled (geom::isValid)
  uint64_t cells_nonfinite = 0;  // NaN / Inf scalar at a node
  uint64_t cells_culled = 0;     // entirely outside the view
  uint64_t cells_split = 0;      // split into pieces near the eye (depth range above kDepthRatio)
  uint64_t cells_exact = 0;      // sampled exactly (narrow transfer-function feature) instead of by rejection
  uint64_t cells_clamped = 0;    // the hard-core clamp (eq. 7) may limit the density somewhere inside
  uint64_t cells_extreme = 0;    // drawn count above kExtremeCellParticles
  uint64_t max_cell_particles = 0;  // the largest count drawn for one cell
  // The smallest L at which no visited cell would be clamped (0: none is clamped; saturates at
  // UINT32_MAX where alpha = 1 makes the clamp impossible to lift).
  uint32_t level_unclamped = 0;
  uint64_t particles = 0;           // particles generated
  uint64_t particles_given_up = 0;  // rejection loop exhausted its bound
  uint64_t bound_exceeded = 0;      // accepted samples whose density exceeded the bound (never, if rigorous)
  double expected_particles = 0;    // sum of eq. 8 over the cells
  double expected_particles_clamped = 0;  // the part of it in clamped cells
  void add(const GenerationStats& o);
};

struct Particle {
  glm::dvec3 position;
  double scalar;
};

// A straight tetrahedron with a linear scalar: a piece of a cell split near the eye, or of a cell
// sampled exactly. Vertices are sorted by value.
struct TetPiece {
  std::array<glm::dvec3, 4> x;  // relative to the plan's origin
  std::array<double, 4> s;      // ascending
  double cumulative = 0;        // expected count of this piece and the ones before it
  // Rejection (levels_count == 0): a bound on rho over the piece. Level sampling: a bound on
  // 1 / (A dt) over the piece, for the perspective correction.
  double accept_max = 0;
  double cap = 0;  // level sampling: the cap of the proposal, the largest tau_cap in the piece
  uint32_t levels_begin = 0, levels_count = 0;  // level sampling: its pieces in CellPlan::levels
};

// Everything the sampling loop needs about one cell in one repetition, prepared once.
struct CellPlan {
  uint64_t cell_id = 0;
  uint32_t repetition = 0;
  uint64_t count = 0;   // particles to draw
  double expected = 0;  // N, eq. 8
  // The whole cell by rejection (pieces empty): nodes relative to `origin` (the first node), so tiny
  // cells far from the origin keep their Jacobian accurate.
  CellType type = CellType::Tetra;
  int n = 0;
  glm::dvec3 origin{0};
  std::array<glm::dvec3, geom::kMaxNodes> nodes{};
  std::array<double, geom::kMaxNodes> values{};
  double accept_max = 0;  // bound on rho |det J| over the cell
  bool uniform = true;    // one density everywhere (orthographic): `density`
  PointDensity density{};
  // Perspective: 1/(A dt) and rho_max at most these in the cell, so a candidate whose tau and
  // det J alone fall below the acceptance test is rejected before its density is evaluated.
  double inv_hi = 0, rho_max_hi = 0;
  // Otherwise the straight tetrahedra the particles are drawn from (each chosen by its expected count).
  std::vector<TetPiece> pieces;
  std::vector<LevelPiece> levels;
};

// A cell is split when its depth range exceeds kDepthRatio; its tetrahedra are refined (8 children)
// until each piece's range is within kPieceDepthRatio (at most kMaxSplitDepth levels); each piece has
// its own count and bounds, and pieces outside the view are dropped.
inline constexpr double kDepthRatio = 2.0;
inline constexpr double kPieceDepthRatio = 1.5;
inline constexpr int kMaxSplitDepth = 5;
// Rejection accepting fewer than this fraction of candidates is replaced by exact sampling.
inline constexpr double kMinAcceptance = 1.0 / 16.0;

class ParticleGenerator {
 public:
  ParticleGenerator(const OpticalDepthTable& tau, const View& view, const GeneratorSettings& settings);

  // Prepares cell `cell` of `part` for `repetition` (count drawn): false if it produces no particles.
  // Cell statistics (cells, skips, expected counts, clamping, extremes) are counted here, once.
  bool plan(const Partition& part, size_t cell, uint32_t repetition, CellPlan& out,
            GenerationStats& stats) const;
  // Draws particle `sample` (< plan.count) of the plan from its own random stream. False if the
  // bounded rejection gave up (counted). Particles are counted in stats.particles.
  bool drawParticle(const CellPlan& plan, uint64_t sample, Particle& out, GenerationStats& stats) const;

  // Particles [first, last) of a plan, calling sink(const Particle&) for each: the same particles
  // whatever the split of [0, plan.count) into ranges and whichever thread draws which.
  template <class Sink>
  void generateRange(const CellPlan& plan, uint64_t first, uint64_t last, GenerationStats& stats,
                     Sink&& sink) const {
    Particle particle;
    for (uint64_t k = first; k < last; ++k)
      if (drawParticle(plan, k, particle, stats)) sink(particle);
  }

  // Generates all particles of one cell.
  template <class Sink>
  void generate(const Partition& part, size_t cell, uint32_t repetition, GenerationStats& stats,
                Sink&& sink) const {
    thread_local CellPlan p;  // its vectors keep their capacity from cell to cell
    if (plan(part, cell, repetition, p, stats)) generateRange(p, 0, p.count, stats, sink);
  }

  const GeneratorSettings& settings() const { return settings_; }

 private:
  bool planSplit(CellPlan& p, const CellShape& shape, GenerationStats& stats) const;
  bool planExact(CellPlan& p, const CellShape& shape, const CellCount& count) const;
  // Adds a straight tetrahedron (local coordinates) with expected count n as a piece of the plan.
  void addPiece(CellPlan& p, const SubTet& tet, double n) const;
  bool drawInPiece(const CellPlan& plan, const TetPiece& piece, CellRandom& rng, Particle& out,
                   GenerationStats& stats) const;
  double tauAt(double s) const { return evaluateCapped(g_, s, INFINITY); }

  const OpticalDepthTable& tau_;
  const View& view_;
  GeneratorSettings settings_;
  ViewDensity density_;
  PiecewiseLinear g_;
};

}  // namespace tessera
