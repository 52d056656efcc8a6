// The scene rules: validation before any data is loaded, resolution once the data's extent is known.
#include "common/scene/scene.h"

#include "support/catch.h"

#include <fstream>

#include "common/base/error.h"
#include "tests/support/test_paths.h"

using namespace tessera;
using Catch::Contains;

namespace {

SceneOptions spx() {
  SceneOptions o;
  o.data = {test::testData("spx.vtk")};
  return o;
}

DataExtent unitExtent() {
  DataExtent e;
  e.bounds = Bounds{{0, 0, 0}, {2, 1, 1}};
  e.smin = -1;
  e.smax = 3;
  return e;
}

}  // namespace

TEST_CASE("bad options are refused before the data is read, naming the option") {
  const std::vector<std::pair<std::function<void(SceneOptions&)>, std::string>> cases = {
      {[](SceneOptions& o) { o.level = 0; }, "'--level' expects an integer in [1, 64]"},
      {[](SceneOptions& o) { o.level = 65; }, "'--level' expects an integer in [1, 64]"},
      {[](SceneOptions& o) { o.repetitions = 0; }, "'--repeat'"},
      {[](SceneOptions& o) { o.level = 64, o.repetitions = 5000; }, "samples per pixel"},
      {[](SceneOptions& o) { o.zoom = -1; }, "'--zoom' expects a positive number, found -1"},
      {[](SceneOptions& o) { o.zoom = 0; }, "'--zoom'"},
      {[](SceneOptions& o) { o.dt = 0; }, "'--dt' expects a positive number"},
      {[](SceneOptions& o) { o.azimuth_deg = INFINITY; }, "'--azimuth' expects a finite number"},
      {[](SceneOptions& o) { o.elevation_deg = NAN; }, "'--elevation'"},
      {[](SceneOptions& o) { o.background = glm::dvec3(0, 1.5, 0); }, "'--background'"},
      {[](SceneOptions& o) { o.camera_file = "cam.json", o.zoom = 2; }, "cannot be combined with '--camera'"},
      {[](SceneOptions& o) { o.tf = "no-such-preset"; }, "not a preset name"},
      {[](SceneOptions& o) { o.data.clear(); }, "'--data' is required"},
      {[](SceneOptions& o) { o.field = "nosuch"; }, "no field named 'nosuch'"},
  };
  for (const auto& [change, message] : cases) {
    SceneOptions o = spx();
    change(o);
    INFO(message);
    CHECK_THROWS_WITH(validateScene(o), Contains(message));
  }
}

TEST_CASE("the field defaults to the first field of the first file") {
  const SceneRequest r = validateScene(spx());
  CHECK(!r.read.field.empty());
  CHECK(r.sources.size() == 1);
  CHECK(r.framing.zoom == 1);
}

TEST_CASE("resolving: dt, background and the near plane follow one precedence on every path") {
  SceneRequest r;
  r.tf = TransferFunction::preset("default");
  SECTION("defaults: dt from the diagonal, background from the caller, near plane fixed") {
    const Scene s = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0.1, 0.2, 0.3));
    CHECK(s.dt == Approx(std::sqrt(6.0) / 100));
    CHECK(s.background == glm::dvec3(0.1, 0.2, 0.3));
    CHECK(s.camera.near_dist > 0);
    // The relative TF is resolved onto the field's range.
    CHECK(!s.tf.relative);
    CHECK(s.tf.opacity.front().s == Approx(-1));
    CHECK(s.tf.opacity.back().s == Approx(3));
  }
  SECTION("the TF's dt and background beat the defaults, the options beat the TF") {
    r.tf.dt = 0.5;
    r.tf.background = glm::dvec3(1, 0, 0);
    Scene s = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0));
    CHECK(s.dt == 0.5);
    CHECK(s.background == glm::dvec3(1, 0, 0));
    r.dt = 0.25;
    r.background = glm::dvec3(0, 0, 1);
    s = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0));
    CHECK(s.dt == 0.25);
    CHECK(s.background == glm::dvec3(0, 0, 1));
  }
  SECTION("a framing replaces the request's, unless the request has a camera file") {
    const Scene a = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0), Framing{90, 0, 1, false});
    const Scene b = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0));
    CHECK(a.camera.eye != b.camera.eye);
    r.camera = Camera{};
    r.camera->eye = glm::dvec3(0, 0, 9);
    const Scene c = resolveScene(r, unitExtent(), 64, 32, glm::dvec3(0), Framing{90, 0, 1, false});
    CHECK(c.camera.eye == glm::dvec3(0, 0, 9));
  }
  SECTION("no cells is an input error; no finite value still resolves") {
    CHECK_THROWS_AS(resolveScene(r, DataExtent{}, 64, 32), InputError);
    DataExtent e = unitExtent();
    e.smin = INFINITY, e.smax = -INFINITY;
    CHECK_NOTHROW(resolveScene(r, e, 64, 32));
  }
}
