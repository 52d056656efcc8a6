// Stiff and extreme cases of DESIGN.md section 8 at the level of whole images, each with its expectation.
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/model/camera.h"
#include "compute/reference/reference_raycaster.h"
#include "display/local_renderer.h"
#include "tests/support/box_mesh.h"
#include "tests/support/image_checks.h"

using namespace tessera;

namespace {

double smoothField(const glm::dvec3& x) {
  return 0.5 + 0.45 * std::sin(4 * x.x) * std::cos(3 * x.y - x.z);
}

TransferFunction rampTf(double max_alpha) {
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(0.05, 0.95);
  for (auto& p : tf.opacity) p.alpha = std::min(1.0, p.alpha * max_alpha / 0.6);
  return tf;
}

// RMSE of the means of b x b pixel blocks: the particle noise (eq. 18) averages out, a bias does not.
double blockRmse(const Image& a, const Image& r, int b) {
  double ss = 0;
  int n = 0;
  for (int by = 0; by + b <= a.height; by += b)
    for (int bx = 0; bx + b <= a.width; bx += b)
      for (int c = 0; c < 3; ++c) {
        double d = 0;
        for (int y = by; y < by + b; ++y)
          for (int x = bx; x < bx + b; ++x) d += double(a.pixel(x, y)[c]) - double(r.pixel(x, y)[c]);
        d /= b * b;
        ss += d * d;
        ++n;
      }
  return std::sqrt(ss / n);
}

PbvrResult renderP(std::span<const Partition> parts, const TransferFunction& tf, const View& view, double dt,
                   int L, int R) {
  PbvrOptions o;
  o.level = L;
  o.repetitions = R;
  o.dt = dt;
  return renderPbvr(parts, tf, view, {0, 0, 0}, o);
}

}  // namespace

TEST_CASE("coordinates offset by 10^7 render the same image as the un-offset data") {
  std::vector<Partition> base{
      test::boxMesh(test::BrickSplit::Mixed, {0, 0, 0}, {1, 1, 1}, {6, 6, 6}, smoothField, 0, 0.2)};
  std::vector<Partition> moved = base;
  const glm::dvec3 offset(1e7, -1e7, 1e7);
  for (auto& p : moved[0].points) p += offset;
  const TransferFunction tf = rampTf(0.4);
  auto image = [&](const std::vector<Partition>& parts) {
    const Bounds b = parts[0].bounds();
    const View view(Camera::framing(b, 1.0, 30, 20), 96, 96, b);
    return renderP(parts, tf, view, 0.02, 2, 2).image;
  };
  const Image a = image(base), b = image(moved);
  // A particle lands in another sub-pixel only if rounding at 1e7 (2e-9) moves it across an edge:
  // at most a handful of pixels may differ, each by at most one particle's share (255 / (L^2 R)).
  size_t differing = 0;
  int max_diff = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const int d = std::abs(int(a.rgb[i]) - int(b.rgb[i]));
    differing += d != 0;
    max_diff = std::max(max_diff, d);
  }
  INFO("channels differing: " << differing << ", max difference " << max_diff);
  CHECK(differing <= a.rgb.size() / 1000);
  CHECK(max_diff <= 255 / 8 + 1);
}

TEST_CASE("a constant field renders as the reference does") {
  std::vector<Partition> parts{test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 0.2}, {4, 4, 2},
                                             [](const glm::dvec3&) { return 3.0; })};
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(3.0, 3.0);  // a degenerate range: the field sits at the TF's middle
  const Bounds b = parts[0].bounds();
  const View view(Camera::framing(b, 1.0, 0, 0, 1.5), 64, 64, b);
  const PbvrResult r = renderP(parts, tf, view, 0.2, 4, 8);
  ReferenceOptions ro;
  ro.step = 0.005;
  const Image ref = renderReference(parts, tf, view, {0, 0, 0}, 0.2, ro);
  // The slab is uniform: alpha 0.3 of the middle colour everywhere, in both renderers.
  const double rmse = blockRmse(r.image, ref, 8);
  INFO("8x8 block rmse " << rmse);
  if (rmse >= 1.5) test::saveImagesForInspection("stiff-constant", r.image, ref);
  CHECK(rmse < 1.5);
  CHECK(r.stats.particles > 0);
}

TEST_CASE("alpha = 0 everywhere gives exactly the background and no particles") {
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Tetra, {0, 0, 0}, {1, 1, 1}, {3, 3, 3}, smoothField)};
  TransferFunction tf = rampTf(0.0);
  const Bounds b = parts[0].bounds();
  const View view(Camera::framing(b, 1.0), 32, 32, b);
  PbvrOptions o;
  o.dt = 0.1;
  const PbvrResult r = renderPbvr(parts, tf, view, {0.2, 0.4, 0.6}, o);
  CHECK(r.stats.particles == 0);
  CHECK(r.stats.cells_empty == r.stats.cells);
  for (size_t i = 0; i < r.image.rgb.size(); i += 3) {
    REQUIRE(r.image.rgb[i] == 51);
    REQUIRE(r.image.rgb[i + 1] == 102);
    REQUIRE(r.image.rgb[i + 2] == 153);
  }
}

TEST_CASE("alpha = 1 is opaque, finite and matches the reference") {
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {4, 4, 4}, smoothField)};
  TransferFunction tf = rampTf(1.0);
  for (auto& p : tf.opacity) p.alpha = 1.0;
  const Bounds b = parts[0].bounds();
  const View view(Camera::framing(b, 1.0, 20, 20), 64, 64, b);
  const PbvrResult r = renderP(parts, tf, view, 0.05, 4, 4);
  CHECK(std::isfinite(r.stats.expected_particles));
  ReferenceOptions ro;
  ro.supersample = 4;
  ro.step = 0.002;
  const Image ref = renderReference(parts, tf, view, {0, 0, 0}, 0.05, ro);
  const double rmse = blockRmse(r.image, ref, 4);
  INFO("4x4 block rmse " << rmse);
  if (rmse >= 2.0) test::saveImagesForInspection("stiff-opaque", r.image, ref);
  CHECK(rmse < 2.0);
}

TEST_CASE("the camera inside the volume renders the part in front of it, like the reference") {
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Tetra, {0, 0, 0}, {1, 1, 1}, {6, 6, 6}, smoothField)};
  const TransferFunction tf = rampTf(0.3);
  Camera cam;
  cam.eye = {0.5, 0.5, 0.5};
  cam.center = {0.5, 0.5, 0.0};
  cam.up = {0, 1, 0};
  cam.fovy_deg = 60;
  const Bounds b = parts[0].bounds();
  const View view(cam, 64, 64, b);
  const PbvrResult r = renderP(parts, tf, view, 0.05, 4, 8);
  INFO("particles " << r.stats.particles << " given up " << r.stats.particles_given_up << " above bound "
                    << r.stats.bound_exceeded << " in " << r.seconds_generate_project << " s");
  CHECK(r.stats.particles > 0);
  ReferenceOptions ro;
  ro.supersample = 2;
  ro.step = 0.004;
  const Image ref = renderReference(parts, tf, view, {0, 0, 0}, 0.05, ro);
  const double rmse = blockRmse(r.image, ref, 8);
  INFO("8x8 block rmse " << rmse);
  if (rmse >= 2.0) test::saveImagesForInspection("stiff-inside", r.image, ref);
  CHECK(rmse < 2.0);
}
