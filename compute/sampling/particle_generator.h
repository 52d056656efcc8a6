// Cell-by-cell particle generation (paper sections 3.1 and 4.2 B), streaming: particles are handed to
// a sink as they are drawn and never stored, so memory does not grow with the particle count.
//
// A cell's plan comes in three parts, each computed once where it can be reused (issue 8):
// - the summary (cell_summary.h), which does not depend on the view: validity, bounding sphere, the
//   largest tau and det J, the integrals of tau. Once per dataset and transfer function, kept in a
//   CellCache when it fits the budget (plan_cache.h), its validation (hexahedra) and integrals added
//   when first needed;
// - the frame cell (`frameCell`): culling, the near-eye split, and the expected count N (eq. 8) from the
//   summary's integrals and the view's density, with a proven error (else the full count of
//   particle_count.h). Once per frame, kept in a FramePlan across the frame's repetitions;
// - the repetition (`planRepetition`): the count drawn (Poisson by default, eq. 9 as an option) from
//   the cell's own random stream, and, for a cell that draws particles, the sampler's set-up.
// `plan` does all three for one repetition. Both `plan` and `frameCell` first test the count's random
// number (every repetition's, for a frame) against a cheap upper bound of N, so a cell far below one
// particle skips the integrals, the count and (hexahedra) det J's validity test: it draws nothing,
// valid or not.
//
// Particle k of the cell is drawn from random numbers of its own: uniformly in space and accepted with
// probability rho(x) / bound (rejection with rigorous bounds; its first candidate from one half of the
// block of samples 2j, 2j + 1 with j = k / 2, CellRandom::pairBlock, its later ones from its stream
// CellRandom(seed, cell id, repetition, k), two candidates a block), or, where a narrow transfer-function
// feature would make rejection wasteful, exactly from straight tetrahedra (level and slice:
// tet_slice_sampler.h), from its stream. Because no particle shares a random number with another, any
// split of [0, count) into ranges drawn by any threads gives the same particles as one thread.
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
#include "compute/model/cell_map.h"
#include "compute/model/cell_subdivision.h"
#include "compute/model/cell_summary.h"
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
  uint64_t cells_culled = 0;     // entirely outside the view (their bounding sphere is)
  uint64_t cells_split = 0;      // split into pieces near the eye (depth range above kDepthRatio)
  uint64_t cells_exact = 0;      // sampled exactly (narrow transfer-function feature) instead of by rejection
  uint64_t cells_clamped = 0;    // the hard-core clamp (eq. 7) may limit the density somewhere inside
  uint64_t cells_extreme = 0;    // drawn count above kExtremeCellParticles
  // Cells whose count was settled as zero by an upper bound of N before N was computed (`plan` for its
  // repetition, frameCell for all of the frame's); their share of expected_particles is an estimate
  // (the summary's integral T times the density at the centre, or without T the one-point estimate).
  // The particles are the same as with N.
  uint64_t cells_bounded = 0;
  // Cells whose N needed the full count (subdivision): a feature of the TF inside the cell's range that
  // the summary's integrals do not settle (wedges; hexahedra the line rule does not settle), the clamp,
  // or a view too close for the summary's expansion.
  uint64_t cells_full_count = 0;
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

// The view-dependent part of a cell's plan, reused by every repetition of a frame.
struct FrameCell {
  double expected = 0;  // N, eq. 8 (0: no particles in any repetition)
  bool split = false;   // split into pieces near the eye (planned again when it draws particles)
  float tau_max = 0;    // the summary's, for the sampler's bound
  float jacobian = 0;   // likewise
  // The split into straight tetrahedra the full count settled on (0: N came without one), which
  // exact sampling takes its pieces from.
  uint8_t subdivision = 0;
  // Bit r: repetition zero_first + r draws no particle by the bound of N (frameCell tests the frame's
  // first 32 where most draw none), so planning it needs no count.
  uint32_t zero_repetitions = 0;
  uint32_t zero_first = 0;
};

