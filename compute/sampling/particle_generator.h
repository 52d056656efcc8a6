// Cell-by-cell particle generation (paper sections 3.1 and 4.2 B), streaming: particles are handed to
// a sink as they are drawn and never stored, so memory does not grow with the particle count.
//
// Per cell: skip cells whose scalar range maps to zero opacity, invalid (inverted, degenerate) cells
// and cells with non-finite values, and cells outside the view; count particles with eq. 8 and round
// with eq. 9; draw positions uniformly in space and accept them with probability rho(x) / rho_max_cell
// (rejection, bounded). All random numbers come from CellRandom(seed, global cell id, repetition).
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
#include "compute/model/optical_depth_table.h"
#include "compute/model/particle_count.h"

namespace tessera {

struct GeneratorSettings {
  int level = 1;      // sub-pixel level L
  double dt = 1;      // reference length of the transfer function
  uint64_t seed = 1;  // random seed (same seed -> same image, bit for bit)
  // Bound on the rejection loop: attempts per particle before it is given up (and counted).
  uint32_t max_attempts_per_particle = 4096;
};

struct GenerationStats {
  uint64_t cells = 0;               // cells visited
  uint64_t cells_empty = 0;         // zero opacity over their scalar range (no work)
  uint64_t cells_invalid = 0;       // inverted or degenerate
  uint64_t cells_nonfinite = 0;     // NaN / Inf scalar at a node
  uint64_t cells_culled = 0;        // entirely outside the view
  uint64_t particles = 0;           // particles generated
  uint64_t particles_given_up = 0;  // rejection loop exhausted its bound
  uint64_t bound_exceeded = 0;      // accepted samples whose density exceeded the estimated maximum
  double expected_particles = 0;    // sum of eq. 8 over the cells
  void add(const GenerationStats& o);
};

struct Particle {
  glm::dvec3 position;
  double scalar;
};

// A tetrahedron with its own pixel length, for cells that span a wide range of depths (near the eye).
struct TetPiece {
  std::array<glm::dvec3, 4> x;
  std::array<double, 4> s;
  uint64_t count = 0;
  double accept_max = 0;  // bound on min(tau, cap) * A(x_c) / A(x) over the piece
  double tau_cap = 0;
  double footprint_center = 0;  // View::pixelFootprint at the piece's centroid
};

// Everything the sampling loop needs about one cell, prepared once per cell and repetition.
struct CellPlan {
  CellType type = CellType::Tetra;
  int n = 0;
  std::array<glm::dvec3, geom::kMaxNodes> nodes{};
  std::array<double, geom::kMaxNodes> values{};
  uint64_t count = 0;     // particles to draw (eq. 9)
  double accept_max = 0;  // bound on |det J| * g(s) used by the rejection test
  double tau_cap = 0;
  bool weighted = false;        // perspective: the cross-section weight A(x_c) / A(x) applies
  double footprint_center = 0;  // View::pixelFootprint at the centroid
  // Cells whose far side is more than kDepthRatio times deeper than their near side are split into
  // tetrahedra, each with the pixel length at its own depth (a particle covers one sub-pixel at its
  // depth: eq. 4's cross-section grows as depth^2). `pieces` is then used instead of the fields above.
  bool split = false;
  std::vector<TetPiece> pieces;
};

// A cell is split when its depth range exceeds kDepthRatio; its tetrahedra are refined (8 children)
// until each piece's range is within kPieceDepthRatio, and inside a piece the remaining variation of
// the cross-section is corrected by the weight A(x_c) / A(x) in both the count and the sampling
// (its maximum over a piece, at a corner for these convex-ish ratios, times kWeightMargin bounds it).
inline constexpr double kDepthRatio = 2.0;
inline constexpr double kPieceDepthRatio = 1.5;
inline constexpr double kWeightMargin = 1.05;

class ParticleGenerator {
 public:
  ParticleGenerator(const OpticalDepthTable& tau, const View& view, const GeneratorSettings& settings);

  // Prepares cell `cell` of `part` for `repetition`: false if it produces no particles (counted in stats).
  bool plan(const Partition& part, size_t cell, CellRandom& rng, CellPlan& out, GenerationStats& stats) const;
  // Draws one particle (bounded rejection). False if the bound was exhausted.
  bool draw(const CellPlan& plan, CellRandom& rng, Particle& out, GenerationStats& stats) const;
  bool drawInPiece(const TetPiece& piece, CellRandom& rng, Particle& out, GenerationStats& stats) const;

  // Generates all particles of one cell, calling sink(const Particle&) for each.
  template <class Sink>
  void generate(const Partition& part, size_t cell, uint32_t repetition, GenerationStats& stats,
                Sink&& sink) const {
    CellRandom rng(settings_.seed, part.cellId(cell).value, repetition);
    CellPlan p;
    if (!plan(part, cell, rng, p, stats)) return;
    Particle particle;
    if (p.split) {
      for (const TetPiece& piece : p.pieces)
        for (uint64_t i = 0; i < piece.count; ++i)
          if (drawInPiece(piece, rng, particle, stats)) sink(particle);
      return;
    }
    for (uint64_t i = 0; i < p.count; ++i) {
      if (draw(p, rng, particle, stats)) sink(particle);
    }
  }

  const GeneratorSettings& settings() const { return settings_; }

 private:
  DensityParams densityAt(const glm::dvec3& x) const;
  void planSplit(CellPlan& p, CellRandom& rng, GenerationStats& stats) const;

  const OpticalDepthTable& tau_;
  const View& view_;
  GeneratorSettings settings_;
};

}  // namespace tessera
