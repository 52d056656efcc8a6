#include "compute/sampling/particle_generator.h"

#include <sys/resource.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include "support/catch.h"

#include "common/model/subpixel_buffer.h"
#include "compute/projection/projector.h"
#include "compute/sampling/cell_sampler.h"
#include "tests/support/box_mesh.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

// A distorted hexahedron with non-planar faces: a uniform-in-parameter sampler is visibly non-uniform.
Partition distortedHex() {
  Partition p;
  p.points = {{0, 0, 0},     {1.6, 0.1, 0},    {1.2, 1.1, 0.2}, {-0.1, 0.7, 0},
              {0.1, 0, 1.0}, {1.0, -0.1, 1.7}, {1.9, 1.5, 1.4}, {0, 1, 0.6}};
  p.scalars.assign(8, 0.5f);
  const uint32_t n[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  p.addCell(CellType::Hexahedron, n);
  return p;
}

Camera orthoCamera(const Bounds& b) {
  Camera c = Camera::framing(b, 1.0, 20, 30, 1.0, true);
  return c;
}

// Upper 1e-4 quantile of chi-square with k degrees of freedom (Wilson-Hilferty, z = 3.719).
double chiSquareCritical(int k) {
  const double z = 3.719, a = 2.0 / (9.0 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

// Pearson chi-square of positions binned into m^3 parametric sub-cubes against their exact volumes.
double chiSquare(const Partition& hex, const std::vector<glm::dvec3>& points, int m) {
  std::vector<glm::dvec3> x(hex.points.begin(), hex.points.end());
  const double total = geom::volume(CellType::Hexahedron, x);
  std::vector<double> expected(size_t(m * m * m));
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
        std::vector<glm::dvec3> sub(8);
        for (int i = 0; i < 8; ++i)
          sub[i] =
              geom::toPhysical(CellType::Hexahedron, x,
                               glm::dvec3(a + corner[i][0], b + corner[i][1], c + corner[i][2]) / double(m));
        expected[size_t((a * m + b) * m + c)] =
            geom::volume(CellType::Hexahedron, sub) / total * double(points.size());
      }
  std::vector<double> observed(expected.size(), 0);
  for (const auto& p : points) {
    glm::dvec3 q;
    REQUIRE(geom::toParametric(CellType::Hexahedron, x, p, q, 1e-7));
    const int a = std::clamp(int(q.x * m), 0, m - 1), b = std::clamp(int(q.y * m), 0, m - 1),
              c = std::clamp(int(q.z * m), 0, m - 1);
    observed[size_t((a * m + b) * m + c)] += 1;
  }
  double chi2 = 0;
  for (size_t i = 0; i < expected.size(); ++i)
    chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
  return chi2;
}

}  // namespace

TEST_CASE("particles in a distorted hexahedron are uniform in space (chi-square over sub-volumes)") {
  const Partition hex = distortedHex();
  const Bounds b = hex.bounds();
  const View view(orthoCamera(b), 100, 100, b);
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.1}, {1.0, 0.1}}));
  GeneratorSettings gs;
  gs.level = 1;
  gs.dt = 0.002;
  const ParticleGenerator gen(tau, view, gs);
  std::vector<glm::dvec3> points;
  GenerationStats stats;
  gen.generate(hex, 0, 0, stats, [&](const Particle& p) { points.push_back(p.position); });
  REQUIRE(points.size() > 50000);
  CHECK(stats.particles_given_up == 0);
  const int m = 4;
  // False-alarm rate 1e-4 (chi-square with m^3 - 1 degrees of freedom).
  CHECK(chiSquare(hex, points, m) < chiSquareCritical(m * m * m - 1));

  // The test has power: uniform-in-parameter sampling (no Jacobian) fails it.
  std::vector<glm::dvec3> naive;
  std::vector<glm::dvec3> x(hex.points.begin(), hex.points.end());
  CellRandom rng(1, 0, 0);
  for (size_t i = 0; i < points.size(); ++i)
    naive.push_back(geom::toPhysical(CellType::Hexahedron, x, sampleParametric(CellType::Hexahedron, rng)));
  CHECK(chiSquare(hex, naive, m) > 10 * chiSquareCritical(m * m * m - 1));
}

