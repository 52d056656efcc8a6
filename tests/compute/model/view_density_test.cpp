// The view's density bounds over a cell's corners (view_density.h): they hold at every point of the
// corners' hull, and the sampler's upper bounds alone are over's, bit for bit.
#include "compute/model/view_density.h"

#include <array>
#include <cmath>
#include <cstring>
#include <span>

#include <glm/glm.hpp>
#include "support/catch.h"

#include "common/base/counter_rng.h"
#include "common/model/camera.h"

using namespace tessera;

namespace {

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST_CASE("the bounds over a hull hold inside it, and overUpper is over's upper part to the bit") {
  for (const bool orthographic : {false, true}) {
    INFO((orthographic ? "orthographic" : "perspective"));
    Bounds scene;
    scene.extend(glm::dvec3(-1, -1, -1));
    scene.extend(glm::dvec3(1, 1, 1));
    const Camera cam = Camera::framing(scene, 1.0, 25, 15, 1.0, orthographic);
    const View view(cam, 800, 600, scene);
    const ViewDensity density(view, 3, 0.05);
    CellRandom rng(4, 2, 0);
    int behind_near = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      // Eight corners of a cell of random size anywhere in the scene, some reaching the near plane.
      const double size = trial % 4 == 0 ? 2.0 : trial % 4 == 1 ? 0.3 : 0.05;
      const glm::dvec3 at =
          trial % 4 == 1 ? view.eye() - glm::dvec3(0.15)  // around the eye, across the near plane
                         : glm::dvec3(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
      // 4, 5, 6 or 8 corners (a tetrahedron, pyramid, wedge or hexahedron).
      const size_t n = std::array<size_t, 4>{4, 5, 6, 8}[size_t(trial / 4) % 4];
      std::array<glm::dvec3, 8> storage;
      const std::span<glm::dvec3> corners(storage.data(), n);
      for (glm::dvec3& c : corners) c = at + size * glm::dvec3(rng.uniform(), rng.uniform(), rng.uniform());
      const DensityBounds b = density.over(corners);
      const DensityBounds u = density.overUpper(corners);
      // They share their expressions: this guards against the two drifting apart.
      REQUIRE(sameBits(u.inv_hi, b.inv_hi));
      REQUIRE(sameBits(u.rho_max_hi, b.rho_max_hi));
      behind_near += b.depth_lo <= view.nearDistance();
      // Points of the hull: random convex combinations of the corners.
      for (int k = 0; k < 20; ++k) {
        glm::dvec3 x(0);
        double total = 0;
        std::array<double, 8> w;
        for (size_t i = 0; i < n; ++i) total += w[i] = -std::log(rng.uniform());
        for (size_t i = 0; i < n; ++i) x += (w[i] / total) * corners[i];
        // The bounds are widened by 1e-12 (ViewDensity::kRoundOff), far above the rounding of x and of
        // `at`: they must hold exactly.
        const PointDensity d = density.at(x);
        REQUIRE(d.inv_area_dt <= b.inv_hi);
        REQUIRE(d.inv_area_dt >= b.inv_lo);
        REQUIRE(d.rho_max <= b.rho_max_hi);
        REQUIRE(d.rho_max >= b.rho_max_lo);
        REQUIRE(d.cap() <= b.cap_hi);
        REQUIRE(d.cap() >= b.cap_lo);
        // Depths (behind the near plane seen as on it) within the corners' range, up to x's own
        // rounding (a few ulps of the coordinates: 1e-12 of the scene's size is far above it).
        const double depth = orthographic ? view.depthOf(x) : std::max(view.depthOf(x), view.nearDistance());
        REQUIRE(depth >= b.depth_lo - 1e-12);
        REQUIRE(depth <= b.depth_hi + 1e-12);
      }
    }
    if (!orthographic) CHECK(behind_near > 0);  // the near plane's clamp was exercised
  }
}
