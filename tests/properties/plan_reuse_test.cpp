// Plan reuse (issue 8) changes no bit: cell summaries kept across frames (CellCache, whatever its
// budget) and a frame's plan kept across its repetitions (FramePlan) give the image a fresh render of
// every frame gives, through a sequence of frames whose camera, repetitions and transfer function
// change (a new TF must drop the summaries).
#include "compute/sampling/plan_cache.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "support/catch.h"

#include "common/datasets/airflow.h"
#include "common/model/camera.h"
#include "compute/model/optical_depth_table.h"
#include "display/local_renderer.h"
#include "tests/support/image_checks.h"
#include "tests/support/test_paths.h"

using namespace tessera;

namespace {

struct Setup {
  std::vector<Partition> parts;
  TransferFunction pressure, spike;  // a TF with points inside many cells' ranges; a narrow spike
  Bounds bounds;
  size_t cells = 0;
};

const Setup& airflow() {
  static const Setup s = [] {
    AirflowParams ap;
    ap.cells = 8000;
    ap.parts = 5;
    ap.cell_type = AirflowCellType::Mixed;  // all four cell types
    Setup r;
    double lo = INFINITY, hi = -INFINITY;
    for (int p = 0; p < ap.parts; ++p) {
      r.parts.push_back(makeAirflowPartition(ap, p, "pressure"));
      r.bounds.extend(r.parts.back().bounds());
      r.cells += r.parts.back().cellCount();
      for (float v : r.parts.back().scalars) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
    }
    r.pressure = TransferFunction::load(test::sourcePath("examples/tf/pressure.json"));
    r.pressure.resolveRange(lo, hi);
    r.spike = TransferFunction::preset("spike");
    r.spike.resolveRange(lo, hi);
    return r;
  }();
  return s;
}

struct Frame {
  double azimuth, zoom;
  bool orthographic;
  int repetitions;
  bool spike;
};

// An orbit with a close-up (cells split near the eye, cells culled), an orthographic frame, one and
// several repetitions, and a switch to the spike TF and back.
const std::vector<Frame> kFrames = {{0, 1, false, 1, false},  {40, 1, false, 3, false},
                                    {80, 8, false, 2, false}, {120, 1, true, 1, false},
                                    {160, 1, false, 2, true}, {200, 1, false, 1, false}};

PbvrResult render(const Frame& f, CellCache* cache) {
  const Setup& s = airflow();
  Camera camera = Camera::framing(s.bounds, 1.5, f.azimuth, 20, f.zoom, f.orthographic);
  camera.near_dist = 1e-3 * s.bounds.diagonal();
  const View view(camera, 120, 80, s.bounds);
  PbvrOptions o;
  o.level = 2;
  o.repetitions = f.repetitions;
  o.seed = 5;
  o.threads = 2;
  o.dt = s.bounds.diagonal() / 60;
  return renderPbvr(s.parts, f.spike ? s.spike : s.pressure, view, {0.1, 0.1, 0.2}, o, cache);
}

size_t filledSlots(CellCache& cache) {
  size_t n = 0;
  for (size_t p = 0; p < airflow().parts.size(); ++p)
    for (size_t c = 0; c < airflow().parts[p].cellCount(); ++c)
      if (const CellSummary* s = cache.slot(p, c)) n += s->status != CellSummary::Status::Unset;
  return n;
}

}  // namespace

TEST_CASE("frames render the same bits with the cell cache off, on, and too small for every cell") {
  const Setup& s = airflow();
  // Fresh renders without any cache: the oracle.
  std::vector<PbvrResult> expected;
  for (const Frame& f : kFrames) expected.push_back(render(f, nullptr));
  for (const PbvrResult& r : expected) REQUIRE(r.stats.particles > 0);
  // The sequence has what the cache must get right: cells split, culled and sampled exactly.
  uint64_t split = 0, culled = 0, exact = 0;
  for (const PbvrResult& r : expected) {
    split += r.stats.cells_split;
    culled += r.stats.cells_culled;
    exact += r.stats.cells_exact;
  }
  CHECK(split > 0);
  CHECK(culled > 0);
  CHECK(exact > 0);

  const size_t third = s.cells / 3 * sizeof(CellSummary);
  for (const size_t budget : {size_t(0), third, kDefaultCacheBytes}) {
    INFO("budget " << budget << " bytes");
    CellCache cache(budget);
    for (size_t k = 0; k < kFrames.size(); ++k) {
      INFO("frame " << k);
      const PbvrResult r = render(kFrames[k], &cache);
      const size_t differing = test::differingPixels(r.image, expected[k].image);
      if (differing)
        test::saveImagesForInspection("plan-reuse-" + std::to_string(budget) + "-" + std::to_string(k),
                                      r.image, expected[k].image);
      CHECK(differing == 0);
      CHECK(r.stats.particles == expected[k].stats.particles);
      CHECK(r.stats.cells_culled == expected[k].stats.cells_culled);
      CHECK(r.stats.cells_split == expected[k].stats.cells_split);
      // The budget says how many cells keep a summary (the first ones, in partition order).
      const size_t slots = std::min(s.cells, budget / sizeof(CellSummary));
      CHECK(cache.cells() == slots);
      CHECK(cache.bytes() <= budget);
      // Every slot the render reached is filled (all cells are visited: no partition is left out
      // whole in these views, or the count is smaller).
      CHECK(filledSlots(cache) <= slots);
      if (slots > 0) CHECK(filledSlots(cache) > slots / 2);
    }
  }
}

TEST_CASE("the cell cache keeps summaries for the same partitions and table, and drops them otherwise") {
  const Setup& s = airflow();
  const OpticalDepthTable pressure(s.pressure), spike(s.spike);
  CellCache cache(kDefaultCacheBytes);
  cache.prepare(s.parts, pressure);
  REQUIRE(cache.cells() == s.cells);
  CellSummary* slot = cache.slot(1, 3);
  REQUIRE(slot != nullptr);
  CHECK(slot->status == CellSummary::Status::Unset);
  summarizeCell(s.parts[1], 3, pressure, *slot);
  REQUIRE(slot->status != CellSummary::Status::Unset);
  // The same partitions and an equal table (built again): kept.
  cache.prepare(s.parts, OpticalDepthTable(s.pressure));
  CHECK(cache.slot(1, 3)->status != CellSummary::Status::Unset);
  // Another TF: dropped.
  cache.prepare(s.parts, spike);
  CHECK(cache.slot(1, 3)->status == CellSummary::Status::Unset);
  // Other partitions (a different share): dropped.
  summarizeCell(s.parts[1], 3, spike, *cache.slot(1, 3));
  std::vector<Partition> fewer(s.parts.begin(), s.parts.begin() + 3);
  cache.prepare(fewer, spike);
  CHECK(cache.slot(1, 3)->status == CellSummary::Status::Unset);
  CHECK(cache.slot(3, 0) == nullptr);
  // A budget of 0 keeps nothing.
  CellCache off(0);
  off.prepare(s.parts, pressure);
  CHECK(off.cells() == 0);
  CHECK(off.slot(0, 0) == nullptr);
}
