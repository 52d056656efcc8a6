#include "compute/sampling/particle_generator.h"

#include <sys/resource.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <glm/glm.hpp>
#include "support/catch.h"

#include "common/model/subpixel_buffer.h"
#include "compute/projection/projector.h"
#include "compute/sampling/cell_sampler.h"
#include "tests/support/box_mesh.h"
#include "tests/support/face_on_camera.h"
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

namespace {

// The clamp tests' slab: [0, 1]^2 x [0, 0.1] in n x n x nz hexahedra, the scalar 0.5 everywhere.
Partition clampSlab(int n, int nz) {
  return test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 0.1}, {n, n, nz},
                       [](const glm::dvec3&) { return 0.5; });
}

}  // namespace

TEST_CASE("cells the clamp may limit are settled by the bound too, and counted as clamped") {
  // The clamp test's slab in 4096 cells, on 16 x 16 pixels of 1/16 (cap = L dt / l = 1.6 L, tau 15:
  // clamped below L = 10): each expects 0.1 particles at L = 1, so most are settled by the bound of N,
  // which includes the clamp. Each settled cell draws nothing with its N either, and its clamp is
  // counted all the same.
  const Partition slab = clampSlab(32, 4);
  const View view(test::faceOnCamera(), 16, 16, slab.bounds());
  const OpticalDepthTable tau(test::makeTf({{0.0, -std::expm1(-15.0)}, {1.0, -std::expm1(-15.0)}}));
  GeneratorSettings gs;
  gs.dt = 0.1;
  const ParticleGenerator gen(tau, view, gs);
  GenerationStats stats;
  double exact_sum = 0;
  uint64_t drawn_by_settled = 0;
  for (size_t c = 0; c < slab.cellCount(); ++c) {
    CellPlan plan;
    const uint64_t bounded_before = stats.cells_bounded;
    gen.plan(slab, c, 0, plan, stats);
    CellSummary summary;
    summarizeCell(slab, c, tau, summary);
    GenerationStats unused;
    const double n = gen.frameCell(slab, c, summary, 0, 0, unused).expected;  // N itself (no bound)
    exact_sum += n;
    CellRandom rng(gs.seed, slab.cellId(c).value, 0);
    if (stats.cells_bounded > bounded_before) drawn_by_settled += drawCount(gs.count_mode, n, rng);
  }
  CHECK(stats.cells_bounded > slab.cellCount() / 2);
  CHECK(drawn_by_settled == 0);
  CHECK(stats.cells_clamped == slab.cellCount());
  CHECK(stats.level_unclamped == 10);
  // The settled cells' estimate is the clamped density times the volume: N itself here.
  CHECK(stats.expected_particles == Approx(exact_sum).epsilon(1e-5));
  CHECK(stats.expected_particles_clamped == Approx(stats.expected_particles));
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
    // The mean count over repetitions is the expectation: the count is Poisson, Var = N per
    // repetition; 5 standard errors (false-alarm rate below 6e-7).
    CHECK(std::abs(sum / reps - expected) < 5 * std::sqrt(expected / reps));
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
  // is accurate to 1% of it, particle_count_test). Each repetition's count is Poisson with the
  // expectation as its mean and variance: the mean of R repetitions lies within 1% + 5 sqrt(N / R)
  // of the integral (false-alarm rate of the statistical part below 6e-7).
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
    CHECK(std::abs(sum / reps - integral) <= 0.01 * integral + 5 * std::sqrt(integral / reps));
  }
}

namespace {

// Eq. 8 in perspective by brute force: the midpoint rule on m^3 parametric sub-cubes of a
// hexahedron, with each point's own cross-section A(x) = pixelFootprint(x) / L^2 and hard-core
// limit rho_max(x) from the pixel length at its depth (eqs. 5-7), straight from the View.
double perspectiveReference(const Partition& hex, const View& view, const OpticalDepthTable& tau, int level,
                            double dt, int m) {
  std::vector<glm::dvec3> x;
  std::vector<double> s;
  for (uint32_t id : hex.cellNodes(0)) {
    x.push_back(hex.points[id]);
    s.push_back(hex.scalars[id]);
  }
  double sum = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const glm::dvec3 q((a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m);
        const glm::dvec3 p = geom::toPhysical(CellType::Hexahedron, x, q);
        const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, q)));
        const double area = view.pixelFootprint(p) / (double(level) * level);
        const double l = view.pixelLength(std::max(view.depthOf(p), view.nearDistance()));
        const double rho_max = 1.0 / (8.0 * std::pow(l / (2.0 * level), 3));
        sum += std::min(tau(geom::interpolate(CellType::Hexahedron, s, q)) / (area * dt), rho_max) * j;
      }
  return sum / (double(m) * m * m);
}

}  // namespace

