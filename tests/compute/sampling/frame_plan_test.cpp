// A frame's plan (ParticleGenerator::frameCell, kept in a FramePlan across the frame's repetitions)
// draws exactly the particles that planning each repetition afresh draws, including the cells it
// settles without N because the bound of N gives them no particle in any of the frame's repetitions
// (and those cells draw none with their N either); from a summary with its shape only it adds the
// same validation and integrals a complete summary has, and only where it needs N.
#include <cstring>
#include <string>
#include <vector>

#include "support/catch.h"

#include "common/datasets/airflow.h"
#include "common/model/camera.h"
#include "compute/model/cell_summary.h"
#include "compute/sampling/particle_generator.h"
#include "tests/support/test_paths.h"

using namespace tessera;

namespace {

std::vector<Particle> drawAll(const ParticleGenerator& gen, const CellPlan& plan) {
  std::vector<Particle> out;
  GenerationStats stats;
  gen.generateRange(plan, 0, plan.count, stats, [&](const Particle& p) { out.push_back(p); });
  return out;
}

bool sameParticles(const std::vector<Particle>& a, const std::vector<Particle>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i].position, &b[i].position, sizeof a[i].position) != 0 ||
        std::memcmp(&a[i].scalar, &b[i].scalar, sizeof a[i].scalar) != 0)
      return false;
  return true;
}

}  // namespace

TEST_CASE("a frame's plan draws the particles of planning every repetition, cells settled by the bound too") {
  AirflowParams ap;
  ap.cells = 6000;
  ap.parts = 1;
  ap.cell_type = AirflowCellType::Mixed;  // all four cell types
  const Partition part = makeAirflowPartition(ap, 0, "pressure");
  double lo = INFINITY, hi = -INFINITY;
  for (float v : part.scalars) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  TransferFunction tf = TransferFunction::load(test::sourcePath("examples/tf/pressure.json"));
  tf.resolveRange(lo, hi);
  const OpticalDepthTable tau(tf);
  const Bounds bounds = part.bounds();

  // A small perspective canvas (most cells expect well below one particle, so many are settled by
  // the bound) and a close one (few are); the frame's repetitions start at 5, not 0, as a live
  // wall's later frames do.
  for (const double zoom : {1.0, 3.0}) {
    for (const CountMode mode : {CountMode::Poisson, CountMode::Paper}) {
      INFO("zoom " << zoom << ", count mode " << int(mode));
      const Camera camera = Camera::framing(bounds, 1.5, 30, 20, zoom, false);
      const View view(camera, 96, 64, bounds);
      GeneratorSettings gs;
      gs.level = 2;
      gs.dt = bounds.diagonal() / 60;
      gs.seed = 11;
      gs.count_mode = mode;
      const ParticleGenerator gen(tau, view, gs);
      constexpr uint32_t kFirst = 5, kRepetitions = 4;

      GenerationStats frame_stats;
      uint64_t settled = 0, drawing = 0, particles = 0, completed = 0, skipped = 0, with_n = 0;
      uint64_t lazily_settled = 0, settled_by_complete_only = 0, unvalidated = 0;
      bool all_same = true;
      for (size_t c = 0; c < part.cellCount(); ++c) {
        CellSummary summary;
        summarizeCell(part, c, tau, summary);
        // The same cell from a summary with its shape only (a cache's first fill): frameCell adds the
        // integrals where it needs N, and they are those of the complete summary.
        CellSummary lazy;
        gen.summarizeShape(part, c, lazy);
        GenerationStats lazy_stats;
        const FrameCell from_lazy = gen.frameCell(part, c, lazy, kFirst, kRepetitions, lazy_stats);
        const uint64_t bounded_before = frame_stats.cells_bounded;
        const FrameCell frame = gen.frameCell(part, c, summary, kFirst, kRepetitions, frame_stats);
        const bool was_settled = frame_stats.cells_bounded > bounded_before;
        settled += was_settled;
        if (was_settled) {
          CHECK(frame.expected == 0);
          // The bound is right: with the cell's N (a frame of no repetitions never settles by the
          // bound), each of the frame's count draws is zero.
          GenerationStats unused;
          const FrameCell exact = gen.frameCell(part, c, summary, kFirst, 0, unused);
          for (uint32_t r = kFirst; r < kFirst + kRepetitions; ++r) {
            CellRandom rng(gs.seed, part.cellId(c).value, r);
            if (drawCount(mode, exact.expected, rng) != 0) all_same = false;
          }
          with_n += exact.expected > 0;
        }
        // The lazy summary's bound of N may be looser (a hexahedron's det J bound is Hadamard's until it
        // is validated), so it may compute the N of a cell the complete summary settles: that N draws
        // zero in each repetition. Otherwise both give the same N.
        const bool lazy_settled = lazy_stats.cells_bounded > 0;
        if (was_settled && !lazy_settled) {
          for (uint32_t r = kFirst; r < kFirst + kRepetitions; ++r) {
            CellRandom rng(gs.seed, part.cellId(c).value, r);
            if (drawCount(mode, from_lazy.expected, rng) != 0) all_same = false;
          }
          ++settled_by_complete_only;
        } else {
          all_same = all_same &&
                     std::memcmp(&from_lazy.expected, &frame.expected, sizeof frame.expected) == 0 &&
                     from_lazy.subdivision == frame.subdivision;
        }
        if (lazy_settled && !was_settled) all_same = false;  // the complete summary's bound is the tighter
        // Computed, though N was not needed: the integrals, or a hexahedron's validation.
        if (lazy_settled && (lazy.integrals || (lazy.validated && part.types[c] == CellType::Hexahedron)))
          all_same = false;
        if (lazy_settled && part.types[c] == CellType::Hexahedron) ++unvalidated;
        if (lazy.integrals) {
          ++completed;
          all_same = all_same && lazy.validated && lazy.jacobian == summary.jacobian &&
                     lazy.integral == summary.integral && lazy.integral_error == summary.integral_error &&
                     lazy.moment[0] == summary.moment[0] && lazy.moment_error == summary.moment_error;
        } else {
          skipped += summary.ok();
        }
        lazily_settled += lazy_settled;
        for (uint32_t r = kFirst; r < kFirst + kRepetitions; ++r) {
          CellPlan fresh, reused;
          GenerationStats fresh_stats, reused_stats;
          const bool a = gen.plan(part, c, r, fresh, fresh_stats, &summary);
          const bool b = gen.planRepetition(part, c, frame, r, reused, reused_stats);
          if (a != b || (a && fresh.count != reused.count)) {
            all_same = false;
            continue;
          }
          if (!a) continue;
          if (was_settled) all_same = false;  // a settled cell must draw nothing
          ++drawing;
          const std::vector<Particle> pa = drawAll(gen, fresh), pb = drawAll(gen, reused);
          particles += pa.size();
          all_same = all_same && sameParticles(pa, pb);
        }
      }
      CHECK(all_same);
      // Both kinds of cell are there, and the ones settled are counted as such.
      CHECK(settled == frame_stats.cells_bounded);
      CHECK(settled > 100);
      CHECK(with_n > 100);  // settled cells that do expect particles, only not in these repetitions
      CHECK(drawing > 100);
      CHECK(particles > 1000);
      // Settled cells (and culled ones) never computed their integrals; the others did. Hexahedra
      // settled from the shape alone were never validated.
      CHECK(completed > 100);
      CHECK(skipped >= lazily_settled);
      CHECK(lazily_settled > 100);
      CHECK(unvalidated > 5);
      CHECK(settled_by_complete_only < settled / 4);
    }
  }
}
