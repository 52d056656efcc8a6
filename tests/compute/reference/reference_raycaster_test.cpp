// Tests of the reference ray caster against closed-form emission-absorption results.
#include "compute/reference/reference_raycaster.h"

#include <cmath>
#include <vector>

#include "support/catch.h"

#include "tests/support/box_mesh.h"

using namespace tessera;

namespace {

double constantField(const glm::dvec3&) {
  return 0.0;
}

TransferFunction constantTf(const glm::dvec3& rgb, double alpha) {
  TransferFunction tf;
  tf.name = "constant";
  tf.relative = false;
  tf.color = {{0.0, rgb}};
  tf.opacity = {{0.0, alpha}};
  return tf;
}

// Looks along -z (or +z from below) at the point (x, y) from far away, orthographic.
Camera orthoCamera(double x, double y, double height, bool from_below = false) {
  Camera c;
  c.eye = {x, y, from_below ? -3.0 : 3.0};
  c.center = {x, y, 0.0};
  c.up = {0, 1, 0};
  c.orthographic = true;
  c.ortho_height = height;
  return c;
}

Bounds boundsOf(const std::vector<Partition>& parts) {
  Bounds b;
  for (const auto& p : parts) b.extend(p.bounds());
  return b;
}

// Opacity of a homogeneous segment of length `length` whose per-dt opacity is alpha.
double segmentOpacity(double alpha, double length, double dt) {
  return 1 - std::pow(1 - alpha, length / dt);
}

}  // namespace

TEST_CASE("A constant slab seen head-on gives 1 - (1 - alpha)^(d / dt) of its colour", "[reference]") {
  // The steps tile the ray's path through the slab exactly (n equal steps of h = d / n) and each
  // multiplies the transmittance by exp(-tau h / dt), so the product is exp(-tau d / dt) whatever
  // the step: the discretisation error of a constant medium is zero and only round-off remains.
  const double d = 0.37, dt = 0.1, alpha = 0.3;
  const glm::dvec3 color(0.8, 0.5, 0.2);
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, d}, {4, 4, 3}, constantField)};
  const View view(orthoCamera(0.5, 0.5, 0.6), 12, 12, boundsOf(parts));
  for (double step : {0.0, 0.013, 1.0}) {
    ReferenceOptions options;
    options.step = step;
    const RadianceImage image =
        renderReferenceRadiance(parts, constantTf(color, alpha), view, {0, 0, 0}, dt, options);
    const glm::dvec3 expected = color * segmentOpacity(alpha, d, dt);
    INFO("step " << step);
    for (const glm::dvec3& px : image.rgb)
      for (int c = 0; c < 3; ++c) REQUIRE(px[c] == Approx(expected[c]).epsilon(1e-12));
    const Image quantized = quantize(image);
    for (int c = 0; c < 3; ++c) CHECK(quantized.rgb[size_t(c)] == quantize(expected[c]));
  }
}

