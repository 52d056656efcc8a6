// Cells near the eye and the camera inside the volume, with strong depth gradients of the scalar
// (issue 7): cells spanning depths 1 to 2 were counted with the product of the means of
// min(tau, cap) and of the perspective weight (-19 % / +28 % at a depth ratio of 1.9), and cells
// split near the eye with a linearised field. Here the image is checked against the reference ray
// caster block by block.
//
// Statistics: a pixel's value is the mean of L^2 R sub-pixel coverages, independent Bernoulli(p_i)
// with p_i the opacity of the sub-pixel's ray bundle (Poisson counts, eqs. 4, 12-15); the reference,
// supersampled, gives p_i up to its own discretisation error (below 1e-3 here). For a block of pixels
// the mean has variance sum p_i (1 - p_i) / (L^2 R |block|^2), so sum over blocks of squared
// standardised differences is chi-square with (number of blocks) degrees of freedom: it must stay
// below the 1e-4 quantile (false-alarm rate 1e-4 per view), and the overall mean within 5 standard
// deviations (6e-7).
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/model/camera.h"
#include "compute/reference/reference_raycaster.h"
#include "tests/support/box_mesh.h"
#include "tests/support/particle_images.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

// Upper quantile of chi-square with k degrees of freedom at false-alarm rate 1e-4 (Wilson-Hilferty).
double chiSquareCritical(int k) {
  const double z = 3.719, a = 2.0 / (9.0 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

struct NearEyeScene {
  const char* name;
  Camera camera;
  bool trilinear;  // a field that is not affine inside the hexahedra
};

}  // namespace

TEST_CASE(
    "near the eye and inside the volume, with the scalar rising with depth, PBVR matches the reference") {
  Camera inside;
  inside.eye = {0.5, 0.5, 0.9};
  inside.center = {0.5, 0.5, 0.0};
  inside.up = {0, 1, 0};
  inside.fovy_deg = 60;
  inside.near_dist = 0.01;
  Camera close = inside;
  close.eye = {0.55, 0.45, 1.3};
  close.fovy_deg = 45;
  const NearEyeScene scenes[] = {{"camera inside", inside, false},
                                 {"camera inside, trilinear field", inside, true},
                                 {"camera close to the volume", close, false},
                                 {"camera close, trilinear field", close, true}};
  const int pixels = 48, block = 6, level = 4, reps = 4;
  for (const NearEyeScene& sc : scenes) {
    // Coarse hexahedra (edge 1/4) so that cells near the eye span depth ratios of 1.5 to 3 and more.
    const Partition mesh = test::boxMesh(
        test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {4, 4, 4}, [&](const glm::dvec3& x) {
          const double depth_term = 1.0 - x.z;  // rises away from the eye
          return sc.trilinear ? depth_term * (0.4 + 0.6 * x.x * x.y) : depth_term;
        });
    // Opacity from 0 at s = 0 to 0.35 at s = 1, and a step at 0.6: the depth gradient of the density
    // is strong inside every cell.
    const TransferFunction tf = test::makeTf({{0.0, 0.0}, {0.6, 0.12}, {0.6, 0.3}, {1.0, 0.35}});
    const View view(sc.camera, pixels, pixels, mesh.bounds());
    GeneratorSettings gs;
    gs.level = level;
    gs.dt = 0.1;
    const test::CoverageImage img =
        test::renderCoverage(std::span<const Partition>(&mesh, 1), tf, view, gs, reps);
    ReferenceOptions ro;
    ro.supersample = 3;
    ro.step = 0.004;
    const RadianceImage ref =
        renderReferenceRadiance(std::span<const Partition>(&mesh, 1), tf, view, {0, 0, 0}, gs.dt, ro);
    double chi2 = 0, mean = 0, ref_mean = 0, var_total = 0;
    int blocks = 0;
    for (int by = 0; by < pixels; by += block)
      for (int bx = 0; bx < pixels; bx += block) {
        double p = 0, r = 0, var = 0;
        for (int y = by; y < by + block; ++y)
          for (int x = bx; x < bx + block; ++x) {
            const size_t i = size_t(y) * pixels + size_t(x);
            p += img.value[i];
            r += ref.rgb[i].x;
            var += ref.rgb[i].x * (1 - ref.rgb[i].x) / (level * level * reps);
          }
        const double n = double(block * block);
        mean += p;
        ref_mean += r;
        var_total += var;
        // A floor for blocks the reference sees as empty: one covered sample in the block.
        var = std::max(var / (n * n), 1.0 / (level * level * reps * n * n));
        chi2 += (p / n - r / n) * (p / n - r / n) / var;
        ++blocks;
      }
    const double n_all = double(pixels * pixels);
    const double sigma = std::sqrt(var_total) / n_all;
    INFO(sc.name << ": mean opacity " << mean / n_all << ", reference " << ref_mean / n_all << " +- "
                 << 5 * sigma << "; block chi-square " << chi2 << " for " << blocks << " blocks; particles "
                 << img.stats.particles << ", split cells " << img.stats.cells_split);
    CHECK(img.stats.particles_given_up == 0);
    CHECK(img.stats.cells_split > 0);
    CHECK(std::abs(mean - ref_mean) / n_all < 5 * sigma);
    CHECK(chi2 < chiSquareCritical(blocks));
  }
}