TEST_CASE("perspective counts integrate the product of min(tau, cap) and the perspective weight") {
  // A box along the view axis, from depth 1 to depth 1.5 or 1.9 (one cell, not split), with the
  // scalar rising or falling with depth. Multiplying the cell means of min(tau, cap) and of the
  // weight A(x_c) / A(x) instead of integrating their product was off by -13 % / +16 % at 1 to 1.5
  // and -19 % / +28 % at 1 to 1.9. Also a cell near the eye (depths 0.5 to 1.5, split into pieces)
  // with a strongly trilinear field, which the split used to linearise on the cell's 6 tetrahedra.
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.center = {0, 0, -1};
  cam.up = {0, 1, 0};
  cam.fovy_deg = 30;
  cam.near_dist = 0.01;
  struct Case {
    double z_near, z_far, half_width;
    bool rising, trilinear;
  };
  const Case cases[] = {{1.0, 1.5, 0.2, true, false}, {1.0, 1.5, 0.2, false, false},
                        {1.0, 1.9, 0.2, true, false}, {1.0, 1.9, 0.2, false, false},
                        {0.5, 1.5, 0.1, true, true},  {0.5, 1.5, 0.1, false, true}};
  const TransferFunction ramp = test::makeTf({{0.0, 0.0}, {1.0, 0.8}});
  // Opacity up to 1 - 1e-4 (tau 9.2): above the cap (about 8 at depth 1.5 here), so the clamp acts
  // in part of the cell and its own variation with depth matters too.
  const TransferFunction opaque = test::makeTf({{0.0, 0.0}, {0.5, 0.3}, {1.0, 0.9999}});
  for (const Case& k : cases)
    for (const TransferFunction* tf : {&ramp, &opaque}) {
      Partition hex =
          test::boxMesh(test::BrickSplit::Hexahedron, {-k.half_width, -k.half_width, -k.z_far},
                        {k.half_width, k.half_width, -k.z_near}, {1, 1, 1}, [&](const glm::dvec3& p) {
                          const double t = (-p.z - k.z_near) / (k.z_far - k.z_near);  // 0 near, 1 far
                          const double depth_term = k.rising ? t : 1 - t;
                          if (!k.trilinear) return depth_term;
                          const double u = (p.x + k.half_width) / (2 * k.half_width);
                          const double v = (p.y + k.half_width) / (2 * k.half_width);
                          return 0.15 + 0.7 * depth_term * (k.rising ? u * v : 1 - u * v);
                        });
      const Bounds b = hex.bounds();
      const View view(cam, 64, 64, b);
      const OpticalDepthTable tau(*tf);
      GeneratorSettings gs;
      gs.level = 1;
      gs.dt = 0.1;
      const ParticleGenerator gen(tau, view, gs);
      GenerationStats stats;
      gen.generate(hex, 0, 0, stats, [](const Particle&) {});
      // The midpoint rule converges as 1/m^2 (the clamp's kink included): extrapolated from m = 50
      // and 100 (Richardson), accurate to about 0.02 % (m = 120 and 80 differ by 0.2 % unextrapolated).
      const double ref = (4.0 * perspectiveReference(hex, view, tau, gs.level, gs.dt, 100) -
                          perspectiveReference(hex, view, tau, gs.level, gs.dt, 50)) /
                         3.0;
      INFO("depths " << k.z_near << " to " << k.z_far << (k.rising ? ", rising" : ", falling")
                     << (k.trilinear ? ", trilinear" : "") << (tf == &opaque ? ", clamped" : "") << ": count "
                     << stats.expected_particles << " reference " << ref);
      REQUIRE(ref > 1000);
      CHECK(stats.expected_particles == Approx(ref).epsilon(0.005));
      if (!k.trilinear) {
        // The same box as 6 tetrahedra (the affine field is the same field): their counts add up to
        // the same integral (the tetrahedra's own perspective paths).
        const Partition tets =
            test::boxMesh(test::BrickSplit::Tetra, {-k.half_width, -k.half_width, -k.z_far},
                          {k.half_width, k.half_width, -k.z_near}, {1, 1, 1}, [&](const glm::dvec3& p) {
                            const double t = (-p.z - k.z_near) / (k.z_far - k.z_near);
                            return k.rising ? t : 1 - t;
                          });
        GenerationStats tet_stats;
        for (size_t c = 0; c < tets.cellCount(); ++c) {
          CellPlan plan;
          gen.plan(tets, c, 0, plan, tet_stats);
        }
        INFO("as tetrahedra: " << tet_stats.expected_particles);
        CHECK(tet_stats.expected_particles == Approx(ref).epsilon(0.005));
      }
    }
}

