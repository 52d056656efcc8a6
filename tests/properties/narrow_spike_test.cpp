// Transfer-function spikes much narrower than a cell's scalar range (issue 7): the bounded rejection
// loop used to give up particles silently (0.4 % at a half-width of 1e-3 of the cell's range, 20 % at
// 3e-4, 55 % at 1e-4, 73 % at 3e-5). Such cells are now sampled exactly (level, then a point on the
// level's slice), so no particle is given up, the count is the integral (within the table's tolerance) and
// the image is the reference's.
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/model/camera.h"
#include "compute/model/optical_depth_table.h"
#include "compute/model/tau_pieces.h"
#include "compute/reference/reference_raycaster.h"
#include "tests/support/box_mesh.h"
#include "tests/support/face_on_camera.h"
#include "tests/support/particle_images.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

constexpr double kCentre = 0.5;

// A triangular opacity spike of peak `alpha` and half-width `w` at s = 0.5.
TransferFunction spikeTf(double w, double alpha) {
  return test::makeTf({{0.0, 0.0}, {kCentre - w, 0.0}, {kCentre, alpha}, {kCentre + w, 0.0}, {1.0, 0.0}});
}

// The integral over s in [0, 1] of min(tau(s), cap) for the table's piecewise-linear tau: exact
// (trapezoids between the knots, split where tau crosses the cap).
double integralOfTable(const OpticalDepthTable& tau, double cap) {
  const auto s = tau.knots();
  const auto t = tau.values();
  double sum = 0;
  for (size_t k = 0; k + 1 < s.size(); ++k) {
    const double s0 = s[k], s1 = s[k + 1], t0 = t[k], t1 = t[k + 1];
    if (!(s1 > s0)) continue;
    if ((t0 - cap) * (t1 - cap) < 0) {
      const double sc = s0 + (cap - t0) / (t1 - t0) * (s1 - s0);
      sum += 0.5 * (std::min(t0, cap) + cap) * (sc - s0) + 0.5 * (cap + std::min(t1, cap)) * (s1 - sc);
    } else {
      sum += 0.5 * (std::min(t0, cap) + std::min(t1, cap)) * (s1 - s0);
    }
  }
  return sum;
}

}  // namespace

TEST_CASE(
    "spikes down to 1e-5 of a cell's range: no particle given up, the exact count, particles in the spike") {
  // A unit cube with s = z (so every cell type reproduces the field exactly and the volume
  // distribution of s is uniform on [0, 1]): E[count] = integral of min(tau, cap) ds / (A dt).
  const View view(test::faceOnCamera(3.0), 64, 64, Bounds{{0, 0, 0}, {1, 1, 1}});
  const int level = 2;
  const double dt = 0.01, l = 1.0 / 64, area = (l / level) * (l / level);
  const double cap = area * dt / std::pow(l / level, 3);  // A dt rho_max = L dt / l
  for (auto split : {test::BrickSplit::Tetra, test::BrickSplit::Hexahedron, test::BrickSplit::Wedge,
                     test::BrickSplit::Pyramid})
    for (double w : {1e-3, 3e-4, 1e-4, 3e-5, 1e-5}) {
      const Partition mesh =
          test::boxMesh(split, {0, 0, 0}, {1, 1, 1}, {1, 1, 1}, [](const glm::dvec3& x) { return x.z; });
      const TransferFunction tf = spikeTf(w, 0.9);
      const OpticalDepthTable tau(tf);
      GeneratorSettings gs;
      gs.level = level;
      gs.dt = dt;
      const ParticleGenerator gen(tau, view, gs);
      const double expected = integralOfTable(tau, cap) / (area * dt);
      const int reps = 100;
      GenerationStats all;
      double scalar_sum = 0;
      bool in_spike = true;
      for (int r = 0; r < reps; ++r) {
        GenerationStats stats;
        for (size_t c = 0; c < mesh.cellCount(); ++c)
          gen.generate(mesh, c, uint32_t(r), stats, [&](const Particle& p) {
            in_spike = in_spike && std::abs(p.scalar - kCentre) <= w * (1 + 1e-9);
            scalar_sum += p.scalar;
          });
        // The table's integral: every cell type counts by tetrahedra here, and those across more than
        // a few knots take tau's pieces with the cap, within 1e-5 of the exact tau (TauPieces), which
        // the table is within its tolerance of.
        if (r == 0)
          CHECK(stats.expected_particles ==
                Approx(expected).epsilon(OpticalDepthTable::kDefaultTolerance + TauPieces::kRelativeError));
        all.add(stats);
      }
      INFO((split == test::BrickSplit::Tetra        ? "tetrahedra"
            : split == test::BrickSplit::Hexahedron ? "hexahedron"
            : split == test::BrickSplit::Wedge      ? "wedges"
                                                    : "pyramids")
           << " half-width " << w << ": expected " << expected << " per repetition, mean "
           << double(all.particles) / reps);
      REQUIRE(expected > 10);
      CHECK(all.particles_given_up == 0);
      CHECK(all.cells_exact > 0);
      // Poisson counts: the mean of R repetitions has standard deviation sqrt(N / R); 5 of them.
      CHECK(std::abs(double(all.particles) / reps - expected) < 5 * std::sqrt(expected / reps));
      CHECK(in_spike);
      // The spike is symmetric and so is the volume distribution of s: mean scalar 0.5, to within
      // 5 standard errors (the scalar's deviation is at most w).
      CHECK(std::abs(scalar_sum / double(all.particles) - kCentre) <
            5 * w / std::sqrt(double(all.particles)));
    }
}