TEST_CASE("Two layers are composited front to back", "[reference]") {
  // Back layer z in [0, d1] (s = 0: red, alpha a1), front layer z in [d1, d1 + d2] (s = 1: green,
  // alpha a2), as two partitions. Lengths and step are binary fractions so the layer interface
  // falls on a step boundary: no sample straddles it and the result is exact.
  const double d1 = 0.375, d2 = 0.25, dt = 0.1, a1 = 0.4, a2 = 0.25;
  std::vector<Partition> parts;
  parts.push_back(test::boxMesh(
      test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, d1}, {2, 2, 3}, [](const glm::dvec3&) { return 0.0; },
      0));
  parts.push_back(test::boxMesh(
      test::BrickSplit::Tetra, {0, 0, d1}, {1, 1, d1 + d2}, {2, 2, 2}, [](const glm::dvec3&) { return 1.0; },
      1));
  TransferFunction tf;
  tf.relative = false;
  tf.color = {{0.0, {1, 0, 0}}, {0.4, {1, 0, 0}}, {0.6, {0, 1, 0}}, {1.0, {0, 1, 0}}};
  tf.opacity = {{0.0, a1}, {0.4, a1}, {0.6, a2}, {1.0, a2}};
  const double o1 = segmentOpacity(a1, d1, dt), o2 = segmentOpacity(a2, d2, dt);

  SECTION("seen from the front layer's side") {
    const View view(orthoCamera(0.5, 0.5, 0.5), 4, 4, boundsOf(parts));
    ReferenceOptions options;
    options.step = 1.0 / 64;
    const RadianceImage image = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, dt, options);
    for (const glm::dvec3& px : image.rgb) {
      CHECK(px.g == Approx(o2).epsilon(1e-12));
      CHECK(px.r == Approx((1 - o2) * o1).epsilon(1e-12));
      CHECK(px.b == 0.0);
    }
  }
  SECTION("seen from the other side, the other layer is in front") {
    const View view(orthoCamera(0.5, 0.5, 0.5, true), 4, 4, boundsOf(parts));
    ReferenceOptions options;
    options.step = 1.0 / 64;
    const RadianceImage image = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, dt, options);
    for (const glm::dvec3& px : image.rgb) {
      CHECK(px.r == Approx(o1).epsilon(1e-12));
      CHECK(px.g == Approx((1 - o1) * o2).epsilon(1e-12));
    }
  }
  SECTION("with a step that straddles the interface, within the derived bound") {
    // The interface lies inside one step; its midpoint sample gives the whole step to one layer,
    // so the front layer's sampled length is d2 + delta with |delta| <= h / 2 and the back layer's
    // d1 - delta. Red falls and green rises with delta, so the result lies between the values at
    // delta = -h/2 and +h/2.
    const View view(orthoCamera(0.5, 0.5, 0.5), 4, 4, boundsOf(parts));
    ReferenceOptions options;
    options.step = 0.047;
    const double length = d1 + d2;
    const double h = length / std::ceil(length / options.step);
    auto red = [&](double delta) {
      return (1 - segmentOpacity(a2, d2 + delta, dt)) * segmentOpacity(a1, d1 - delta, dt);
    };
    auto green = [&](double delta) { return segmentOpacity(a2, d2 + delta, dt); };
    const RadianceImage image = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, dt, options);
    for (const glm::dvec3& px : image.rgb) {
      CHECK(px.r <= red(-h / 2) + 1e-12);
      CHECK(px.r >= red(h / 2) - 1e-12);
      CHECK(px.g >= green(-h / 2) - 1e-12);
      CHECK(px.g <= green(h / 2) + 1e-12);
    }
  }
}

TEST_CASE("A camera inside the slab integrates from the near plane to the exit", "[reference]") {
  const double dt = 0.05, alpha = 0.2;
  const glm::dvec3 color(0.3, 0.9, 0.6);
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Wedge, {0, 0, 0}, {1, 1, 0.4}, {4, 4, 2}, constantField)};
  Camera camera;
  camera.eye = {0.5, 0.5, 0.2};
  camera.center = {0.5, 0.5, -1};
  camera.up = {0, 1, 0};
  camera.fovy_deg = 90;
  const Bounds bounds = boundsOf(parts);
  const View view(camera, 9, 9, bounds);
  REQUIRE(view.nearDistance() > 0);
  const RadianceImage image =
      renderReferenceRadiance(parts, constantTf(color, alpha), view, {0, 0, 0}, dt, {});
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) {
      glm::dvec3 origin, dir;
      view.ray(x + 0.5, y + 0.5, origin, dir);
      // Distance from the near-plane origin to where the ray leaves the box.
      double exit = 1e300;
      for (int a = 0; a < 3; ++a)
        if (dir[a] != 0)
          exit = std::min(exit, ((dir[a] > 0 ? bounds.hi[a] : bounds.lo[a]) - origin[a]) / dir[a]);
      const glm::dvec3 expected = color * segmentOpacity(alpha, exit, dt);
      const glm::dvec3 got = image.rgb[size_t(y) * 9 + size_t(x)];
      for (int c = 0; c < 3; ++c) CHECK(got[c] == Approx(expected[c]).epsilon(1e-12));
    }
}

TEST_CASE("Rays through empty space give exactly the background", "[reference]") {
  // Two unit cubes with a gap between them: rays in the gap are inside the scene's bounds but in
  // no cell; rays beside the scene miss the bounds altogether.
  std::vector<Partition> parts;
  parts.push_back(
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {2, 2, 2}, constantField, 0));
  parts.push_back(
      test::boxMesh(test::BrickSplit::Pyramid, {2, 0, 0}, {3, 1, 1}, {2, 2, 2}, constantField, 1));
  const glm::dvec3 background(0.2, 0.4, 0.6);
  // 40 x 10 pixels over x in [-0.5, 3.5], y in [0, 1]: columns 15-24 look into the gap.
  const View view(orthoCamera(1.5, 0.5, 1.0), 40, 10, boundsOf(parts));
  const RadianceImage image =
      renderReferenceRadiance(parts, constantTf({1, 1, 1}, 0.5), view, background, 0.1, {});
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 40; ++x) {
      const glm::dvec3 px = image.rgb[size_t(y) * 40 + size_t(x)];
      const bool empty = x < 5 || (x >= 15 && x < 25) || x >= 35;
      INFO("pixel " << x << " " << y);
      if (empty) {
        CHECK(px == background);
      } else {
        CHECK(px.r > background.r + 0.1);
      }
    }
  }
}

