// Convergence on fine meshes (issue 7): the meshes this system is for have cells covering about one
// sub-pixel or less, where the paper's count rounding (eq. 9) made every image too opaque. A slab of
// opacity 1/2 meshed with cells covering 1 to 1024 sub-pixels must render its exact opacity, and the
// reference ray caster's, at L = 1, 2, 4, face on and at oblique and perspective views.
//
// Statistics: with Poisson counts the particles form a Poisson process, so the coverages of distinct
// sub-pixels are independent Bernoulli(p_i) with p_i the opacity of the sub-pixel's ray bundle (eqs.
// 4, 12-15). The mean over M samples (sub-pixels x repetitions) then has a standard deviation of at
// most sqrt(p (1 - p) / M) with p their mean opacity (Sum p_i (1 - p_i) <= M p (1 - p)); every bound
// below is 5 of those (false-alarm rate below 6e-7 per check, about 1e-5 for the whole file).
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include "support/catch.h"

#include "common/model/camera.h"
#include "compute/reference/reference_raycaster.h"
#include "tests/support/box_mesh.h"
#include "tests/support/face_on_camera.h"
#include "tests/support/particle_images.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

constexpr double kDepth = 0.1;  // slab [0, 1]^2 x [0, kDepth]
constexpr double kAlpha = 0.5;  // the slab's opacity face on (dt = kDepth)
constexpr int kPixels = 64;     // the canvas covers the slab's face exactly when seen face on

// One layer of n x n hexahedra (columns through the slab): face on, every particle of a cell lands in
// the cell's own sub-pixels, the case the issue measured (+39 % coverage at one sub-pixel per cell).
Partition slab(int n) {
  return test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, kDepth}, {n, n, 1},
                       [](const glm::dvec3&) { return 0.5; });
}

TransferFunction slabTf() {
  return test::makeTf({{0.0, kAlpha}, {1.0, kAlpha}});
}

GeneratorSettings settings(int level, uint64_t seed) {
  GeneratorSettings gs;
  gs.level = level;
  gs.dt = kDepth;
  gs.seed = seed;
  return gs;
}

// The mean of `values` over `pixels`, and its 5-sigma bound for `samples_per_pixel` Bernoulli samples.
struct Mean {
  double value = 0, bound = 0;
};
Mean meanOver(const std::vector<double>& values, const std::vector<size_t>& pixels, double samples_per_pixel,
              double expected) {
  Mean m;
  for (size_t i : pixels) m.value += values[i];
  m.value /= double(pixels.size());
  const double samples = samples_per_pixel * double(pixels.size());
  m.bound = 5.0 * std::sqrt(expected * (1 - expected) / samples);
  return m;
}

// Repetitions so that a configuration has at least 2^17 samples.
int repetitionsFor(int level, size_t pixels) {
  const double per_rep = double(level * level) * double(pixels);
  return std::max(1, int(std::ceil(131072.0 / per_rep)));
}

}  // namespace

TEST_CASE("face on, slabs of cells covering 1 to 1024 sub-pixels render opacity 1/2 at L = 1, 2, 4") {
  const TransferFunction tf = slabTf();
  const Partition reference_mesh = slab(8);
  const View view(test::faceOnCamera(), kPixels, kPixels, reference_mesh.bounds());
  std::vector<size_t> all(size_t(kPixels) * kPixels);
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  // The reference ray caster over the same slab: a constant medium is integrated exactly.
  const RadianceImage ref = renderReferenceRadiance(std::span<const Partition>(&reference_mesh, 1), tf, view,
                                                    {0, 0, 0}, kDepth, {});
  double ref_mean = 0;
  for (const auto& p : ref.rgb) ref_mean += p.x;
  ref_mean /= double(ref.rgb.size());
  CHECK(ref_mean == Approx(kAlpha).margin(1e-9));

  for (int level : {1, 2, 4})
    for (int sub_pixels : {1, 4, 16, 64, 256, 1024}) {
      // Cell side sqrt(sub_pixels) sub-pixels: n = kPixels L / sqrt(sub_pixels) cells per axis.
      const int n = int(kPixels * level / std::lround(std::sqrt(double(sub_pixels))));
      const Partition mesh = slab(n);
      const int reps = repetitionsFor(level, all.size());
      const test::CoverageImage img =
          test::renderCoverage(std::span<const Partition>(&mesh, 1), tf, view, settings(level, 7), reps);
      const Mean m = meanOver(img.value, all, double(level * level * reps), kAlpha);
      INFO("L = " << level << ", " << sub_pixels << " sub-pixels per cell (" << n << "^2 cells), R = " << reps
                  << ": mean opacity " << m.value << ", exact " << kAlpha << " +- " << m.bound);
      CHECK(std::abs(m.value - kAlpha) < m.bound);
      CHECK(std::abs(m.value - ref_mean) < m.bound);
      CHECK(img.stats.particles_given_up == 0);
    }
}