TEST_CASE(
    "the image of a spike shell down to 1e-5 of a cell's range matches the exact shell and the reference") {
  // The same cube seen face on: every pixel looks through the shell s = 0.5, whose optical depth is
  // 2 w ((1 - a) ln(1 - a) + a) / a / dt (reference_raycaster_test). Peak tau = 2.3 stays below the
  // cap L dt / l = 2.56, so the clamp does not act and PBVR must converge to it. Coverages of
  // sub-pixels are independent Bernoulli(p): the mean of M samples is within 5 sqrt(p (1 - p) / M)
  // (false-alarm rate below 6e-7 per check).
  const View view(test::faceOnCamera(3.0), 64, 64, Bounds{{0, 0, 0}, {1, 1, 1}});
  const double a = 0.9, dt = 0.01;
  const int level = 4, reps = 16;
  for (auto split : {test::BrickSplit::Tetra, test::BrickSplit::Hexahedron})
    for (double w : {1e-3, 1e-4, 1e-5}) {
      const Partition mesh =
          test::boxMesh(split, {0, 0, 0}, {1, 1, 1}, {1, 1, 1}, [](const glm::dvec3& x) { return x.z; });
      const TransferFunction tf = spikeTf(w, a);
      const double width = 0.5 * ((kCentre + w) - (kCentre - w));  // the knots as stored
      const double exact = -std::expm1(-2 * width * ((1 - a) * std::log1p(-a) + a) / a / dt);
      const RadianceImage ref =
          renderReferenceRadiance(std::span<const Partition>(&mesh, 1), tf, view, {0, 0, 0}, dt, {});
      double ref_mean = 0;
      for (const auto& p : ref.rgb) ref_mean += p.x;
      ref_mean /= double(ref.rgb.size());
      GeneratorSettings gs;
      gs.level = level;
      gs.dt = dt;
      const test::CoverageImage img =
          test::renderCoverage(std::span<const Partition>(&mesh, 1), tf, view, gs, reps);
      double mean = 0;
      for (double v : img.value) mean += v;
      mean /= double(img.value.size());
      const double samples = double(img.value.size()) * level * level * reps;
      const double bound = 5 * std::sqrt(exact * (1 - exact) / samples);
      INFO((split == test::BrickSplit::Tetra        ? "tetrahedra"
            : split == test::BrickSplit::Hexahedron ? "hexahedron"
            : split == test::BrickSplit::Wedge      ? "wedges"
                                                    : "pyramids")
           << " half-width " << w << ": PBVR " << mean << ", exact " << exact << " +- " << bound
           << ", reference " << ref_mean);
      CHECK(ref_mean == Approx(exact).epsilon(1e-6));
      CHECK(std::abs(mean - exact) < bound);
      CHECK(img.stats.particles_given_up == 0);
    }
}