// Everything the sampling loop needs about one cell in one repetition, prepared once.
struct CellPlan {
  uint64_t cell_id = 0;
  uint32_t repetition = 0;
  uint64_t count = 0;   // particles to draw
  double expected = 0;  // N, eq. 8
  // The whole cell by rejection (pieces empty): its map relative to `origin` (the first node), so tiny
  // cells far from the origin keep their Jacobian accurate.
  CellType type = CellType::Tetra;
  glm::dvec3 origin{0};
  CellMap map;             // position and scalar as polynomials: no shape functions per candidate
  double accept_max = 0;   // bound on rho |det J| over the cell
  double jacobian_hi = 1;  // bound on det J (1 for tetrahedra, whose uniform samples need none)
  bool uniform = true;     // one density everywhere (orthographic): `density`
  PointDensity density{};  // orthographic: the density (perspective: zero, unused)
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

  // The view-independent summary of a cell (what a CellCache keeps): its shape part, whose integrals
  // frameCell and plan add when they need the cell's N (`integrals` false until then).
  void summarizeShape(const Partition& part, size_t cell, CellSummary& out) const {
    GatheredCell g;
    g.gather(part, cell);
    tessera::summarizeShape(g, tau_, out);
  }
  // The frame's part of the plan from the cell's summary, for the frame's repetitions [first, first +
  // count): a cell whose count is zero in each of them by the cheap bound of N (as `plan` tests one)
  // gets N = 0 without the count; otherwise the summary is validated and its integrals are added if
  // missing. Counts the cell statistics (cells, skips, invalid, culled, split, clamped, bounded,
  // expected counts): call it once per cell and frame.
  FrameCell frameCell(const Partition& part, size_t cell, CellSummary& summary, uint32_t first_repetition,
                      uint32_t repetitions, GenerationStats& stats) const;
  // The repetition's part: draws the count and prepares sampling. False if the cell draws no
  // particle. Counts extremes and exactly sampled cells.
  // `count_stream`: the cell's stream of the repetition at its start, if the caller has it.
  bool planRepetition(const Partition& part, size_t cell, const FrameCell& frame, uint32_t repetition,
                      CellPlan& out, GenerationStats& stats, CellRandom* count_stream = nullptr) const;

  // All of it for one repetition (`cached`: the cell's summary, if known; its integrals are added if
  // the cell needs N and they are missing). The count is the same as frameCell + planRepetition give;
  // only cells_bounded and the expected count of those cells differ.
  bool plan(const Partition& part, size_t cell, uint32_t repetition, CellPlan& out, GenerationStats& stats,
            CellSummary* cached = nullptr) const;

  // Draws particle `sample` (< plan.count) of the plan from its own random numbers. False if the
  // bounded rejection gave up (counted). Particles are counted in stats.particles.
  bool drawParticle(const CellPlan& plan, uint64_t sample, Particle& out, GenerationStats& stats) const;

  // Particles [first, last) of a plan, calling sink(const Particle&) for each: the same particles
  // whatever the split of [0, plan.count) into ranges and whichever thread draws which.
  template <class Sink>
  void generateRange(const CellPlan& plan, uint64_t first, uint64_t last, GenerationStats& stats,
                     Sink&& sink) const {
    if (!plan.pieces.empty()) {
      Particle particle;
      for (uint64_t k = first; k < last; ++k)
        if (drawFromPieces(plan, k, particle, stats)) sink(particle);
      return;
    }
    switch (plan.type) {
      case CellType::Tetra:
        return plan.uniform ? drawRange<CellType::Tetra, true>(plan, first, last, stats, sink)
                            : drawRange<CellType::Tetra, false>(plan, first, last, stats, sink);
      case CellType::Hexahedron:
        return plan.uniform ? drawRange<CellType::Hexahedron, true>(plan, first, last, stats, sink)
                            : drawRange<CellType::Hexahedron, false>(plan, first, last, stats, sink);
      case CellType::Wedge:
        return plan.uniform ? drawRange<CellType::Wedge, true>(plan, first, last, stats, sink)
                            : drawRange<CellType::Wedge, false>(plan, first, last, stats, sink);
      case CellType::Pyramid:
        return plan.uniform ? drawRange<CellType::Pyramid, true>(plan, first, last, stats, sink)
                            : drawRange<CellType::Pyramid, false>(plan, first, last, stats, sink);
    }
  }