TEST_CASE("the sub-pixel buffer does not depend on the order in which cells are processed") {
  // Mixed cell types with a varying field and a spike TF.
  std::vector<Partition> parts;
  auto field = [](const glm::dvec3& x) { return 0.5 + 0.4 * std::sin(3 * x.x) * std::cos(2 * x.y + x.z); };
  parts.push_back(test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {4, 3, 3}, field, 0));
  parts.push_back(test::boxMesh(test::BrickSplit::Tetra, {1, 0, 0}, {2, 1, 1}, {3, 3, 2}, field, 1));
  parts.push_back(test::boxMesh(test::BrickSplit::Wedge, {0, 1, 0}, {1, 2, 1}, {2, 3, 2}, field, 2));
  parts.push_back(test::boxMesh(test::BrickSplit::Pyramid, {1, 1, 0}, {2, 2, 1}, {2, 2, 2}, field, 3));
  Bounds b;
  for (const auto& p : parts) b.extend(p.bounds());
  const View view(Camera::framing(b, 1.0, 30, 20), 64, 64, b);
  TransferFunction tf = test::makeTf({{0.0, 0.0}, {0.45, 0.05}, {0.5, 0.6}, {0.55, 0.05}, {1.0, 0.1}});
  tf.color = {{0.0, {0, 0, 1}}, {0.5, {0, 1, 0}}, {1.0, {1, 0, 0}}};
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = 2;
  gs.dt = 0.05;
  const ParticleGenerator gen(tau, view, gs);
  const Projector proj(view, 2, tf);

  struct Item {
    size_t part, cell;
  };
  std::vector<Item> order;
  for (size_t p = 0; p < parts.size(); ++p)
    for (size_t c = 0; c < parts[p].cellCount(); ++c) order.push_back({p, c});
  auto render = [&](const std::vector<Item>& items) {
    SubpixelBuffer buf(0, 0, 128, 128);
    GenerationStats stats;
    for (const Item& it : items)
      gen.generate(parts[it.part], it.cell, 0, stats, [&](const Particle& p) { proj.project(p, buf); });
    std::vector<Subpixel> out;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) out.push_back(buf.at(x, y));
    return std::make_pair(out, stats.particles);
  };
  const auto [ref, count] = render(order);
  REQUIRE(count > 1000);
  std::vector<Item> reversed(order.rbegin(), order.rend());
  std::vector<Item> shuffled = order;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(42));
  for (const auto& items : {reversed, shuffled}) {
    const auto [other, other_count] = render(items);
    CHECK(other_count == count);
    bool same = true;
    for (size_t i = 0; i < ref.size(); ++i)
      same = same && std::memcmp(&ref[i], &other[i], sizeof(Subpixel)) == 0;
    CHECK(same);
  }
}

TEST_CASE("invalid, degenerate and non-finite cells are skipped and counted") {
  Partition p = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {3, 1, 1}, {3, 1, 1},
                              [](const glm::dvec3&) { return 0.5; });
  // Cell 0: inverted (swap top and bottom faces).
  for (int i = 0; i < 4; ++i)
    std::swap(p.connectivity[p.offsets[0] + i], p.connectivity[p.offsets[0] + 4 + i]);
  // Cell 1: degenerate (all top nodes onto the bottom ones).
  for (int i = 0; i < 4; ++i) p.connectivity[p.offsets[1] + 4 + i] = p.connectivity[p.offsets[1] + i];
  // Cell 2: a NaN at one node that only it uses (the last node).
  p.scalars[p.connectivity[p.offsets[2] + 6]] = std::nanf("");
  const Bounds b = p.bounds();
  const View view(Camera::framing(b, 1.0), 32, 32, b);
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.5}, {1.0, 0.5}}));
  GeneratorSettings gs;
  gs.dt = 0.1;
  const ParticleGenerator gen(tau, view, gs);
  GenerationStats stats;
  uint64_t emitted = 0;
  for (size_t c = 0; c < 3; ++c) gen.generate(p, c, 0, stats, [&](const Particle&) { ++emitted; });
  CHECK(stats.cells == 3);
  CHECK(stats.cells_invalid == 2);
  CHECK(stats.cells_nonfinite == 1);
  CHECK(emitted == 0);
}

TEST_CASE("tiny cells and slivers get exactly their share of particles") {
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.3}, {1.0, 0.3}}));
  const double tau0 = -std::log1p(-0.3);
  struct Case {
    const char* name;
    glm::dvec3 size;
  };
  // A cell 1e-6 the size of a unit cell (volume 1e-18), and slivers of aspect 1e4 (boundary-layer cells).
  for (const Case& k : {Case{"tiny", {1e-6, 1e-6, 1e-6}}, Case{"sliver", {1.0, 1.0, 1e-4}},
                        Case{"needle", {1e-4, 1e-4, 1.0}}}) {
    INFO(k.name);
    const Partition cell = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, k.size, {1, 1, 1},
                                         [](const glm::dvec3&) { return 0.5; });
    const Bounds b = cell.bounds();
    const View view(Camera::framing(b, 1.0, 10, 10, 1.0, true), 64, 64, b);
    GeneratorSettings gs;
    gs.dt = 0.05 * b.diagonal();
    gs.level = 2;
    const ParticleGenerator gen(tau, view, gs);
    const double l = view.pixelLength(1.0), area = (l / 2) * (l / 2);
    const double cap = area * (1.0 / (8.0 * std::pow(l / 4, 3))) * gs.dt;
    const double expected = std::min(tau0, cap) / (area * gs.dt) * k.size.x * k.size.y * k.size.z;
    double sum = 0;
    const int reps = 200;
    bool inside = true;
    for (int r = 0; r < reps; ++r) {
      GenerationStats stats;
      gen.generate(cell, 0, uint32_t(r), stats, [&](const Particle& p) {
        for (int a = 0; a < 3; ++a) inside = inside && p.position[a] >= 0 && p.position[a] <= k.size[a];
      });
      CHECK(stats.cells_invalid == 0);
      CHECK(stats.expected_particles == Approx(expected).epsilon(1e-6));
      sum += double(stats.particles);
    }
    CHECK(inside);
    // The mean count over repetitions is the expectation: Var(count) <= 1/4 per repetition (eq. 9).
    CHECK(std::abs(sum / reps - expected) < 5 * std::sqrt(0.25 / reps));
  }
}