namespace {

bool sameParticle(const Particle& a, const Particle& b) {
  return std::memcmp(&a.position, &b.position, sizeof a.position) == 0 &&
         std::memcmp(&a.scalar, &b.scalar, sizeof a.scalar) == 0;
}

}  // namespace

TEST_CASE("any split of a cell's particles into ranges drawn by any threads gives the same particles") {
  // What a pipeline splitting a huge cell between threads relies on: particle k comes from random
  // numbers of its own (half of its pair's block, then its stream k).
  // A rejection-sampled hexahedron, an exactly sampled one (narrow spike) and a near-eye split cell.
  struct Case {
    const char* name;
    Partition cell;
    Camera camera;
    TransferFunction tf;
  };
  std::vector<Case> cases;
  {
    Partition hex = distortedHex();
    const float values[8] = {0.0f, 0.9f, 0.2f, 0.7f, 0.4f, 1.0f, 0.1f, 0.6f};
    hex.scalars.assign(values, values + 8);
    cases.push_back({"rejection", hex, orthoCamera(hex.bounds()), test::makeTf({{0.0, 0.05}, {1.0, 0.6}})});
    cases.push_back(
        {"exact", hex, orthoCamera(hex.bounds()),
         test::makeTf({{0.0, 0.0}, {0.5 - 1e-4, 0.0}, {0.5, 0.9}, {0.5 + 1e-4, 0.0}, {1.0, 0.0}})});
    Camera near;
    near.eye = {0.5, 0.5, 2.2};
    near.center = {0.5, 0.5, 0.0};
    near.up = {0, 1, 0};
    near.fovy_deg = 60;
    near.near_dist = 0.01;
    cases.push_back({"near-eye split", hex, near, test::makeTf({{0.0, 0.05}, {1.0, 0.6}})});
    // Rejection in perspective (the density at each candidate) in a tetrahedron.
    const Partition tets =
        test::boxMesh(test::BrickSplit::Tetra, {0, 0, 0}, {1, 1, 1}, {1, 1, 1},
                      [](const glm::dvec3& x) { return 0.3 * x.x + 0.5 * x.y + 0.2 * x.z; });
    Camera far = near;
    far.eye = {0.4, 0.6, 6.0};
    far.fovy_deg = 15;
    cases.push_back({"perspective tetrahedron", tets, far, test::makeTf({{0.0, 0.05}, {1.0, 0.6}})});
  }
  for (const Case& k : cases) {
    INFO(k.name);
    const Bounds b = k.cell.bounds();
    const View view(k.camera, 200, 200, b);
    const OpticalDepthTable tau(k.tf);
    GeneratorSettings gs;
    gs.level = 2;
    gs.dt = 0.05;
    const ParticleGenerator gen(tau, view, gs);
    CellPlan plan;
    GenerationStats stats;
    REQUIRE(gen.plan(k.cell, 0, 3, plan, stats));
    REQUIRE(plan.count > 100);
    if (std::string(k.name) == "exact") CHECK(stats.cells_exact == 1);
    if (std::string(k.name) == "near-eye split") CHECK(stats.cells_split == 1);
    if (std::string(k.name) == "perspective tetrahedron") {
      CHECK(plan.type == CellType::Tetra);
      CHECK_FALSE(plan.uniform);
      INFO("split " << stats.cells_split << " exact " << stats.cells_exact << " count " << plan.count);
      CHECK(plan.pieces.empty());
    }
    // One thread, in order.
    std::vector<Particle> serial;
    std::vector<uint64_t> serial_index;
    GenerationStats serial_stats;
    for (uint64_t i = 0; i < plan.count; ++i) {
      Particle p;
      if (gen.drawParticle(plan, i, p, serial_stats)) {
        serial.push_back(p);
        serial_index.push_back(i);
      }
    }
    // Every particle is drawn (the bounded rejection never gives up with rigorous bounds): ranges
    // that agree only because all of them are empty prove nothing.
    CHECK(serial_stats.particles_given_up == 0);
    CHECK(serial_stats.bound_exceeded == 0);
    CHECK(serial.size() == plan.count);
    // No two particles are the same (samples 2 j and 2 j + 1 take their first candidates from one
    // block's two halves: a half served twice would repeat a particle).
    std::set<std::array<double, 4>> distinct;
    for (const Particle& p : serial) distinct.insert({p.position.x, p.position.y, p.position.z, p.scalar});
    CHECK(distinct.size() == serial.size());
    // Uneven ranges drawn by three threads, each range's particles kept by index.
    const uint64_t n = plan.count;
    const uint64_t cuts[] = {0, 1, n / 3, n / 3 + 7, n - 1, n};
    std::vector<std::vector<std::pair<uint64_t, Particle>>> parts(std::size(cuts) - 1);
    std::vector<GenerationStats> part_stats(parts.size());
    std::vector<std::thread> threads;
    for (int t = 0; t < 3; ++t)
      threads.emplace_back([&, t] {
        for (size_t r = parts.size(); r-- > 0;)  // in reverse, ranges r = t, t + 3, ...
          if (int(r % 3) == t)
            for (uint64_t i = cuts[r]; i < cuts[r + 1]; ++i) {
              Particle p;
              if (gen.drawParticle(plan, i, p, part_stats[r])) parts[r].push_back({i, p});
            }
      });
    for (auto& th : threads) th.join();
    std::vector<std::pair<uint64_t, Particle>> merged;
    for (const auto& p : parts) merged.insert(merged.end(), p.begin(), p.end());
    REQUIRE(merged.size() == serial.size());
    bool same = true;
    for (size_t i = 0; i < merged.size(); ++i)
      same = same && merged[i].first == serial_index[i] && sameParticle(merged[i].second, serial[i]);
    CHECK(same);
    // generateRange agrees too, over ranges that start and end inside a pair of samples or between
    // pairs (the staged loop serves lanes two at a time from their pair's block).
    for (const auto& [begin, end] : {std::pair{cuts[2], cuts[4]}, std::pair{uint64_t(1), n - 2},
                                     std::pair{uint64_t(2), n - 1}, std::pair{uint64_t(3), uint64_t(4)}}) {
      INFO("range [" << begin << ", " << end << ")");
      std::vector<Particle> ranged;
      GenerationStats s;
      gen.generateRange(plan, begin, end, s, [&](const Particle& p) { ranged.push_back(p); });
      size_t first = 0;
      while (first < serial_index.size() && serial_index[first] < begin) ++first;
      REQUIRE(ranged.size() == end - begin);
      REQUIRE(ranged.size() <= serial.size() - first);
      bool range_same = true;
      for (size_t i = 0; i < ranged.size(); ++i)
        range_same = range_same && sameParticle(ranged[i], serial[first + i]);
      CHECK(range_same);
    }
  }
}

