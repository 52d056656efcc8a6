// The adaptive full count of hexahedra and pyramids (compute/model/adaptive_count.h) and the
// piecewise-quartic optical depth it and the tetrahedral counts use (compute/model/tau_pieces.h).
#include "compute/model/adaptive_count.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <glm/glm.hpp>
#include "support/catch.h"

#include "common/base/counter_rng.h"
#include "common/model/camera.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/cell_summary.h"
#include "compute/model/gauss_rules.h"
#include "compute/model/particle_count.h"
#include "compute/model/tau_pieces.h"
#include "compute/model/tet_integral.h"
#include "tests/support/count_reference.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

// A distorted hexahedron (non-planar faces) with a trilinear field that has strong bilinear terms.
const std::vector<glm::dvec3> kHex = {{0, 0, 0},     {1.2, 0.1, 0},    {1.0, 1.1, 0.2}, {-0.1, 0.9, 0},
                                      {0.1, 0, 1.0}, {1.0, -0.1, 1.2}, {1.3, 1.2, 1.1}, {0, 1, 0.9}};
const std::vector<double> kHexValues = {0.0, 0.9, 0.2, 0.7, 0.4, 1.0, 0.1, 0.6};
const std::vector<glm::dvec3> kPyramid = {
    {0, 0, 0}, {1.1, 0.1, 0}, {1.0, 1.2, 0.1}, {0, 0.9, -0.1}, {0.6, 0.5, 1.3}};
const std::vector<double> kPyramidValues = {0.1, 0.8, 0.3, 0.55, 0.95};

// Midpoint rule over m^3 parametric sub-cubes (the pyramid is the collapsed hexahedron, its apex node
// repeated) of min(tau(s), cap) |det J| / (A dt), with tau the exact optical depth of the transfer
// function (`exact`). Its error is O(1/m^2) for a continuous tau.
template <class Tau>
double midpoint(std::span<const glm::dvec3> x, std::span<const double> s, Tau&& exact, double cap, double inv,
                int m) {
  std::vector<glm::dvec3> hx(x.begin(), x.end());
  std::vector<double> hs(s.begin(), s.end());
  while (hx.size() < 8) {
    hx.push_back(x.back());
    hs.push_back(s.back());
  }
  double sum = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) {
        const glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m);
        const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, hx, p)));
        sum += std::min(exact(geom::interpolate(CellType::Hexahedron, hs, p)), cap) * j;
      }
  return sum / (double(m) * m * m) * inv;
}

// Corner i of a cube of edge `size` at the origin, moved by up to jitter / 2 of the edge per axis.
glm::dvec3 jitteredCorner(size_t i, double size, double jitter, CellRandom& rng) {
  static constexpr double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                         {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
  const glm::dvec3 offset(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
  return size * (c + jitter * offset);
}

// The exact tau of a piecewise-linear opacity.
struct ExactTau {
  std::vector<TfOpacityPoint> pts;
  double operator()(double s) const { return test::exactTau(pts, s); }
};

}  // namespace

TEST_CASE("the adaptive count across transfer-function points and the cap meets the count's tolerance") {
  // The reference: the midpoint rule at m = 64 and 128, extrapolated (error O(1/m^2)), its own error
  // taken as the change between the two. The count's tolerance (0.01 particles or 2e-3 of N) is what
  // its convergence test aims at, not a proven bound: the check allows twice it plus the reference's
  // error (deterministic, no false alarms). The worst case here is the narrow spike across the whole
  // hexahedron (N = 570: the sub-cubes reach the depth limit; -0.31 % with a finer reference); the
  // uniform split used before missed the clamped case by 2.3 times the tolerance (+0.46 %).
  const std::vector<std::vector<TfOpacityPoint>> tfs = {
      {{0.0, 0.0}, {0.5, 0.3}, {1.0, 0.05}},                           // a kink
      {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}},  // a narrow spike
      {{0.0, 0.02}, {0.3, 0.6}, {0.62, 0.1}, {1.0, 0.9}},              // three pieces, steep
  };
  struct Shape {
    CellType type;
    const std::vector<glm::dvec3>& x;
    const std::vector<double>& s;
  };
  const Shape shapes[] = {{CellType::Hexahedron, kHex, kHexValues},
                          {CellType::Pyramid, kPyramid, kPyramidValues}};
  const double inv = 2000.0;  // 1/(A dt): N of a few hundred to a few thousand particles
  int pyramid_lines = 0;
  for (const auto& pts : tfs)
    for (const Shape& shape : shapes)
      for (const double cap : {1e9, 0.5}) {  // never clamped; clamped over part of the cell
        const OpticalDepthTable tau(test::makeTf(pts));
        const ExactTau exact{pts};
        CountDensity density;
        density.uniform = {inv, cap * inv};
        const CellShape cell{shape.type, shape.x, shape.s, glm::dvec3(0)};
        const CellCount count = adaptiveCount(cell, tau, density, cap);
        const double n = count.expected;
        const double r128 = midpoint(shape.x, shape.s, exact, cap, inv, 64);
        const double r256 = midpoint(shape.x, shape.s, exact, cap, inv, 128);
        const double ref = (4 * r256 - r128) / 3, ref_error = std::abs(r256 - r128);
        INFO("tf points " << pts.size() << ", type " << int(shape.type) << ", cap " << cap << ": count " << n
                          << (count.line_rule ? " (line rule)" : " (octants)") << ", reference " << ref
                          << " +- " << ref_error);
        REQUIRE(ref > 100);
        CHECK(std::abs(n - ref) <= 2 * countTolerance(ref) + ref_error);
        pyramid_lines += shape.type == CellType::Pyramid && count.line_rule;
      }
  // The line rule takes the pyramids too (the collapsed face contributes nothing): all but the spike
  // without the cap, which its grids do not resolve.
  CHECK(pyramid_lines >= 5);
}