TEST_CASE("Hexahedral, tetrahedral, wedge and pyramid meshes of one box give the same image", "[reference]") {
  // A linear field is reproduced exactly by every cell type, so with the same step the samples
  // see the same scalars; only the float node values differ in round-off.
  auto field = [](const glm::dvec3& x) { return x.x + 2 * x.y + 3 * x.z; };
  TransferFunction tf;
  tf.relative = false;
  tf.color = {{0.0, {0, 0, 1}}, {3.0, {0, 1, 0}}, {6.0, {1, 0, 0}}};
  tf.opacity = {{0.0, 0.0}, {2.0, 0.6}, {3.0, 0.1}, {6.0, 0.8}};
  const Bounds box{{0, 0, 0}, {1, 1, 1}};
  const View view(Camera::framing(box, 1.0, 35, 25), 40, 40, box);
  ReferenceOptions options;
  options.step = 0.01;
  std::vector<Image> images;
  for (auto split : {test::BrickSplit::Hexahedron, test::BrickSplit::Tetra, test::BrickSplit::Wedge,
                     test::BrickSplit::Pyramid, test::BrickSplit::Mixed}) {
    std::vector<Partition> parts{test::boxMesh(split, {0, 0, 0}, {1, 1, 1}, {3, 3, 3}, field)};
    images.push_back(renderReference(parts, tf, view, {0, 0, 0}, 0.2, options));
  }
  // The image is not trivially empty.
  int lit = 0;
  for (uint8_t v : images[0].rgb) lit += v > 20;
  CHECK(lit > 1000);
  for (size_t i = 1; i < images.size(); ++i) {
    int max_diff = 0;
    for (size_t k = 0; k < images[0].rgb.size(); ++k)
      max_diff = std::max(max_diff, std::abs(int(images[i].rgb[k]) - int(images[0].rgb[k])));
    INFO("mesh variant " << i);
    CHECK(max_diff <= 1);
  }
}

TEST_CASE("An opaque transfer function shows the colour of the first sample", "[reference]") {
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {2, 2, 2}, constantField)};
  const glm::dvec3 color(0.1, 0.7, 0.3);
  const View view(orthoCamera(0.5, 0.5, 0.5), 3, 3, boundsOf(parts));
  const RadianceImage image =
      renderReferenceRadiance(parts, constantTf(color, 1.0), view, {1, 1, 1}, 0.1, {});
  for (const glm::dvec3& px : image.rgb) CHECK(px == color);
}

TEST_CASE("Supersampling averages sub-pixel rays", "[reference]") {
  // One pixel of side 1 centred on the slab's edge x = 1: two of the 2 x 2 sub-rays hit the slab.
  const double d = 0.5, dt = 0.1, alpha = 0.3;
  const glm::dvec3 color(1, 0.5, 0.25);
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, d}, {2, 2, 2}, constantField)};
  const View view(orthoCamera(1.0, 0.5, 1.0), 1, 1, boundsOf(parts));
  ReferenceOptions options;
  options.supersample = 2;
  const RadianceImage image =
      renderReferenceRadiance(parts, constantTf(color, alpha), view, {0, 0, 0}, dt, options);
  const glm::dvec3 expected = 0.5 * color * segmentOpacity(alpha, d, dt);
  for (int c = 0; c < 3; ++c) CHECK(image.rgb[0][c] == Approx(expected[c]).epsilon(1e-12));
}

TEST_CASE("The image does not depend on the number of threads", "[reference]") {
  auto field = [](const glm::dvec3& x) { return std::sin(4 * x.x) + x.y * x.z; };
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Mixed, {0, 0, 0}, {1, 1, 1}, {4, 4, 4}, field, 0, 0.2)};
  TransferFunction tf;
  tf.relative = false;
  tf.color = {{-1.0, {0, 0, 1}}, {2.0, {1, 1, 0}}};
  tf.opacity = {{-1.0, 0.05}, {2.0, 0.5}};
  const Bounds box = boundsOf(parts);
  const View view(Camera::framing(box, 1.5, -20, 10), 30, 20, box);
  ReferenceOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const RadianceImage a = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, 0.1, one);
  const RadianceImage b = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, 0.1, two);
  CHECK(a.rgb == b.rgb);
}