TEST_CASE(
    "an extreme count is planned in 64 bits, reported, and its particles far apart in the range are "
    "distinct") {
  // A unit cube at alpha near 1 (tau 27.6, below the cap 1600), L = 16 and pixels of 1e-4: about
  // 7e13 particles, far beyond 2^32. Only planned, and a few particles drawn by index (a pipeline
  // would split the range between threads).
  const Partition box = test::boxMesh(test::BrickSplit::Hexahedron, {0, 0, 0}, {1, 1, 1}, {1, 1, 1},
                                      [](const glm::dvec3&) { return 0.5; });
  Camera cam = Camera::framing(box.bounds(), 1.0, 0, 0, 1.0, true);
  cam.ortho_height = 1.0;
  const View view(cam, 10000, 10000, box.bounds());
  const OpticalDepthTable tau(test::makeTf({{0.0, 1.0 - 1e-12}, {1.0, 1.0 - 1e-12}}));
  GeneratorSettings gs;
  gs.level = 16;
  gs.dt = 0.01;
  const ParticleGenerator gen(tau, view, gs);
  CellPlan plan;
  GenerationStats stats;
  REQUIRE(gen.plan(box, 0, 0, plan, stats));
  INFO("count " << plan.count << " expected " << plan.expected);
  CHECK(plan.count > (uint64_t(1) << 32));
  // Poisson: within 5 standard deviations of the mean.
  CHECK(std::abs(double(plan.count) - plan.expected) < 5 * std::sqrt(plan.expected));
  CHECK(stats.cells_extreme == 1);
  CHECK(stats.max_cell_particles == plan.count);
  CHECK(stats.cells_clamped == 0);
  // Particles 5, 2^32 + 5, 2^33 + 5 and count - 1: each from its own random numbers (a 32-bit stream
  // index would make the first two the same particle, a 32-bit pair index the first and the third).
  Particle a, b, c, d, a2;
  GenerationStats s;
  REQUIRE(gen.drawParticle(plan, 5, a, s));
  REQUIRE(gen.drawParticle(plan, (uint64_t(1) << 32) + 5, b, s));
  REQUIRE(gen.drawParticle(plan, (uint64_t(1) << 33) + 5, d, s));
  REQUIRE(gen.drawParticle(plan, plan.count - 1, c, s));
  REQUIRE(gen.drawParticle(plan, 5, a2, s));
  CHECK_FALSE(sameParticle(a, b));
  CHECK_FALSE(sameParticle(a, d));
  CHECK_FALSE(sameParticle(a, c));
  CHECK(sameParticle(a, a2));
}