TEST_CASE(
    "piecewise-quartic tau gives tetrahedral means within its bound, with far fewer pieces than knots") {
  // Against the table's exact walk (tetMean), which is within the table's relative tolerance of the
  // exact tau: |pieces - walk| <= pieces' bound + tolerance x walk. Random tetrahedra of every width.
  for (const auto& pts : std::vector<std::vector<TfOpacityPoint>>{
           {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}},
           {{0.0, 0.0}, {0.2, 0.1}, {0.5, 0.95}, {0.7, 0.3}, {1.0, 0.6}}}) {
    const OpticalDepthTable tau(test::makeTf(pts));
    const TauPieces& pieces = tau.pieces();
    INFO("table knots " << tau.knots().size() << ", pieces " << pieces.size());
    CHECK(pieces.size() * 3 < tau.knots().size());
    const PiecewiseLinear g{tau.knots(), tau.values()};
    CellRandom rng(7, 1, 0);
    int claimed = 0;
    for (int t = 0; t < 20000; ++t) {
      const double centre = 1.2 * rng.uniform() - 0.1, width = std::pow(10.0, -4.0 * rng.uniform());
      double v[4];
      for (double& x : v) x = centre + width * (rng.uniform() - 0.5);
      const TauPieces::Mean m = pieces.tetMean(v);
      if (!(m.error < INFINITY)) continue;
      ++claimed;
      const double walk = tetMean(v, g, INFINITY);
      CHECK(m.error <= TauPieces::kRelativeError * 3.0);  // alpha <= 0.95: tau <= 3
      CHECK(std::abs(m.value - walk) <=
            m.error + 1.0001 * OpticalDepthTable::kDefaultTolerance * walk + 1e-15);
    }
    CHECK(claimed == 20000);  // every piece of these transfer functions is analytic
  }
}

TEST_CASE("cappedTetMean uses the pieces only where they are accurate enough, else walks the table") {
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}}));
  const PiecewiseLinear g{tau.knots(), tau.values()};
  const double wide[4] = {0.40, 0.47, 0.52, 0.60};  // many knots inside
  const double walk = tetMean(wide, g, INFINITY);
  CHECK(cappedTetMean(tau, wide, INFINITY) == Approx(walk).epsilon(2e-4));
  // The cap crossed inside the spike's two pieces: the pieces below it, the cap above.
  CHECK(cappedTetMean(tau, wide, 0.3) != tetMean(wide, g, 0.3));
  CHECK(cappedTetMean(tau, wide, 0.3) == Approx(tetMean(wide, g, 0.3)).epsilon(2e-4));
  // A range at zero opacity: the walk (the pieces' relative bound cannot hold at zero).
  const double clear[4] = {0.1, 0.2, 0.3, 0.4};
  CHECK(cappedTetMean(tau, clear, INFINITY) == 0.0);
}

TEST_CASE("capped tetrahedral means from the pieces are within their bound, on ramps to full opacity too") {
  // The pieces with a cap against the table's walk with the same cap: |pieces - walk| <= the pieces'
  // bound + the table's tolerance x walk (min(., cap) changes neither difference). Random tetrahedra
  // of every width across a spike, a ramp to alpha = 1 (its analytic part now has pieces, the sliver
  // at the opaque end none) and a ramp down from alpha = 1, under caps from 0.05 to beyond the
  // opaque depth. Ranges at or above the cap where alpha reaches 1 are claimed exactly.
  for (const auto& pts : std::vector<std::vector<TfOpacityPoint>>{
           {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}},
           {{0.0, 0.0}, {0.3, 0.0}, {1.0, 1.0}},
           {{0.0, 1.0}, {0.6, 0.2}, {1.0, 0.0}}}) {
    const OpticalDepthTable tau(test::makeTf(pts));
    const TauPieces& pieces = tau.pieces();
    const PiecewiseLinear g{tau.knots(), tau.values()};
    INFO("table knots " << tau.knots().size() << ", pieces " << pieces.size());
    CellRandom rng(11, 2, 0);
    int claimed = 0, crossed = 0, opaque_end = 0;
    for (int t = 0; t < 20000; ++t) {
      const double centre = 1.2 * rng.uniform() - 0.1, width = std::pow(10.0, -4.0 * rng.uniform());
      const double cap = std::pow(10.0, 3.0 * rng.uniform() - 1.3);  // 0.05 to 50
      double v[4];
      for (double& x : v) x = centre + width * (rng.uniform() - 0.5);
      const TauPieces::Mean m = pieces.tetMean(v, cap);
      if (!(m.error < INFINITY)) continue;
      ++claimed;
      const double lo = *std::min_element(v, v + 4), hi = *std::max_element(v, v + 4);
      if (tau.minOver(lo, hi) < cap && tau.maxOver(lo, hi) > cap) ++crossed;
      if (hi > 0.99999 && pts.back().alpha == 1.0) ++opaque_end;
      const double walk = tetMean(v, g, cap);
      INFO("values " << v[0] << " " << v[1] << " " << v[2] << " " << v[3] << ", cap " << cap);
      CHECK(std::abs(m.value - walk) <=
            m.error + 1.0001 * OpticalDepthTable::kDefaultTolerance * walk + 1e-15);
    }
    CHECK(claimed > 15000);
    CHECK(crossed > 300);
    if (pts.back().alpha == 1.0) CHECK(opaque_end > 10);
    // Inside the sliver without a claim: claimed only where the cap is at most tau there.
    int slivers = 0;
    for (const OpticalDepthTable::Segment& seg : tau.segments()) {
      if (seg.analytic || !(seg.open0 <= seg.open1)) continue;
      const bool rising = seg.alpha1 > seg.alpha0;
      const double lo = rising ? seg.open1 : seg.s0, hi = rising ? seg.s1 : seg.open0;
      if (!(hi > lo)) continue;
      const double tau_lo = OpticalDepthTable::exactTau(seg, rising ? lo : hi);
      ++slivers;
      const double v[4] = {lo, lo + 0.3 * (hi - lo), lo + 0.6 * (hi - lo), hi};
      const TauPieces::Mean below = pieces.tetMean(v, 0.999 * tau_lo);
      CHECK(below.error == 0.0);
      CHECK(below.value ==
            Approx(0.999 * tau_lo).epsilon(1e-6));  // rounding: the range is 1e-9 wide near s = 1
      CHECK(!(pieces.tetMean(v, 0.5 * (tau_lo + OpticalDepthTable::kOpaqueDepth)).error < INFINITY));
    }
    CHECK(slivers == (pts.back().alpha == 1.0 || pts.front().alpha == 1.0 ? 1 : 0));
  }
}