TEST_CASE("the paper's rounding (CountMode::Paper) is too opaque where a cell covers one sub-pixel") {
  // N = ln 2 per cell: eq. 9 gives the cell one particle with probability 0.69 (coverage 0.69) where
  // the opacity law says 1 - exp(-0.69) = 0.5. The option exists to compare the two; this shows what
  // it does and that the test above has power.
  const TransferFunction tf = slabTf();
  const Partition mesh = slab(kPixels * 2);
  const View view(test::faceOnCamera(), kPixels, kPixels, mesh.bounds());
  GeneratorSettings gs = settings(2, 7);
  gs.count_mode = CountMode::Paper;
  const test::CoverageImage img = test::renderCoverage(std::span<const Partition>(&mesh, 1), tf, view, gs, 8);
  std::vector<size_t> all(size_t(kPixels) * kPixels);
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const double expected = std::log(2.0);  // P(n >= 1) = N for N < 1
  const Mean m = meanOver(img.value, all, 4.0 * 8, expected);
  INFO("mean coverage " << m.value << " expected " << expected << " +- " << m.bound);
  CHECK(std::abs(m.value - expected) < m.bound);
}

TEST_CASE("oblique and perspective views of fine slabs match the exact slab opacity and the reference") {
  const TransferFunction tf = slabTf();
  struct ViewCase {
    const char* name;
    Camera camera;
  };
  Camera oblique = test::faceOnCamera();
  oblique.eye = glm::dvec3(0.5, 0.5, 0.0) + 2.0 * glm::normalize(glm::dvec3(0.45, 0.3, 1.0));
  oblique.ortho_height = 0.8;
  Camera perspective;
  perspective.eye = glm::dvec3(0.5, 0.5, 0.0) + 3.0 * glm::normalize(glm::dvec3(-0.4, 0.35, 1.0));
  perspective.center = {0.5, 0.5, 0.0};
  perspective.up = {0, 1, 0};
  perspective.fovy_deg = 14;
  for (const ViewCase& vc :
       {ViewCase{"oblique orthographic", oblique}, ViewCase{"oblique perspective", perspective}}) {
    const Partition reference_mesh = slab(8);
    const View view(vc.camera, kPixels, kPixels, reference_mesh.bounds());
    // Pixels whose central ray crosses the top and the bottom face well inside the slab: their exact
    // opacity is 1 - (1 - alpha)^(1 / cos theta), theta the ray's angle to the slab's normal.
    std::vector<size_t> inner;
    double exact = 0;
    for (int y = 0; y < kPixels; ++y)
      for (int x = 0; x < kPixels; ++x) {
        glm::dvec3 o, d;
        view.ray(x + 0.5, y + 0.5, o, d);
        const glm::dvec3 top = o + d * ((kDepth - o.z) / d.z), bottom = o + d * (-o.z / d.z);
        auto inside = [](const glm::dvec3& p) {
          return p.x > 0.05 && p.x < 0.95 && p.y > 0.05 && p.y < 0.95;
        };
        if (!inside(top) || !inside(bottom)) continue;
        inner.push_back(size_t(y) * kPixels + size_t(x));
        exact += 1.0 - std::pow(1.0 - kAlpha, 1.0 / std::abs(d.z));
      }
    REQUIRE(inner.size() > 1000);
    exact /= double(inner.size());
    const RadianceImage ref = renderReferenceRadiance(std::span<const Partition>(&reference_mesh, 1), tf,
                                                      view, {0, 0, 0}, kDepth, {});
    double ref_mean = 0;
    for (size_t i : inner) ref_mean += ref.rgb[i].x;
    ref_mean /= double(inner.size());
    INFO(vc.name << ": exact " << exact << ", reference " << ref_mean);
    CHECK(ref_mean == Approx(exact).margin(1e-6));
    for (int level : {1, 2, 4})
      for (int sub_pixels_per_side : {1, 4}) {
        // Cells of one sub-pixel, and of 4 x 4 sub-pixels, face on.
        const int n = kPixels * level / sub_pixels_per_side;
        const Partition mesh = slab(n);
        const int reps = repetitionsFor(level, inner.size());
        const test::CoverageImage img =
            test::renderCoverage(std::span<const Partition>(&mesh, 1), tf, view, settings(level, 11), reps);
        const Mean m = meanOver(img.value, inner, double(level * level * reps), exact);
        INFO("L = " << level << ", " << n << "^2 cells, R = " << reps << ": mean " << m.value << " +- "
                    << m.bound);
        CHECK(std::abs(m.value - exact) < m.bound);
        CHECK(std::abs(m.value - ref_mean) < m.bound);
        CHECK(img.stats.particles_given_up == 0);
      }
  }
}