TEST_CASE("streaming generation does not grow memory with the particle count") {
  // One cell producing ~2e7 particles: the sink counts them; nothing is stored.
  const Partition cell = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {1, 1, 1},
                                       [](const glm::dvec3&) { return 0.5; });
  const Bounds b = cell.bounds();
  const View view(Camera::framing(b, 1.0, 0, 0, 1.0, true), 1000, 1000, b);
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.9}, {1.0, 0.9}}));
  GeneratorSettings gs;
  gs.dt = 0.25;
  gs.level = 4;
  const ParticleGenerator gen(tau, view, gs);
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  GenerationStats stats;
  uint64_t n = 0;
  gen.generate(cell, 0, 0, stats, [&](const Particle&) { ++n; });
  getrusage(RUSAGE_SELF, &after);
  REQUIRE(n > 10000000);
  CHECK(n == stats.particles);
  // ru_maxrss is in KiB: growth under 16 MiB while 2e7 particles (>= 640 MB if stored) streamed through.
  CHECK(after.ru_maxrss - before.ru_maxrss < 16 * 1024);
}

TEST_CASE("the mean particle count over many repetitions matches the integral of eq. 8") {
  // A distorted hexahedron with a strongly trilinear field, a smooth and a step transfer function. The
  // reference integral is the midpoint rule on 128^3 parametric sub-cubes (the per-cell count itself
  // is accurate to 1% of it, particle_count_test). Each repetition's count is floor or ceil of the
  // expectation (eq. 9), so its variance is at most 1/4: the mean of R repetitions lies within
  // 1% + 5 sqrt(0.25 / R) of the integral (false-alarm rate of the statistical part below 6e-7).
  Partition hex = distortedHex();
  const float values[8] = {0.0f, 0.9f, 0.2f, 0.7f, 0.4f, 1.0f, 0.1f, 0.6f};
  hex.scalars.assign(values, values + 8);
  const Bounds b = hex.bounds();
  const View view(orthoCamera(b), 80, 80, b);
  std::vector<glm::dvec3> x(hex.points.begin(), hex.points.end());
  std::vector<double> s(hex.scalars.begin(), hex.scalars.end());
  for (const auto& tf : {test::makeTf({{0.0, 0.05}, {1.0, 0.6}}),
                         test::makeTf({{0.0, 0.0}, {0.45, 0.0}, {0.45, 0.4}, {1.0, 0.4}})}) {
    const OpticalDepthTable tau(tf);
    GeneratorSettings gs;
    gs.level = 2;
    gs.dt = 0.5;
    const ParticleGenerator gen(tau, view, gs);
    const double l = view.pixelLength(1.0), area = (l / 2) * (l / 2);
    const double cap = area * (1.0 / (8.0 * std::pow(l / 4, 3))) * gs.dt;
    const int m = 128;
    double integral = 0;
    for (int a = 0; a < m; ++a)
      for (int c = 0; c < m; ++c)
        for (int d = 0; d < m; ++d) {
          const glm::dvec3 q((a + 0.5) / m, (c + 0.5) / m, (d + 0.5) / m);
          const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, q)));
          integral += std::min(tau(geom::interpolate(CellType::Hexahedron, s, q)), cap) * j;
        }
    integral *= 1.0 / (double(m) * m * m) / (area * gs.dt);
    const int reps = 400;
    double sum = 0;
    for (int r = 0; r < reps; ++r) {
      GenerationStats stats;
      gen.generate(hex, 0, uint32_t(r), stats, [](const Particle&) {});
      sum += double(stats.particles);
    }
    INFO("mean " << sum / reps << " integral " << integral);
    REQUIRE(integral > 100);
    CHECK(std::abs(sum / reps - integral) <= 0.01 * integral + 5 * std::sqrt(0.25 / reps));
  }
}