namespace {

// E[min(tau(s), cap)] for the exact tau of the opacity points, over a tetrahedron with vertex values
// `a` (ascending): the level density times min(tau, cap), integrated between the vertex values, the
// points and the cap's crossings (where the integrand is smooth) by adaptive 4-point Gauss rules,
// halving until the halves agree within 1e-15 of the cap.
double cappedMeanReference(const std::vector<TfOpacityPoint>& pts, const double a[4], double cap) {
  std::vector<double> breaks(a, a + 4);
  for (size_t i = 0; i < pts.size(); ++i) {
    breaks.push_back(pts[i].s);
    if (i + 1 < pts.size() && pts[i + 1].alpha != pts[i].alpha) {
      const double t = (-std::expm1(-cap) - pts[i].alpha) / (pts[i + 1].alpha - pts[i].alpha);
      if (t > 0 && t < 1) breaks.push_back(pts[i].s + t * (pts[i + 1].s - pts[i].s));
    }
  }
  std::sort(breaks.begin(), breaks.end());
  auto f = [&](double s) { return std::min(test::exactTau(pts, s), cap) * levelDensity(a, s); };
  auto gauss = [&](double lo, double hi) {
    double sum = 0;
    for (int q = 0; q < 4; ++q) sum += kGauss4.w[q] * f(lo + (hi - lo) * kGauss4.x[q]);
    return (hi - lo) * sum;
  };
  auto adaptive = [&](auto&& self, double lo, double hi, double whole, int depth) -> double {
    const double mid = 0.5 * (lo + hi), left = gauss(lo, mid), right = gauss(mid, hi);
    if (depth >= 40 || std::abs(left + right - whole) <= 1e-15 * cap) return left + right;
    return self(self, lo, mid, left, depth + 1) + self(self, mid, hi, right, depth + 1);
  };
  double sum = 0;
  for (size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double lo = std::max(breaks[i], a[0]), hi = std::min(breaks[i + 1], a[3]);
    if (hi > lo) sum += adaptive(adaptive, lo, hi, gauss(lo, hi), 0);
  }
  return sum;
}

}  // namespace

TEST_CASE("capped tetrahedral means from the pieces are within their claim of the exact tau's") {
  // Against the exact tau (not the table): |pieces - reference| <= the claimed error + rounding, for
  // random tetrahedra 1e-4 to 1 wide across a spike, a ramp to alpha = 1 and a ramp down from it, with
  // caps from 0.05 to 5 (where the cap is crossed, the crossing is where alpha = 1 - e^-cap). A NaN
  // cap is no cap, as for the walk; a range whose polynomial part is empty claims no error.
  CellRandom rng(13, 3, 0);
  int checked = 0;
  for (const auto& pts : std::vector<std::vector<TfOpacityPoint>>{
           {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}},
           {{0.0, 0.0}, {0.3, 0.0}, {1.0, 1.0}},
           {{0.0, 1.0}, {0.6, 0.2}, {1.0, 0.0}}}) {
    const OpticalDepthTable tau(test::makeTf(pts));
    const TauPieces& pieces = tau.pieces();
    for (int t = 0; t < 300; ++t) {
      const double centre = rng.uniform(), width = std::pow(10.0, -4.0 * rng.uniform());
      const double cap = std::pow(10.0, 2.0 * rng.uniform() - 1.3);  // 0.05 to 5
      double a[4];
      for (double& x : a) x = centre + width * (rng.uniform() - 0.5);
      std::sort(a, a + 4);
      const TauPieces::Mean m = pieces.tetMean(a, cap);
      if (!(m.error < INFINITY)) continue;
      ++checked;
      const double reference = cappedMeanReference(pts, a, cap);
      INFO("values " << a[0] << " " << a[1] << " " << a[2] << " " << a[3] << ", cap " << cap << ": "
                     << m.value << " against " << reference << ", claimed error " << m.error);
      CHECK(std::abs(m.value - reference) <= m.error + 1e-10 * reference);
      const TauPieces::Mean uncapped = pieces.tetMean(a), nan_cap = pieces.tetMean(a, NAN);
      CHECK(nan_cap.value == uncapped.value);
      CHECK(nan_cap.error == uncapped.error);
    }
  }
  CHECK(checked > 700);
  // The spike's two pieces wholly above a tiny cap: the cap, exactly.
  const OpticalDepthTable spike(test::makeTf({{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}}));
  const double inside[4] = {0.46, 0.47, 0.52, 0.54};
  const TauPieces::Mean m = spike.pieces().tetMean(inside, 1e-6);
  CHECK(m.error == 0.0);
  CHECK(m.value == Approx(1e-6).epsilon(1e-12));
}

