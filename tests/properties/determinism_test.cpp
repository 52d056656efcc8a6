// Determinism (DESIGN.md section 2): every random number is keyed by (seed, global cell id,
// repetition, sample index) and the depth test is order-independent, so the image is bit-for-bit the
// same for any thread count, any scheduling of cells and any order of partitions.
#include <algorithm>
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/datasets/airflow.h"
#include "common/model/camera.h"
#include "display/local_renderer.h"

using namespace tessera;

namespace {

struct Setup {
  std::vector<Partition> parts;
  TransferFunction tf;
  Bounds bounds;
};

Setup airflow(AirflowCellType type) {
  AirflowParams ap;
  ap.cells = 8000;
  ap.parts = 5;
  ap.cell_type = type;
  Setup s;
  for (int p = 0; p < ap.parts; ++p) s.parts.push_back(makeAirflowPartition(ap, p, "velocity"));
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : s.parts) {
    s.bounds.extend(p.bounds());
    for (float v : p.scalars) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  }
  s.tf = TransferFunction::preset("spike");
  s.tf.resolveRange(lo, hi);
  return s;
}

Image render(const Setup& s, std::span<const Partition> parts, uint64_t seed, int threads) {
  const View view(Camera::framing(s.bounds, 1.5, 25, 15), 150, 100, s.bounds);
  PbvrOptions o;
  o.level = 3;
  o.repetitions = 2;
  o.seed = seed;
  o.threads = threads;
  o.dt = s.bounds.diagonal() / 50;
  return renderPbvr(parts, s.tf, view, {0.1, 0.1, 0.2}, o).image;
}

}  // namespace

TEST_CASE("the same seed gives the same bits for any thread count and partition order") {
  for (AirflowCellType type : {AirflowCellType::Hex, AirflowCellType::Mixed}) {
    const Setup s = airflow(type);
    const Image a = render(s, s.parts, 7, 1);
    // Not trivially blank: some pixels differ from the background.
    const Image blank = [&] {
      Image b(a.width, a.height);
      for (size_t i = 0; i < b.rgb.size(); i += 3) b.rgb[i] = 26, b.rgb[i + 1] = 26, b.rgb[i + 2] = 51;
      return b;
    }();
    REQUIRE(a.rgb != blank.rgb);
    CHECK(render(s, s.parts, 7, 1).rgb == a.rgb);
    CHECK(render(s, s.parts, 7, 2).rgb == a.rgb);
    CHECK(render(s, s.parts, 7, 3).rgb == a.rgb);
    std::vector<Partition> reversed(s.parts.rbegin(), s.parts.rend());
    CHECK(render(s, reversed, 7, 2).rgb == a.rgb);
    // And a different seed gives a different image.
    CHECK(render(s, s.parts, 8, 2).rgb != a.rgb);
  }
}