  // Generates all particles of one cell.
  template <class Sink>
  void generate(const Partition& part, size_t cell, uint32_t repetition, GenerationStats& stats,
                Sink&& sink) const {
    thread_local CellPlan p;  // its vectors keep their capacity from cell to cell
    if (plan(part, cell, repetition, p, stats)) generateRange(p, 0, p.count, stats, sink);
  }

  const GeneratorSettings& settings() const { return settings_; }
  const OpticalDepthTable& table() const { return tau_; }

 private:
  // What the view says about a cell's bounding sphere, before N is known.
  struct ViewCheck {
    bool culled = false, split = false, may_clamp = false;
    glm::dvec3 center{0};  // absolute
    double radius = 0;
    double inv_hi = 0;       // >= 1 / (A dt) over the ball
    double n_hi = 0;         // >= N (and >= any N the full count computes)
    double volume_hi = 0;    // >= the cell's volume
    double clamp_ratio = 0;  // tau_max / (the cap's lower bound over the ball): > 1 where it may clamp
  };
  ViewCheck check(const Partition& part, size_t cell, const glm::dvec3& origin, const CellSummary& s) const;
  // True if the count drawn from `count_stream` (the cell's stream of the repetition, at its start; left
  // there) is zero for every N below the check's bound.
  bool zeroByBound(CellRandom& count_stream, const ViewCheck& v) const;
  // Counts a cell settled by the bound, with an estimate of its N: the summary's T (or its one-point
  // estimate, cell_summary.h) times the density at the centre (capped where the clamp may act, which
  // it also counts).
  void countBounded(const CellSummary& s, const ViewCheck& v, GenerationStats& stats) const;
  // Completes the summary of a cell the bound did not settle: validates it (false, counted, if it is
  // invalid) unless it is culled, and adds its integrals where N will be taken from them and they are
  // missing (`gathered`: the cell, if already gathered).
  bool complete(const Partition& part, size_t cell, const ViewCheck& v, CellSummary& s,
                GenerationStats& stats, const GatheredCell* gathered = nullptr) const;
  // N from the summary, or the full count; counts the cell's statistics.
  FrameCell frameFromCheck(const Partition& part, size_t cell, const CellSummary& s, const ViewCheck& v,
                           GenerationStats& stats) const;
  // Counts a skipped cell's status; true if the summary is Ok.
  static bool countStatus(const CellSummary& s, GenerationStats& stats);
  CellCount fullCount(const GatheredCell& g, GenerationStats& stats) const;
  // The plan's cell (type, origin, the view's density) with no pieces yet.
  void setUp(CellPlan& p, const GatheredCell& g) const;
  bool planSplit(CellPlan& p, const CellShape& shape, GenerationStats* stats) const;
  bool planExact(CellPlan& p, const CellShape& shape, double expected, int subdivision) const;
  // Adds a straight tetrahedron (local coordinates) with expected count n as a piece of the plan.
  void addPiece(CellPlan& p, const SubTet& tet, double n) const;
  bool drawInPiece(const CellPlan& plan, const TetPiece& piece, CellRandom& rng, Particle& out,
                   GenerationStats& stats) const;
  bool drawFromPieces(const CellPlan& plan, uint64_t sample, Particle& out, GenerationStats& stats) const;
  __attribute__((always_inline)) double tauAt(double s) const { return tau_.at(s); }