TEST_CASE("counts of random distorted hexahedra across transfer-function points meet the count's tolerance") {
  // Random hexahedra (every node moved by up to a quarter of the edge) with random trilinear fields
  // across a kink, a narrow spike, three steep pieces or a step, in an orthographic view and in
  // perspective (cells a hundredth of their distance, where 1/(A dt) is linear across them within
  // 2.5e-4, and cells up to 0.8 of their distance deep, the weight then taken at each point); the
  // orthographic ones also with the cap at half their largest tau. Most take the line rule, every kind
  // of them; the octants take the rest (they used to accept depth 1 against depth 0: up to 10 times the
  // tolerance off on such cells, 24 of 600 above it). The reference: the midpoint rule at m = 40 and 80
  // with each point's own density, extrapolated, its error taken as the change between the two; the
  // check allows twice the count's tolerance plus that error (deterministic, no false alarms). With
  // kCells = 600 (a one-off run, 40 s) every count was within 0.53 of the tolerance.
  // The same check for N from the cell's summary, whose integrals across the feature come from the line
  // rule (cell_summary.h), where a frame takes N from it (its errors and the expansion within the
  // tolerance): at least 3 in 4 of the orthographic and far cells (near ones need the full count). With
  // kCells = 600: 377 of the 400 orthographic and far counts (the others took the octants, or had a
  // claimed error above the tolerance: the frame's full count), all within the check.
  constexpr int kCells = 48;
  const std::vector<std::vector<TfOpacityPoint>> tfs = {
      {{0.0, 0.0}, {0.5, 0.3}, {1.0, 0.05}},
      {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}},
      {{0.0, 0.02}, {0.3, 0.6}, {0.62, 0.1}, {1.0, 0.9}},
      {{0.0, 0.1}, {0.5, 0.1}, {0.5, 0.6}, {1.0, 0.2}},  // a step
  };
  const View view = test::perspectiveView();
  const ViewDensity perspective(view, 4, 0.1);
  CellRandom rng(21, 3, 0);
  // Per kind (orthographic, far, near, capped): counts checked and those by the line rule; and N from
  // the summary's integrals by the line rule (lineMoments), as a frame takes it.
  int counts[4] = {}, by_lines[4] = {}, by_moments[4] = {};
  for (int t = 0; t < kCells; ++t) {
    // Orthographic; in perspective far (a hundredth of the distance) or near (up to 0.8 of it deep).
    const int kind = t % 3;
    const bool in_perspective = kind > 0;
    const auto& pts = tfs[size_t(t / 3) % tfs.size()];
    const OpticalDepthTable tau(test::makeTf(pts));
    const ExactTau exact{pts};
    const double size = kind == 0 ? 1.0 : kind == 1 ? 0.01 : 0.4;
    const glm::dvec3 at = in_perspective
                              ? glm::dvec3(0.3 + 0.4 * rng.uniform() - 0.5 * size,
                                           0.3 + 0.4 * rng.uniform() - 0.5 * size, 0.5 * rng.uniform())
                              : glm::dvec3(0.0);
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    const glm::dvec3 trend(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    for (size_t i = 0; i < 8; ++i) {
      const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
      const glm::dvec3 jitter(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      x[i] = size * (c + 0.5 * jitter);
      s[i] = std::clamp(0.5 + 1.2 * glm::dot(trend, c - glm::dvec3(0.5)) + 0.3 * (rng.uniform() - 0.5), 0.0,
                        1.0);
    }
    if (!geom::isValid(CellType::Hexahedron, x)) continue;  // drawn by no one (cell_summary.h)
    CountDensity density;
    if (in_perspective) {
      density.view = &perspective;
      density.origin = at;
    } else {
      density.uniform = {500.0, 1e12};
    }
    const CellShape cell{CellType::Hexahedron, x, s, glm::dvec3(0)};
    // The cap's lower bound over the cell (perspective: far above tau, which then never reaches it).
    std::array<glm::dvec3, 8> corners;
    for (size_t i = 0; i < 8; ++i) corners[i] = at + x[i];
    const double cap_lo = in_perspective ? perspective.over(corners).cap_lo : 1e9;
    const CellCount c = adaptiveCount(cell, tau, density, cap_lo);
    // Orthographic cells also with the cap at half the largest tau on their range.
    const double cap =
        0.5 * tau.maxOver(*std::min_element(s.begin(), s.end()), *std::max_element(s.begin(), s.end()));
    CountDensity capped = density;
    capped.uniform.rho_max = cap * capped.uniform.inv_area_dt;
    const CellCount cc = in_perspective ? CellCount{} : adaptiveCount(cell, tau, capped, cap);
    // The reference without and with the cap.
    auto reference = [&](int m) {
      std::array<double, 2> sum = {0, 0};
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          for (int k = 0; k < m; ++k) {
            const glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (k + 0.5) / m);
            const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, p)));
            const glm::dvec3 pos = geom::toPhysical(CellType::Hexahedron, x, p);
            const double tau_p = exact(geom::interpolate(CellType::Hexahedron, s, p));
            const double inv = density.at(pos).inv_area_dt;
            sum[0] += tau_p * inv * j;
            sum[1] += std::min(tau_p, cap) * inv * j;
          }
      for (double& v : sum) v /= double(m) * m * m;
      return sum;
    };
    // The cell's summary (its integrals by the line rule across the feature, cell_summary.h), and N from
    // it by countFromIntegrals, the rule ParticleGenerator::frameFromCheck takes N by: the view's weight
    // about the summary's centre (in perspective its first-order expansion over the summary's ball),
    // accepted where the summary's errors and the expansion's remainder are within the count's tolerance.
    Partition part;
    for (size_t i = 0; i < 8; ++i) {
      part.points.push_back(at + x[i]);
      part.scalars.push_back(float(s[i]));
    }
    part.addCell(CellType::Hexahedron, std::array<uint32_t, 8>{0, 1, 2, 3, 4, 5, 6, 7});
    CellSummary summary;
    summarizeCell(part, 0, tau, summary);
    const glm::dvec3 centre =
        part.points[0] + glm::dvec3(summary.center[0], summary.center[1], summary.center[2]);
    const glm::dvec3 moment(summary.moment[0], summary.moment[1], summary.moment[2]);
    const SummaryCount from_summary = countFromIntegrals(
        in_perspective ? &perspective : nullptr, density.uniform.inv_area_dt, centre, summary.radius,
        summary.integral, summary.integral_error, moment, summary.moment_error);
    const auto r40 = reference(40), r80 = reference(80);
    for (int with_cap = 0; with_cap < (in_perspective ? 1 : 2); ++with_cap) {
      const double ref = (4 * r80[size_t(with_cap)] - r40[size_t(with_cap)]) / 3;
      const double ref_error = std::abs(r80[size_t(with_cap)] - r40[size_t(with_cap)]);
      if (!(ref > 1.0)) continue;  // a cell that misses the opacity
      const CellCount& count = with_cap ? cc : c;
      const int k = with_cap ? 3 : kind;
      ++counts[k];
      by_lines[k] += count.line_rule;
      INFO("cell " << t
                   << (kind == 1   ? " (perspective, far)"
                       : kind == 2 ? " (perspective, near)"
                                   : "")
                   << (with_cap ? " (capped)" : "") << ": count " << count.expected
                   << (count.line_rule ? " (line rule)" : " (octants)") << ", reference " << ref << " +- "
                   << ref_error);
      CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
      if (with_cap || !from_summary.accepted) continue;
      ++by_moments[k];
      INFO("N from the summary's line-rule integrals " << from_summary.n << " +- " << from_summary.error);
      CHECK(std::abs(from_summary.n - ref) <= 2 * countTolerance(ref) + ref_error);
    }
  }
  for (int k = 0; k < 4; ++k) {
    INFO("kind " << k << ": " << by_lines[k] << " of " << counts[k] << " counts by the line rule, "
                 << by_moments[k] << " from the summary");
    CHECK(counts[k] >= kCells / 4);
    CHECK(by_lines[k] * 4 >= counts[k] * 3);
    // Orthographic and far cells: most from the summary (near ones: where the expansion allows).
    if (k < 2) CHECK(by_moments[k] * 4 >= counts[k] * 3);
  }
}

