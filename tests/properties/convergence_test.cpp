// PBVR converges to the reference ray caster as L and R grow (DESIGN.md section 7), on the real spx
// mesh (tetrahedra) and on the synthetic airflow set (curvilinear hexahedra).
#include <cmath>
#include <sstream>
#include <vector>

#include "support/catch.h"

#include "common/datasets/airflow.h"
#include "common/io/dataset.h"
#include "common/model/camera.h"
#include "common/model/image.h"
#include "compute/reference/reference_raycaster.h"
#include "display/local_renderer.h"
#include "tests/support/image_checks.h"
#include "tests/support/test_paths.h"

using namespace tessera;

namespace {

struct Scene {
  std::vector<Partition> parts;
  TransferFunction tf;
  Bounds bounds;
  double dt = 0;
};

Scene finish(Scene s, const std::string& tf_name) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : s.parts) {
    s.bounds.extend(p.bounds());
    for (float v : p.scalars) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
    }
  }
  s.tf = TransferFunction::load(tf_name);
  s.tf.resolveRange(lo, hi);
  s.dt = s.bounds.diagonal() / 100.0;
  return s;
}

// RMSE of PBVR at each (L, R) against the reference; writes images when a bound fails.
std::vector<double> sweep(const Scene& s, const Camera& cam, int w, int h,
                          const std::vector<std::pair<int, int>>& lr, const std::string& name) {
  const View view(cam, w, h, s.bounds);
  ReferenceOptions ro;
  ro.supersample = 2;
  const Image ref = renderReference(s.parts, s.tf, view, {0, 0, 0}, s.dt, ro);
  std::vector<double> rmse;
  for (auto [level, reps] : lr) {
    PbvrOptions o;
    o.level = level;
    o.repetitions = reps;
    o.dt = s.dt;
    const PbvrResult r = renderPbvr(s.parts, s.tf, view, {0, 0, 0}, o);
    rmse.push_back(compareImages(r.image, ref).rmse);
    if (level == lr.back().first && reps == lr.back().second)
      test::saveImagesForInspection(name, r.image, ref);
  }
  return rmse;
}

const std::vector<std::pair<int, int>> kSweep = {{1, 1}, {2, 1}, {4, 1}, {4, 4}, {4, 16}};

}  // namespace

TEST_CASE("PBVR converges to the reference on spx as L and R grow") {
  Scene s;
  s.parts.push_back(readPartition({test::testData("spx.vtk"), 0}, {"scalars", false}));
  s = finish(std::move(s), "default");
  const Camera cam = Camera::framing(s.bounds, 1.0, 0, 0, 1.2);
  const std::vector<double> rmse = sweep(s, cam, 192, 192, kSweep, "convergence-spx");
  std::ostringstream table;
  for (size_t i = 0; i < rmse.size(); ++i)
    table << "(" << kSweep[i].first << "," << kSweep[i].second << ") " << rmse[i] << "  ";
  INFO("rmse at (L,R): " << table.str());
  for (size_t i = 1; i < rmse.size(); ++i) CHECK(rmse[i] < rmse[i - 1]);
  // Noise dominates: doubling L halves it (eq. 18), R = 4 halves it again.
  CHECK(rmse[1] < 0.65 * rmse[0]);
  CHECK(rmse[3] < 0.65 * rmse[2]);
  // Measured 29.9, 15.0, 7.5, 3.80, 2.03 (8-bit units) with Poisson counts on 2026-12-15 (29.4 ... 1.98
  // with eq. 9 counts on 2026-12-12; docs/BENCHMARKS.md): the bound
  // leaves room for another seed but fails on a systematic bias (the 4/pi cross-section error gives ~9).
  CHECK(rmse.back() < 2.6);
}

TEST_CASE("PBVR converges to the reference on the synthetic airflow hexahedra as L and R grow") {
  AirflowParams ap;
  ap.cells = 20000;
  ap.parts = 4;
  Scene s;
  for (int p = 0; p < ap.parts; ++p) s.parts.push_back(makeAirflowPartition(ap, p, "pressure"));
  s = finish(std::move(s), test::sourcePath("examples/tf/pressure.json"));
  const Camera cam = Camera::framing(s.bounds, 2.0, 30, 20);
  const std::vector<double> rmse = sweep(s, cam, 256, 128, kSweep, "convergence-airflow");
  std::ostringstream table;
  for (size_t i = 0; i < rmse.size(); ++i)
    table << "(" << kSweep[i].first << "," << kSweep[i].second << ") " << rmse[i] << "  ";
  INFO("rmse at (L,R): " << table.str());
  for (size_t i = 1; i < rmse.size(); ++i) CHECK(rmse[i] < rmse[i - 1]);
  // Measured 15.6, 7.8, 3.9, 1.96, 0.98 with Poisson counts on 2026-12-15 (15.5 ... 0.96 with eq. 9).
  CHECK(rmse.back() < 1.3);
}