TEST_CASE("a 1e-6 cell at an offset of 1e7 gives the particles of the same cell at the origin, moved") {
  // Node coordinates on a grid of 2^-24 (exact in double at 1e7, whose ulp is 2^-29), a distorted
  // cell of edge about 2^-20: relative to its first node the cell is bit for bit the one at the
  // origin. Working relative to the first node, every accept decision is the same and the particles
  // differ by the rounding of the final addition (<= 1 ulp of 1e7, 1.9e-9). In absolute coordinates
  // the Jacobian of such a cell was off by 5e-3 and the particles differed.
  const glm::dvec3 offset(1e7, -1e7, 1e7);
  auto cell = [&](const glm::dvec3& at) {
    Partition p = distortedHex();
    for (auto& x : p.points) x = at + glm::round(x * 0x1p-20 * 0x1p24) * 0x1p-24;
    return p;
  };
  const Partition here = cell(glm::dvec3(0)), there = cell(offset);
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.4}, {1.0, 0.4}}));
  GeneratorSettings gs;
  gs.level = 2;
  gs.dt = 1e-7;
  Camera cam = orthoCamera(here.bounds());
  Camera cam_there = cam;
  cam_there.eye += offset;
  cam_there.center += offset;
  const View view_here(cam, 64, 64, here.bounds()), view_there(cam_there, 64, 64, there.bounds());
  const ParticleGenerator gen_here(tau, view_here, gs), gen_there(tau, view_there, gs);
  std::vector<Particle> a, b;
  GenerationStats sa, sb;
  gen_here.generate(here, 0, 0, sa, [&](const Particle& p) { a.push_back(p); });
  gen_there.generate(there, 0, 0, sb, [&](const Particle& p) { b.push_back(p); });
  REQUIRE(a.size() > 1000);
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const glm::dvec3 d = (b[i].position - offset) - a[i].position;
    worst = std::max({worst, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
  }
  INFO("largest difference " << worst << " for a cell of edge " << 0x1p-20);
  CHECK(worst <= 4e-9);
}

TEST_CASE("clamped cells are counted, with the sub-pixel level that lifts the clamp") {
  // Orthographic, pixels of 1/64, dt = 0.1: cap = L dt / l = 6.4 L. Opacity 1 - e^-15 (tau 15) is
  // clamped at L = 1 and 2 and not at L = 3 = ceil(15 / 6.4).
  const Partition slab = clampSlab(4, 1);
  const View view(test::faceOnCamera(), 64, 64, slab.bounds());
  const double alpha = -std::expm1(-15.0);
  const OpticalDepthTable tau(test::makeTf({{0.0, alpha}, {1.0, alpha}}));
  for (int level : {1, 2, 3}) {
    GeneratorSettings gs;
    gs.level = level;
    gs.dt = 0.1;
    const ParticleGenerator gen(tau, view, gs);
    GenerationStats stats;
    for (size_t c = 0; c < slab.cellCount(); ++c) {
      CellPlan plan;
      gen.plan(slab, c, 0, plan, stats);
    }
    INFO("L = " << level);
    if (level < 3) {
      CHECK(stats.cells_clamped == slab.cellCount());
      CHECK(stats.expected_particles_clamped == Approx(stats.expected_particles));
      CHECK(stats.level_unclamped == 3);
    } else {
      CHECK(stats.cells_clamped == 0);
      CHECK(stats.expected_particles_clamped == 0);
      CHECK(stats.level_unclamped == 0);
    }
  }
}