TEST_CASE("N from a summary in perspective takes the view's weight to first order across the cell") {
  // Cells about 1/80 of their distance deep whose optical depth rises steeply with depth, so that the
  // weight's gradient against the summary's first moment D changes N by about 0.4 %, twice the count's
  // tolerance (0.2 %): a frame takes N from the expansion (countFromIntegrals), which must then agree
  // with the midpoint reference at every point's own density (m = 40 and 80, extrapolated, its error
  // taken as their difference) within its claimed error plus the reference's (deterministic), where
  // the weight at the centre alone mostly fails twice the tolerance.
  // One transfer function inside one segment (tau's polynomial, cell_summary.h), one with a kink inside
  // the cells' range (the line rule); the summary's `subdivision` says which it took.
  const std::vector<std::vector<TfOpacityPoint>> tfs = {{{0.0, 0.0}, {1.0, 0.4}},
                                                        {{0.0, 0.0}, {0.5, 0.1}, {1.0, 0.9}}};
  const View view = test::perspectiveView();
  const ViewDensity perspective(view, 4, 0.1);
  CellRandom rng(23, 5, 0);
  int checked = 0, cells = 0, first_order = 0;
  for (int t = 0; t < 12; ++t) {
    const auto& pts = tfs[size_t(t) % tfs.size()];
    const OpticalDepthTable tau(test::makeTf(pts));
    const ExactTau exact{pts};
    const double h = 0.025;
    const glm::dvec3 at(0.3 + 0.4 * rng.uniform(), 0.3 + 0.4 * rng.uniform(), 0.2 * rng.uniform());
    const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    // The field rises towards the eye (+z), with a little of x and y (from near 0: tau grows from near 0
    // across the cell, so D is far off the centre); the nodes jittered.
    Partition part;
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    for (size_t i = 0; i < 8; ++i) {
      const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
      x[i] = h * (c + 0.2 * glm::dvec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5));
      s[i] = (t % 2 == 0 ? 0.06 + 0.65 * c.z : 0.1 + 0.8 * c.z) + 0.05 * (c.x - c.y);
      part.points.push_back(at + x[i]);
      part.scalars.push_back(float(s[i]));
    }
    part.addCell(CellType::Hexahedron, std::array<uint32_t, 8>{0, 1, 2, 3, 4, 5, 6, 7});
    CellSummary summary;
    summarizeCell(part, 0, tau, summary);
    REQUIRE(summary.ok());
    CHECK((t % 2 == 0 ? summary.subdivision == 0 : summary.subdivision >= 2));
    ++cells;
    const glm::dvec3 centre =
        part.points[0] + glm::dvec3(summary.center[0], summary.center[1], summary.center[2]);
    const SummaryCount n = countFromIntegrals(
        &perspective, 0.0, centre, summary.radius, summary.integral, summary.integral_error,
        glm::dvec3(summary.moment[0], summary.moment[1], summary.moment[2]), summary.moment_error);
    // The node values as the summary saw them (float).
    for (size_t i = 0; i < 8; ++i) s[i] = double(part.scalars[i]);
    auto reference = [&](int m) {
      double sum = 0, zeroth = 0;
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          for (int k = 0; k < m; ++k) {
            const glm::dvec3 p((a + 0.5) / m, (b + 0.5) / m, (k + 0.5) / m);
            const double j = std::abs(glm::determinant(geom::jacobian(CellType::Hexahedron, x, p)));
            const glm::dvec3 pos = at + geom::toPhysical(CellType::Hexahedron, x, p);
            const double tau_p = exact(geom::interpolate(CellType::Hexahedron, s, p));
            sum += tau_p * perspective.at(pos).inv_area_dt * j;
            zeroth += tau_p * perspective.at(centre).inv_area_dt * j;  // the weight at the centre only
          }
      const double cube = double(m) * m * m;
      return std::array<double, 2>{sum / cube, zeroth / cube};
    };
    const auto r40 = reference(40), r80 = reference(80);
    const double ref = (4 * r80[0] - r40[0]) / 3, ref_error = std::abs(r80[0] - r40[0]);
    const double zeroth = (4 * r80[1] - r40[1]) / 3;
    INFO("cell " << t << ": N from the summary " << n.n << " +- " << n.error
                 << (n.accepted ? "" : " (not taken)") << ", reference " << ref << " +- " << ref_error
                 << ", the weight at the centre alone " << zeroth);
    if (!n.accepted) continue;
    ++checked;
    CHECK(std::abs(n.n - ref) <= n.error + ref_error);  // the expansion's own bound
    // Where the first-order term matters: the weight at the centre alone would fail the check.
    first_order += std::abs(zeroth - ref) > 2 * countTolerance(ref) + ref_error;
  }
  // Most cells are taken from the summary, and most of those are ones the first-order term decides
  // (with this seed: all 12, and 9 of them).
  CHECK(checked * 2 >= cells);
  CHECK(first_order * 2 >= checked);
}