TEST_CASE("Quantisation clamps and rounds to the nearest 8-bit value", "[reference]") {
  CHECK(quantize(0.0) == 0);
  CHECK(quantize(1.0) == 255);
  CHECK(quantize(-0.5) == 0);
  CHECK(quantize(7.0) == 255);
  CHECK(quantize(std::nan("")) == 0);
  CHECK(quantize(0.5) == 128);
  CHECK(quantize(100.49 / 255) == 100);
  CHECK(quantize(100.51 / 255) == 101);
}

TEST_CASE("The default step is a quarter of the median edge", "[reference]") {
  std::vector<Partition> parts{
      test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {2, 1, 1}, {8, 2, 2}, constantField)};
  CHECK(defaultReferenceStep(parts) == Approx(0.25 * 0.25));
  CHECK(defaultReferenceStep({}) == 0.0);
}

TEST_CASE("A spike narrower than the step is integrated from its width", "[reference]") {
  // A unit cube, s = z, seen along z; a triangular opacity spike of peak alpha_p and half-width w at
  // s = 0.5 (w down to 1e-5). The shell's optical depth is the integral of -ln(1 - alpha(s)) ds / dt
  // = 2 w [((1 - a) ln(1 - a) + a) / a] / dt with a = alpha_p. Midpoint samples every 1/4 (the
  // default step of this mesh) never land in the shell: the old reference drew nothing.
  const double a = 0.9, dt = 1e-3;
  for (auto split : {test::BrickSplit::Tetra, test::BrickSplit::Hexahedron})
    for (double w : {1e-3, 1e-4, 1e-5}) {
      std::vector<Partition> parts{
          test::boxMesh(split, {0, 0, 0}, {1, 1, 1}, {1, 1, 1}, [](const glm::dvec3& x) { return x.z; })};
      TransferFunction tf;
      tf.relative = false;
      tf.color = {{0.0, {1, 1, 1}}};
      tf.opacity = {{0.0, 0.0}, {0.5 - w, 0.0}, {0.5, a}, {0.5 + w, 0.0}, {1.0, 0.0}};
      const View view(orthoCamera(0.5, 0.5, 0.5), 8, 8, boundsOf(parts));
      const RadianceImage image = renderReferenceRadiance(parts, tf, view, {0, 0, 0}, dt, {});
      // The knots as stored: 0.5 - w and 0.5 + w are rounded to multiples of ulp(0.5).
      const double width = 0.5 * ((0.5 + w) - (0.5 - w));
      const double depth = 2 * width * ((1 - a) * std::log1p(-a) + a) / a / dt;
      const double expected = -std::expm1(-depth);
      INFO("half-width " << w << " expected opacity " << expected);
      for (const glm::dvec3& px : image.rgb) CHECK(px.x == Approx(expected).epsilon(1e-9));
    }
}

TEST_CASE("Invalid cells are left out and counted, as the particle model leaves them out", "[reference]") {
  // Three cells in a row, the middle one inverted (top and bottom faces swapped): the inverse map
  // still locates points in it, so the reference drew it while PBVR skipped it.
  Partition p = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {3, 1, 1}, {3, 1, 1},
                              [](const glm::dvec3&) { return 0.5; });
  for (int i = 0; i < 4; ++i)
    std::swap(p.connectivity[p.offsets[1] + i], p.connectivity[p.offsets[1] + 4 + i]);
  std::vector<Partition> parts{p};
  const View view(orthoCamera(1.5, 0.5, 1.0), 30, 10, boundsOf(parts));
  const RadianceImage image =
      renderReferenceRadiance(parts, constantTf({1, 1, 1}, 0.5), view, {0, 0, 0}, 0.5, {});
  CHECK(image.cells_invalid == 1);
  // Columns 10-19 look through the middle cell only: background; the outer cells are drawn.
  for (int y = 0; y < 10; ++y) {
    CHECK(image.rgb[size_t(y) * 30 + 15].x == 0.0);
    CHECK(image.rgb[size_t(y) * 30 + 5].x == Approx(0.75).epsilon(1e-12));
    CHECK(image.rgb[size_t(y) * 30 + 25].x == Approx(0.75).epsilon(1e-12));
  }
}
