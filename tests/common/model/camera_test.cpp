// The framing camera: the data's box fits the canvas in both directions, from every azimuth, and fills
// a wide canvas across (not only top to bottom).
#include "common/model/camera.h"

#include "support/catch.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "tests/support/vtk_test_files.h"

using namespace tessera;

namespace {

// The extent of the box's projected corners in canvas pixels.
struct Extent {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
};
Extent projectedCorners(const Bounds& b, const View& view) {
  Extent e;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 p(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
    double px = 0, py = 0, depth = 0;
    REQUIRE(view.project(p, px, py, depth));
    e.x0 = std::min(e.x0, px), e.x1 = std::max(e.x1, px), e.y0 = std::min(e.y0, py),
    e.y1 = std::max(e.y1, py);
  }
  return e;
}

}  // namespace

TEST_CASE("the framing camera keeps every corner of the box on the canvas from every azimuth") {
  const Bounds box{{-4, -1, -0.5}, {4, 1, 0.5}};  // a channel, long in x
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{512, 512}, {7800, 2200}, {300, 900}})
    for (bool ortho : {false, true})
      for (double elevation : {0.0, 25.0, -60.0})
        for (double azimuth = 0; azimuth < 360; azimuth += 15) {
          INFO(w << "x" << h << (ortho ? " ortho" : "") << " elevation " << elevation << " azimuth "
                 << azimuth);
          const View view(Camera::framing(box, double(w) / h, azimuth, elevation, 1.0, ortho), w, h, box);
          const Extent e = projectedCorners(box, view);
          CHECK(e.x0 >= 0);
          CHECK(e.x1 <= w);
          CHECK(e.y0 >= 0);
          CHECK(e.y1 <= h);
        }
}

TEST_CASE("on a wide canvas a wide box fills the width, not a third of it") {
  // The 4x2 wall's canvas; seen from the front the channel is wider than tall.
  const Bounds box{{-4, -1, -0.5}, {4, 1, 0.5}};
  for (bool ortho : {false, true}) {
    const View view(Camera::framing(box, 7800.0 / 2200.0, 0, 0, 1.0, ortho), 7800, 2200, box);
    const Extent e = projectedCorners(box, view);
    // Fitting the bounding sphere to the height (the old framing) filled 0.27 of the width here; fitting
    // the box from every azimuth (so an orbit keeps its distance) fills 0.57 in perspective.
    CHECK((e.x1 - e.x0) / 7800 > 0.5);
  }
}

TEST_CASE("the framing distance does not change along an orbit, so frame k equals the one-frame framing") {
  const Bounds box{{0, 0, 0}, {3, 1, 2}};
  const Camera a = Camera::framing(box, 1.7, 0, 20), b = Camera::framing(box, 1.7, 137, 20);
  CHECK(std::abs(glm::length(a.eye - a.center) - glm::length(b.eye - b.center)) < 1e-12);
  // Zoom moves closer by exactly its factor.
  const Camera z = Camera::framing(box, 1.7, 0, 20, 2.0);
  CHECK(glm::length(z.eye - z.center) == Approx(glm::length(a.eye - a.center) / 2).epsilon(1e-12));
}

// Found by fuzzing camera files (tests/fuzz/fuzz_camera.cpp, docs/ROBUSTNESS.md): finite coordinates
// whose differences squared overflow gave a NaN view, and a render of nothing with status 0.
TEST_CASE("a camera file too large for double precision is refused, naming the file") {
  test::ScratchDir dir;
  const auto good = dir.write("good.json", R"({"eye": [1e100, 0, 0], "center": [0, 0, 0], "fovy": 20})");
  const Camera c = Camera::load(good);
  const View view(c, 64, 48, Bounds{});
  double px = 0, py = 0, depth = 0;
  REQUIRE(view.project(glm::dvec3(0, 0, 0), px, py, depth));
  CHECK(px == Approx(32));
  CHECK(py == Approx(24));
  for (const char* text : {R"({"eye": [1e308, 0, 0], "center": [-1e308, 0, 0]})",
                           R"({"eye": [1e200, 0, 0], "center": [0, 0, 0]})",
                           R"({"eye": [0, 0, 5], "center": [0, 0, 0], "up": [1e300, 1e300, 0]})"}) {
    const auto path = dir.write("huge.json", text);
    CHECK_THROWS_WITH(Camera::load(path),
                      Catch::Contains(path + ": eye, center and up are too large for a view"));
  }
}