TEST_CASE(
    "counts of hexahedra reaching full opacity on faces, edges and corners meet the count's tolerance") {
  // Ramps to alpha = 1 (rising, after a kink, falling) over random distorted hexahedra whose nodes are
  // at the opaque end with probability 0.3 or 0.6, else up to 0.15 short of it: tau's log singularity
  // on whole faces, edges or corners. The octants' sub-cubes touching it never settle by a polynomial;
  // the line rule settles those on a face, leaving those on edges and corners, which the octants refine
  // until two depths agree (before: a depth limit of 4 with 4^d sub-cubes on a face, up to 9 times the
  // tolerance high, on 4 of 150 cells; the limit alone, without the faces' lines, left 2 of 150). The
  // reference: the midpoint rule at m = 40 and 80 of the table's tau (what the count integrates), whose
  // error is O(1/m) at a face of the singularity (O(1/m^2) elsewhere), extrapolated so, its error taken
  // as the change; the check as in the tests above. With kCells = 150 every count was within 0.80 of the
  // tolerance.
  // Cell -1: the one a review found (1.3 % high, 6.7 times the tolerance), opaque on two faces.
  constexpr int kCells = 24;
  const std::vector<std::vector<TfOpacityPoint>> tfs = {
      {{0, 0}, {1, 1}}, {{0, 0}, {0.6, 0.2}, {1, 1}}, {{0, 1}, {1, 0}}};
  CellRandom rng(22, 5, 0);
  int octants = 0;
  for (int t = -1; t < kCells; ++t) {
    const auto& pts = tfs[size_t(std::max(t, 0)) % tfs.size()];
    const OpticalDepthTable tau(test::makeTf(pts));
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    if (t < 0) {
      x = {{0.044244415475330659, -0.029774724444850128, -0.043264823667431118},
           {1.0452978417928602, -0.022589964377710117, 0.0053382769960434676},
           {0.95470121885121673, 0.97760907524835816, -0.036012161467767222},
           {0.027838879152585472, 0.98898056860609429, 0.036957896352881284},
           {0.037213995168167112, -0.043893367763522463, 1.0246109207221383},
           {1.0356523786908691, 0.0039273931224692365, 1.0335436077643094},
           {0.97431314417429904, 1.0140185567011566, 0.97683510313454003},
           {-0.0042922476728838753, 0.96248597309746708, 1.0105974253855321}};
      s = {1, 1, 1, 0.98139721155166626, 1, 1, 1, 0.90345960855484009};
    }
    const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    for (size_t i = 0; i < 8 && t >= 0; ++i) {
      const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
      const glm::dvec3 jitter(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      x[i] = c + 0.25 * jitter;
      const double v = rng.uniform() < (t % 2 ? 0.6 : 0.3) ? 1.0 : 1.0 - 0.15 * rng.uniform();
      s[i] = t % 3 == 2 ? 1.0 - v : v;  // the falling ramp is opaque at s = 0
    }
    if (!geom::isValid(CellType::Hexahedron, x)) continue;
    CountDensity density;
    density.uniform = {2000.0, INFINITY};
    const CellCount count =
        adaptiveCount(CellShape{CellType::Hexahedron, x, s, glm::dvec3(0)}, tau, density, INFINITY);
    const auto table = [&](double v) { return tau(v); };
    const double r40 = midpoint(x, s, table, INFINITY, 2000.0, 40),
                 r80 = midpoint(x, s, table, INFINITY, 2000.0, 80);
    const double ref = 2 * r80 - r40, ref_error = std::abs(r80 - r40);
    octants += !count.line_rule;
    INFO("cell " << t << ": count " << count.expected << (count.line_rule ? " (line rule)" : " (octants)")
                 << ", reference " << ref << " +- " << ref_error);
    CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
  }
  CHECK(octants >= kCells / 4);
}

TEST_CASE("the octants' depths agree sub-cube by sub-cube, so that their errors cannot cancel") {
  // Strongly distorted hexahedra (nodes moved by up to 0.4 of the edge) with steep fields clamped to
  // [0, 1], under a narrow spike: its surfaces cross the cell, the line rule gives up and the octants
  // refine the sub-cubes across them. Stopping where the total of two depths agreed let those
  // sub-cubes' errors cancel: on 1 000 such cells 5 of 174 counted by the octants were 2.3 to 5.3
  // times the tolerance off, having stopped at depth 2 (cells 0-3 below are four of them). The
  // reference and the check as in the tests above (the table's tau, which the count integrates).
  // Cells 4 and on: random ones of the same kind.
  constexpr int kRandom = 40;
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}}));
  const std::vector<std::vector<glm::dvec3>> fixed_x = {
      {{0.13764641027768709, -0.29099350473650326, -0.26924289073320468},
       {1.1368391437134331, -0.28495314207305844, 0.023414744051597138},
       {1.0275772695045564, 0.94981020819371365, -0.0625965473079865},
       {0.26667125314054402, 0.72495324916610615, -0.046646482849819738},
       {0.28347545691213732, 0.21879648383405759, 0.66432020531075597},
       {0.65928323274512435, -0.11667671649934777, 0.64354591083695301},
       {0.96066123650240498, 1.184780199690239, 1.1253795703598812},
       {0.20556379197385788, 1.2498768980524355, 0.81952328121740892}},
      {{0.38845374466601035, -0.1360409747556573, 0.36334368049246701},
       {0.86318308418331258, -0.35487158934747032, 0.37233730145862681},
       {0.90438469576144453, 0.89281648940513159, 0.1436826027525476},
       {-0.20935911418254288, 1.208650535470742, 0.31843715293069463},
       {0.29739395730448281, 0.29670170996032441, 0.73419237409564519},
       {0.6674193069099843, 0.062031917642311023, 1.2117415250953405},
       {0.60466685144797583, 1.1322326101948825, 0.76427079793045649},
       {0.13515423272608365, 1.1967117156501188, 1.0318920099249087}},
      {{0.0074184858156761463, -0.25867353589463571, -0.32303552192236462},
       {0.61979544526280628, -0.26532101545504672, -0.022714504000490889},
       {0.92761212274028015, 0.82201497506252186, -0.32874697398939534},
       {0.26455335003755609, 1.0930690299066455, 0.29269942397257415},
       {-0.1103343341915367, 0.29594257042772237, 1.1462065019051315},
       {1.3164290751737195, 0.21203301341813649, 1.1497322519166755},
       {0.94295576206938247, 1.1771500604444125, 0.93408382345997998},
       {-0.16516169066520547, 1.0233683747824578, 1.3059019749660268}},
      {{-0.21985583607087866, -0.16420345234792189, 0.074348993787177256},
       {0.86121342214756769, 0.11081937309940555, 0.30054750225804744},
       {1.2237765377064633, 1.1498326885209058, -0.25231618393749422},
       {0.12868656393661793, 1.3752377284956612, -0.17934895306166601},
       {0.33618810919228781, -0.1512251859971559, 0.93065972469745484},
       {0.83890313030224983, 0.24397811672215619, 0.85722550832697952},
       {1.1000279786662654, 0.82664367738821576, 0.82081859637607113},
       {0.06159110000779533, 1.0460906296903505, 0.96056686648906653}}};
  const std::vector<std::vector<double>> fixed_s = {
      {0.76176107391137793, 0.22835327428568319, 1, 1, 0, 0, 0, 0.99887084755241562},
      {1, 1, 1, 0.20751769595474651, 0.42952318080181834, 0.42420117997694817, 0, 0},
      {0, 1, 0, 0, 0.57353789039218583, 1, 0.97025599477283897, 0},
      {0.14523285808460046, 0.22264154896391314, 0.36919748222284798, 0, 1, 1, 1, 0.0096082559109859078}};
  CellRandom rng(23, 9, 0);
  int octants = 0;
  for (int t = 0; t < int(fixed_x.size()) + kRandom; ++t) {
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    if (t < int(fixed_x.size())) {
      x = fixed_x[size_t(t)];
      s = fixed_s[size_t(t)];
    } else {
      const glm::dvec3 trend(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
      for (size_t i = 0; i < 8; ++i) {
        const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
        const glm::dvec3 jitter(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
        x[i] = c + 0.8 * jitter;
        s[i] = std::clamp(0.5 + 3.0 * glm::dot(trend, c - glm::dvec3(0.5)) + (rng.uniform() - 0.5), 0.0, 1.0);
      }
      if (!geom::isValid(CellType::Hexahedron, x)) continue;
    }
    CountDensity density;
    density.uniform = {500.0, INFINITY};
    const CellCount count =
        adaptiveCount(CellShape{CellType::Hexahedron, x, s, glm::dvec3(0)}, tau, density, INFINITY);
    if (t < int(fixed_x.size())) CHECK_FALSE(count.line_rule);  // what the case is about
    if (count.line_rule) continue;
    ++octants;
    const auto table = [&](double v) { return tau(v); };
    const double r40 = midpoint(x, s, table, INFINITY, 500.0, 40),
                 r80 = midpoint(x, s, table, INFINITY, 500.0, 80);
    const double ref = (4 * r80 - r40) / 3, ref_error = std::abs(r80 - r40);
    INFO("cell " << t << ": count " << count.expected << " at subdivision " << count.subdivision
                 << ", reference " << ref << " +- " << ref_error);
    CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
  }
  CHECK(octants >= int(fixed_x.size()) + kRandom / 10);
}

TEST_CASE("sub-cubes where tau is above the cap count the clamp's rho_max, in perspective and orthographic") {
  // Random distorted hexahedra under a ramp to alpha = 1 with their nodes near the opaque end (s 0.7
  // to 1, tau 1.2 to 40), seen in perspective with the cap (eq. 7) at tau 1.4 to 1.5 over them, and
  // orthographically with the cap at half their largest tau: where tau reaches the cap the density is
  // rho_max, whatever tau does. Sub-cubes above the cap are integrated so (rho_max |det J|); the others as
  // before. The reference: the midpoint rule at m = 40 and 80 of min(tau, cap) / (A dt) |det J| with each
  // point's own density, extrapolated, its error the change; the check as in the tests above. Cells wholly
  // above the cap (every node opaque; a frame's count settles those before the octants, particle_count.h, but
  // here they isolate the sub-cubes' rule): in perspective all 8 octants of the first depth are above it, N
  // within 1e-6 of rho_max's integral (before, the octants' tetrahedra stopped at depth 2, at the tolerance's
  // accuracy); orthographically the line rule with its constant cap, as precise.
  constexpr int kCells = 24;
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {1.0, 1.0}}));
  const View view = test::perspectiveView();
  // cap = L k dt / |d|: about 1.4 at the cells' distance (1.8 to 2 from the eye; k = 1000 / (2 tan 15
  // degrees)).
  const ViewDensity perspective(view, 1, 0.0015);
  CellRandom rng(24, 1, 0);
  int wholly = 0, checked = 0;
  for (int t = 0; t < kCells; ++t) {
    const bool in_perspective = t % 2 == 0;
    const bool opaque = t % 6 < 2;  // every node at the opaque end
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    const glm::dvec3 at(0.3 + 0.3 * rng.uniform(), 0.3 + 0.3 * rng.uniform(), 0.2 * rng.uniform());
    for (size_t i = 0; i < 8; ++i) {
      x[i] = jitteredCorner(i, 0.1, 0.4, rng);
      const double v = 1.0 - 0.3 * rng.uniform();
      s[i] = opaque ? 1.0 : v;
    }
    if (!geom::isValid(CellType::Hexahedron, x)) continue;
    CountDensity density;
    double cap_lo;
    double ortho_cap = 0;
    if (in_perspective) {
      density.view = &perspective;
      density.origin = at;
      std::array<glm::dvec3, 8> corners;
      for (size_t i = 0; i < 8; ++i) corners[i] = at + x[i];
      cap_lo = perspective.over(corners).cap_lo;
    } else {
      ortho_cap = 0.5 * tau.maxOver(*std::min_element(s.begin(), s.end()), 1.0);
      density.uniform = {5e4, 5e4 * ortho_cap};
      cap_lo = ortho_cap;
    }
    const CellCount count =
        adaptiveCount(CellShape{CellType::Hexahedron, x, s, glm::dvec3(0)}, tau, density, cap_lo);
    const double r40 = test::midpointCount(x, s, tau, density, 40),
                 r80 = test::midpointCount(x, s, tau, density, 80);
    const double ref = (4 * r80 - r40) / 3, ref_error = std::abs(r80 - r40);
    INFO("cell " << t << (in_perspective ? " (perspective)" : " (orthographic)")
                 << (opaque ? " (opaque)" : "") << ": count " << count.expected << " at subdivision "
                 << count.subdivision << ", reference " << ref << " +- " << ref_error << ", the cap from "
                 << cap_lo);
    REQUIRE(ref > 1.0);
    CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
    ++checked;
    if (!opaque) continue;
    ++wholly;
    if (in_perspective) CHECK(count.subdivision == 2);
    CHECK(std::abs(count.expected - ref) <= 1e-6 * ref + ref_error);
  }
  CHECK(checked >= kCells * 3 / 4);
  CHECK(wholly >= kCells / 4);
}