  // One candidate of the whole-cell rejection sampler from 4 uniforms r (half a block): a point uniform in
  // the parametric domain (r[0..2]) and the acceptance test rho(x) |det J| / accept_max (r[3]). The
  // point and scalar go to `out`, rho |det J| to `weight`; true if accepted. Everything is evaluated
  // whatever the outcome, so a loop over candidates has no data-dependent branch.
  template <CellType T, bool Uniform>
  bool test(const CellPlan& p, const std::array<double, 4>& r, Particle& out, double& weight) const {
    const glm::dvec3 q = candidatePoint<T>(r[0], r[1], r[2]);
    const double scalar = CellMap::evaluate<T>(p.map.s, q);
    const glm::dvec3 x = positionOf<T>(p, q);
    return judge<T, Uniform>(p, q, r[3], scalar, tauAt(scalar), x, densityAt<Uniform>(x), out, weight);
  }
  // The candidate's parts, which the staged loop of drawRange runs lane by lane (the same expressions,
  // so the same bits): the point in the parametric domain from three uniforms, its position and the
  // view's density there (perspective), and the acceptance test at it with uniform r3, its scalar
  // and tau.
  template <CellType T>
  static glm::dvec3 candidatePoint(double r0, double r1, double r2);
  template <CellType T>
  __attribute__((always_inline)) static glm::dvec3 positionOf(const CellPlan& p, const glm::dvec3& q) {
    return p.origin + CellMap::evaluate<T>(p.map.x, q);
  }
  template <bool Uniform>
  __attribute__((always_inline)) PointDensity densityAt(const glm::dvec3& x) const {
    if constexpr (Uniform)
      return {};  // the plan's own (p.density) is used
    else
      return density_.at(x);
  }
  template <CellType T, bool Uniform>
  bool judge(const CellPlan& p, const glm::dvec3& q, double r3, double scalar, double tau,
             const glm::dvec3& x, const PointDensity& d, Particle& out, double& weight) const;
  // The first candidate's uniforms of `sample`, from its pair's block (CellRandom::pairBlock).
  std::array<double, 4> firstCandidate(const CellPlan& p, uint64_t sample) const {
    return CellRandom::uniforms32Of(
        CellRandom::pairBlock(settings_.seed, p.cell_id, p.repetition, sample >> 1), sample & 1);
  }
  // The later candidates of `sample` (attempts 1, 2, ...), from its own stream, two per block.
  template <CellType T, bool Uniform>
  bool drawRetries(const CellPlan& p, uint64_t sample, Particle& out, GenerationStats& stats) const {
    CellRandom rng(settings_.seed, p.cell_id, p.repetition, sample);
    for (uint32_t a = 1; a < settings_.max_attempts_per_particle; ++a) {
      double weight;
      if (test<T, Uniform>(p, rng.uniforms32(), out, weight)) return accepted(p, weight, stats);
    }
    ++stats.particles_given_up;
    return false;
  }
  template <CellType T, bool Uniform>
  bool drawOne(const CellPlan& p, uint64_t sample, Particle& out, GenerationStats& stats) const {
    double weight;
    if (test<T, Uniform>(p, firstCandidate(p, sample), out, weight)) return accepted(p, weight, stats);
    return drawRetries<T, Uniform>(p, sample, out, stats);
  }
  static bool accepted(const CellPlan& p, double weight, GenerationStats& stats) {
    if (weight > p.accept_max) ++stats.bound_exceeded;  // would mean a bound is not rigorous
    ++stats.particles;
    return true;
  }
  // The samples' first candidates kLanes at a time, from their pairs' blocks, in stages that each run
  // over all lanes (random numbers, points and scalars, tau, the test), so no stage waits on one
  // candidate's latency chain; then, in sample order, the accepted ones are emitted and the others
  // continue from their streams one attempt at a time. The same particles as drawOne for each sample.
  template <CellType T, bool Uniform, class Sink>
  void drawRange(const CellPlan& p, uint64_t first, uint64_t last, GenerationStats& stats, Sink& sink) const {
    constexpr uint64_t kLanes = 16;
    double r[4][kLanes], scalar[kLanes], tau[kLanes], weights[kLanes];
    glm::dvec3 q[kLanes], x[kLanes];
    PointDensity d[kLanes];
    Particle candidates[kLanes];
    bool ok[kLanes];
    // Lane i is sample k0 + i: a pair's block serves its two samples (one where the range starts or
    // ends inside the pair; a pair across two batches keeps its block).
    std::array<uint64_t, 4> block;
    for (uint64_t k0 = first, n; k0 < last; k0 += n) {
      n = std::min(kLanes, last - k0);
      for (uint64_t i = 0; i < n; ++i) {
        const uint64_t k = k0 + i;
        if (k == first || !(k & 1))
          block = CellRandom::pairBlock(settings_.seed, p.cell_id, p.repetition, k >> 1);
        const auto u = CellRandom::uniforms32Of(block, k & 1);
        for (size_t j = 0; j < 4; ++j) r[j][i] = u[j];
      }
      for (uint64_t i = 0; i < n; ++i) {
        q[i] = candidatePoint<T>(r[0][i], r[1][i], r[2][i]);
        scalar[i] = CellMap::evaluate<T>(p.map.s, q[i]);
      }
      for (uint64_t i = 0; i < n; ++i) tau[i] = tauAt(scalar[i]);
      for (uint64_t i = 0; i < n; ++i) x[i] = positionOf<T>(p, q[i]);
      for (uint64_t i = 0; i < n; ++i) d[i] = densityAt<Uniform>(x[i]);
      for (uint64_t i = 0; i < n; ++i)
        ok[i] = judge<T, Uniform>(p, q[i], r[3][i], scalar[i], tau[i], x[i], d[i], candidates[i], weights[i]);
      for (uint64_t i = 0; i < n; ++i) {
        if (ok[i]) {
          accepted(p, weights[i], stats);
          sink(candidates[i]);
          continue;
        }
        if (drawRetries<T, Uniform>(p, k0 + i, candidates[i], stats)) sink(candidates[i]);
      }
    }
  }