TEST_CASE("sub-cubes count the cap's rho_max only where tau is above the cap's largest value over them") {
  // Hexahedra 0.3 across at 1.7 to 2.3 from the eye, so the cap (eq. 7, proportional to 1 / |d|) varies
  // by some 15 % across each, with tau at the nodes inside the middle of the cap's range over the cell
  // (a narrower band than the cap's): the cap surface crosses the cell, and sub-cubes whose tau is above
  // the cap's least value but not its largest must not count rho_max (they are above the cap only in
  // part). Against the midpoint reference, as above.
  constexpr int kCells = 12;
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {1.0, 1.0}}));
  const View view = test::perspectiveView();
  const ViewDensity perspective(view, 1, 0.0015);
  CellRandom rng(25, 1, 0);
  int checked = 0;
  for (int t = 0; t < kCells; ++t) {
    std::vector<glm::dvec3> x(8);
    for (size_t i = 0; i < 8; ++i) x[i] = jitteredCorner(i, 0.3, 0.3, rng);
    if (!geom::isValid(CellType::Hexahedron, x)) continue;
    const glm::dvec3 at(0.3 + 0.1 * rng.uniform(), 0.3 + 0.1 * rng.uniform(), -0.1 + 0.1 * rng.uniform());
    std::array<glm::dvec3, 8> corners;
    for (size_t i = 0; i < 8; ++i) corners[i] = at + x[i];
    const DensityBounds db = perspective.over(corners);
    REQUIRE(db.cap_hi > 1.1 * db.cap_lo);
    std::vector<double> s(8);
    for (double& v : s) {
      const double tau_node = db.cap_lo + (0.3 + 0.4 * rng.uniform()) * (db.cap_hi - db.cap_lo);
      v = -std::expm1(-tau_node);  // the ramp's alpha = s
    }
    CountDensity density;
    density.view = &perspective;
    density.origin = at;
    const CellCount count =
        adaptiveCount(CellShape{CellType::Hexahedron, x, s, glm::dvec3(0)}, tau, density, db.cap_lo);
    const double r40 = test::midpointCount(x, s, tau, density, 40),
                 r80 = test::midpointCount(x, s, tau, density, 80);
    const double ref = (4 * r80 - r40) / 3, ref_error = std::abs(r80 - r40);
    INFO("cell " << t << ": count " << count.expected << " at subdivision " << count.subdivision
                 << ", reference " << ref << " +- " << ref_error << ", the cap " << db.cap_lo << " to "
                 << db.cap_hi);
    REQUIRE(ref > 1.0);
    CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
    ++checked;
  }
  CHECK(checked >= kCells * 3 / 4);
}

TEST_CASE("counts of hexahedra reaching the near plane, where the perspective weights have a kink") {
  // Hexahedra a frame does not split near the eye (depth range within kDepthRatio over their bounding
  // ball) whose depths span 0.7 to 1.25 times the near plane's: in front of it a point is seen as on
  // it, so rho_max and 1/(A dt) have a kink there, which the volume rules (the cell's, and the octants'
  // polynomial and above-the-cap sub-cubes) took as smooth: up to 15 times the count's tolerance off,
  // both for cells wholly above the cap and below it. Under a ramp to alpha 1, the cap (eq. 7) about 1
  // at the near plane. The reference and the check as in the tests above (m = 40 and 80).
  const OpticalDepthTable tau(test::makeTf({{0.0, 0.0}, {1.0, 1.0}}));
  const View view = test::perspectiveView();
  const double near = view.nearDistance(), k = 1.0 / view.pixelLength(1.0);
  const ViewDensity density_of_view(view, 1, near / k);
  CellRandom rng(25, 4, 0);
  const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                              {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  int checked = 0;
  for (int t = 0; t < 40 && checked < 8; ++t) {
    const bool opaque = t % 2 == 0;
    std::vector<glm::dvec3> x(8);
    std::vector<double> s(8);
    for (size_t i = 0; i < 8; ++i) {
      const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
      x[i] = c + 0.3 * glm::dvec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      s[i] = opaque ? 1.0 : 1.0 - 0.5 * rng.uniform();
    }
    if (!geom::isValid(CellType::Hexahedron, x)) continue;
    // Scaled to span depths 0.7 to 1.25 near (the view looks down -z from z = 2: depth = 2 - z).
    double z_lo = INFINITY, z_hi = -INFINITY;
    for (const glm::dvec3& p : x) {
      z_lo = std::min(z_lo, p.z);
      z_hi = std::max(z_hi, p.z);
    }
    const double scale = 0.55 * near / (z_hi - z_lo);
    const glm::dvec3 origin(0.5, 0.5, 2.0 - 0.7 * near - scale * z_hi);
    glm::dvec3 centre(0);
    for (glm::dvec3& p : x) {
      p = scale * (p - glm::dvec3(0.5, 0.5, 0.0));
      centre += p / 8.0;
    }
    double radius = 0;
    for (const glm::dvec3& p : x) radius = std::max(radius, glm::length(p - centre));
    const double depth = view.depthOf(origin + centre);
    if (depth + radius > 2.0 * std::max(depth - radius, near)) continue;  // the frame splits it
    std::array<glm::dvec3, 8> corners;
    for (size_t i = 0; i < 8; ++i) corners[i] = origin + x[i];
    const DensityBounds bounds = density_of_view.over(corners);
    REQUIRE(bounds.depth_lo == near);  // the cell reaches the near plane
    const CellShape shape{CellType::Hexahedron, x, s, origin};
    const CellCount count = countParticles(shape, cellMoments(shape), tau, density_of_view, bounds);
    CountDensity density;
    density.view = &density_of_view;
    density.origin = origin;
    const double r40 = test::midpointCount(x, s, tau, density, 40),
                 r80 = test::midpointCount(x, s, tau, density, 80);
    const double ref = (4 * r80 - r40) / 3, ref_error = std::abs(r80 - r40);
    INFO("cell " << t << (opaque ? " (opaque)" : "") << ": count " << count.expected << ", reference " << ref
                 << " +- " << ref_error);
    CHECK(std::abs(count.expected - ref) <= 2 * countTolerance(ref) + ref_error);
    ++checked;
  }
  CHECK(checked >= 6);
}