  const OpticalDepthTable& tau_;
  const View& view_;
  GeneratorSettings settings_;
  ViewDensity density_;
  PiecewiseLinear g_;
  // The view frustum's side planes (n . x + offset >= 0 inside, n unit) and the near plane.
  std::array<glm::dvec3, 4> side_normal_{};
  std::array<double, 4> side_offset_{};
};

// ---- the sampler's inner loop ------------------------------------------------------------------

template <CellType T>
inline __attribute__((always_inline)) glm::dvec3 ParticleGenerator::candidatePoint(double r0, double r1,
                                                                                   double r2) {
  if constexpr (T == CellType::Tetra) {
    // Uniform in the tetrahedron: the spacings of three sorted uniforms (branch-free min/max sort).
    const double lo = std::min(r0, r1), hi = std::max(r0, r1);
    const double a = std::min(lo, r2), c = std::max(hi, r2), b = std::max(lo, std::min(hi, r2));
    return {a, b - a, c - b};
  } else if constexpr (T == CellType::Wedge) {
    // Uniform in the triangle by folding the unit square, times a uniform w.
    return r0 + r1 > 1.0 ? glm::dvec3(1.0 - r0, 1.0 - r1, r2) : glm::dvec3(r0, r1, r2);
  } else {
    return {r0, r1, r2};
  }
}

// Forced inline: GCC kept it out of line (the staged loop and the retries both call it), a call per
// candidate; inlined, spx's generation took 0.54 s against 0.61 s (docs/BENCHMARKS.md).
template <CellType T, bool Uniform>
inline __attribute__((always_inline)) bool ParticleGenerator::judge(const CellPlan& p, const glm::dvec3& q,
                                                                    double r3, double scalar, double tau,
                                                                    const glm::dvec3& x,
                                                                    const PointDensity& d, Particle& out,
                                                                    double& weight) const {
  const double bound = r3 * p.accept_max;
  // Three tests, all of which must pass: the density's bound in the cell times det J's bound (what
  // accept_max was made from), times det J at the point, and the density at the point (perspective).
  // With rigorous bounds the last implies the others; they stop a weight that rounding lifts above a
  // bound from being accepted.
  const double rho_hi = Uniform ? p.density(tau) : std::min(tau * p.inv_hi, p.rho_max_hi);
  double j = 1.0;
  if constexpr (T != CellType::Tetra) j = std::abs(p.map.jacobian(q));
  out.position = x;
  out.scalar = scalar;
  weight = Uniform ? rho_hi * j : d(tau) * j;
  return (bound < rho_hi * p.jacobian_hi) & (bound < rho_hi * j) & (bound < weight);
}

}  // namespace tessera
