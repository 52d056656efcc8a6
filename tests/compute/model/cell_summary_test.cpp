// The view-independent cell summary (cell_summary.h) and what it stands on: the optical-depth table's
// proven tolerance and O(1) lookup, the polynomial fits of tau and their error bounds, and the
// integrals T and D against brute-force quadrature, for every cell type.
#include "compute/model/cell_summary.h"

#include <cmath>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include "tests/support/catch.h"

#include "compute/model/cell_geometry.h"
#include "compute/model/density.h"
#include "compute/model/tau_polynomial.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

const TransferFunction& rampTf() {
  static const TransferFunction tf = test::makeTf({{0.0, 0.0}, {1.0, 0.6}});
  return tf;
}

// Transfer functions with curvature, several points, a step, a spike and a ramp to full opacity.
std::vector<TransferFunction> someTfs() {
  return {rampTf(),
          test::makeTf({{0.0, 0.05}, {1.0, 0.999}}),
          test::makeTf({{0.0, 0.0}, {1.0, 1.0}}),
          test::makeTf({{0.0, 0.1}, {0.3, 0.5}, {0.6, 0.2}, {1.0, 0.9}}),
          test::makeTf({{0.0, 0.05}, {0.5, 0.05}, {0.5, 0.6}, {1.0, 0.6}}),
          test::makeTf({{0.0, 0.0}, {0.47, 0.0}, {0.5, 0.8}, {0.53, 0.0}, {1.0, 0.0}})};
}

}  // namespace

TEST_CASE("the optical-depth table is within its proven relative tolerance of -ln(1 - alpha)") {
  for (const TransferFunction& tf : someTfs()) {
    const OpticalDepthTable tau(tf);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.1, 1.1);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
      const double s = u(rng);
      const double exact = opticalDepth(tf.alphaAt(s));
      const double table = tau(s);
      if (exact > 0)
        worst = std::max(worst, std::abs(table - exact) / exact);
      else
        CHECK(table == 0);
      // The O(1) lookup agrees with the binary-search evaluation to rounding.
      CHECK(tau.at(s) == Approx(table).epsilon(1e-12).margin(1e-300));
      CHECK(tau.upper(s) ==
            size_t(std::upper_bound(tau.knots().begin(), tau.knots().end(), s) - tau.knots().begin()));
    }
    INFO("worst relative error " << worst << " with " << tau.knots().size() << " knots");
    CHECK(worst <= OpticalDepthTable::kDefaultTolerance);
  }
  // The ramp from 0 to 0.6 takes a few hundred knots (about 25 at the former 1e-3 midpoint check).
  CHECK(OpticalDepthTable(rampTf()).knots().size() < 400);
}

TEST_CASE("lookups are exact at knots, jumps and outside the table") {
  const TransferFunction tf = test::makeTf({{0.2, 0.1}, {0.5, 0.1}, {0.5, 0.7}, {0.9, 0.3}});
  const OpticalDepthTable tau(tf);
  for (const double s : {-1.0, 0.0, 0.2, 0.35, 0.5, std::nextafter(0.5, 0.0), 0.9, 2.0}) {
    INFO("s = " << s);
    CHECK(tau.at(s) == Approx(tau(s)).epsilon(1e-12));
  }
  CHECK(tau(0.5) == Approx(opticalDepth(0.7)));  // right-hand value at the step
  CHECK(tau(std::nextafter(0.5, 0.0)) == Approx(opticalDepth(0.1)).epsilon(1e-5));
  CHECK(tau.maxOver(0.3, 0.6) == Approx(opticalDepth(0.7)));
  CHECK(tau.minOver(0.3, 0.6) == Approx(opticalDepth(0.1)));
  // Pieces: inside one, across a point, across the step, a constant range.
  CHECK(tau.segmentOver(0.25, 0.45) != nullptr);
  CHECK(tau.segmentOver(0.55, 0.85) != nullptr);
  CHECK(tau.segmentOver(0.4, 0.6) == nullptr);
  CHECK(tau.segmentOver(0.8, 1.0) == nullptr);
  CHECK(tau.segmentOver(0.3, 0.3) == nullptr);
  CHECK(tau.segmentOver(1.0, 2.0) != nullptr);  // beyond the last point: constant
}

TEST_CASE("a piece rising to full opacity is analytic below its last sub-pieces, within the tolerance") {
  // tau = -ln(1 - alpha) is infinite where alpha = 1, so the table's bisection stops there at depth 48
  // and its last sub-pieces miss the tolerance, and near it 1 - alpha loses its digits in double
  // precision; the rest of the piece (alpha up to 1 - 1e-9) keeps the tolerance and is analytic, so a
  // cell's range there takes tau's polynomial (cell_summary.cpp) instead of walking the table.
  // Also narrow pieces far from s = 0 (a field in kelvin, a ramp of 1e-6 at s = 1), where the knots'
  // rounding in s moves alpha by many ulps: the knots take alpha at their stored s.
  const std::vector<TransferFunction> tfs = {test::makeTf({{0.0, 0.0}, {1.0, 1.0}}),
                                             test::makeTf({{0.0, 1.0}, {1.0, 0.2}}),
                                             test::makeTf({{0.2, 0.3}, {0.7, 1.0}, {1.0, 0.4}}),
                                             test::makeTf({{300.0, 0.0}, {300.01, 1.0}}),
                                             test::makeTf({{1.0, 0.0}, {1.0 + 1e-6, 1.0}}),
                                             test::makeTf({{1.0, 1.0}, {1.0 + 1e-6, 0.0}})};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int pieces = 0;
  for (const TransferFunction& tf : tfs) {
    const OpticalDepthTable tau(tf);
    for (const OpticalDepthTable::Segment& g : tau.segments()) {
      if (g.analytic) {
        CHECK(g.open0 == g.s0);
        CHECK(g.open1 == g.s1);
        continue;
      }
      ++pieces;
      const bool rising = g.alpha1 == 1.0;
      INFO("piece [" << g.s0 << ", " << g.s1 << "], alpha " << g.alpha0 << " -> " << g.alpha1
                     << ", analytic on [" << g.open0 << ", " << g.open1 << "], bound " << g.relative_error);
      // All but a sliver at the opaque end (alpha above 1 - 1e-9), within the table's tolerance.
      const double width = g.s1 - g.s0, sliver = rising ? g.s1 - g.open1 : g.open0 - g.s0;
      CHECK(g.relative_error <= OpticalDepthTable::kDefaultTolerance);
      CHECK((rising ? g.open0 == g.s0 : g.open1 == g.s1));
      CHECK(sliver > 0);
      CHECK(sliver <=
            1.001e-9 * width / std::abs(g.alpha1 - g.alpha0) + 4 * (std::nextafter(g.s1, INFINITY) - g.s1));
      // The bound holds on the analytic part: at random points, and approaching its opaque end.
      const double end = rising ? g.open1 : g.open0;
      double worst = 0;
      for (int i = 0; i < 20000; ++i) {
        const double s = i < 2000 ? end + (rising ? -1 : 1) * width * std::ldexp(u(rng), -(i % 46))
                                  : g.open0 + (g.open1 - g.open0) * u(rng);
        if (!(s >= g.open0 && s <= g.open1)) continue;
        const double exact = OpticalDepthTable::exactTau(g, s);
        REQUIRE(std::isfinite(exact));
        if (exact > 0) worst = std::max(worst, std::abs(tau(s) - exact) / exact);
      }
      INFO("worst relative error " << worst);
      CHECK(worst <= g.relative_error);
      // Ranges inside the analytic part are a piece's; ranges reaching alpha = 1 are not.
      const double a = g.s0 + 0.25 * width, b = g.s0 + 0.75 * width;
      CHECK(tau.segmentOver(a, b) == &g);
      CHECK(tau.segmentOver(g.open0, g.open1) == &g);
      CHECK(tau.segmentOver(rising ? a : g.s0, rising ? g.s1 : b) == nullptr);
    }
  }
  CHECK(pieces == 7);
}

TEST_CASE("polynomial fits of tau stay within their proven error bound") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int tight = 0, fits = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double a0 = 0.95 * u(rng), a1 = 0.95 * u(rng);
    const TransferFunction tf = test::makeTf({{0.0, a0}, {1.0, a1}});
    const OpticalDepthTable tau(tf);
    double lo = u(rng), hi = u(rng);
    if (lo > hi) std::swap(lo, hi);
    if (!(hi > lo)) continue;
    const auto* piece = tau.segmentOver(lo, hi);
    REQUIRE(piece != nullptr);
    for (int degree : {0, 1, 2, 3, 4}) {
      const TauPolynomial p = fitTau(*piece, lo, hi, degree);
      double worst = 0;
      for (int i = 0; i <= 1000; ++i) {
        const double s = lo + (hi - lo) * i / 1000.0;
        worst = std::max(worst, std::abs(OpticalDepthTable::exactTau(*piece, s) - p(s)));
      }
      INFO("alpha " << a0 << " -> " << a1 << " on [" << lo << ", " << hi << "], degree " << degree);
      CHECK(worst <= p.cheb_error);
      ++fits;
      tight += p.cheb_error < 30 * worst + 1e-12;
    }
  }
  // The bound is useful, not only true: within 30x of the observed error in most fits.
  CHECK(tight > fits * 3 / 4);
}

namespace {

// T and D of the table's tau by the midpoint rule on m^3 parametric sub-cubes (tetrahedra and
// wedges folded from the cube: the fold is measure preserving), Richardson-extrapolated from m and 2m.
struct Reference {
  double t;
  glm::dvec3 d;
};
Reference bruteForce(const GatheredCell& cell, const OpticalDepthTable& tau, const glm::dvec3& c, int m) {
  auto at = [&](int mm) {
    Reference r{0, glm::dvec3(0)};
    const auto nodes = cell.nodes();
    const auto values = cell.scalars();
    for (int a = 0; a < mm; ++a)
      for (int b = 0; b < mm; ++b)
        for (int k = 0; k < mm; ++k) {
          glm::dvec3 p((a + 0.5) / mm, (b + 0.5) / mm, (k + 0.5) / mm);
          double w = 1.0 / (double(mm) * mm * mm);
          if (cell.type == CellType::Tetra) {
            // The cube onto the tetrahedron: sort the coordinates (6 simplices, each of volume 1/6).
            double q[3] = {p.x, p.y, p.z};
            std::sort(q, q + 3);
            p = {q[0], q[1] - q[0], q[2] - q[1]};
            w /= 6.0;
          } else if (cell.type == CellType::Wedge) {
            if (p.x + p.y > 1) p = {1 - p.x, 1 - p.y, p.z};
            w *= 0.5;
          }
          const double j = std::abs(glm::determinant(geom::jacobian(cell.type, nodes, p)));
          const double t = tau(geom::interpolate(cell.type, values, p)) * j * w;
          r.t += t;
          r.d += t * (geom::toPhysical(cell.type, nodes, p) - c);
        }
    return r;
  };
  const Reference r1 = at(m), r2 = at(2 * m);
  return {(4 * r2.t - r1.t) / 3, (4.0 * r2.d - r1.d) / 3.0};
}

}  // namespace

TEST_CASE("the summary's integrals of tau match brute-force quadrature within their error bounds") {
  // Distorted cells of every type with random node values; the transfer functions above. The
  // reference's own error (midpoint rule, m = 48 and 96 extrapolated) is below 1e-4 of T, except for
  // the step and the spike, whose kinks converge as 1/m: those cells get a reference tolerance of 2 %.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> jitter(-0.12, 0.12), value(0.0, 1.0);
  const std::vector<std::pair<CellType, std::vector<glm::dvec3>>> shapes = {
      {CellType::Tetra, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
      {CellType::Hexahedron,
       {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}},
      {CellType::Wedge, {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}}},
      {CellType::Pyramid, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}}}};
  const auto tfs = someTfs();
  int checked = 0, analytic = 0;
  for (const auto& [type, base] : shapes)
    for (int trial = 0; trial < 5; ++trial) {
      Partition part;
      for (const auto& x : base)
        part.points.push_back(x + glm::dvec3(jitter(rng), jitter(rng), jitter(rng)) + glm::dvec3(3, -2, 5));
      const double lo = 0.8 * value(rng), width = trial == 0 ? 0.02 : 0.2 * value(rng) + 0.02 * trial;
      for (size_t i = 0; i < base.size(); ++i)
        part.scalars.push_back(float(std::min(1.0, lo + width * value(rng))));
      std::vector<uint32_t> ids(base.size());
      for (size_t i = 0; i < ids.size(); ++i) ids[i] = uint32_t(i);
      part.addCell(type, ids);
      GatheredCell cell;
      cell.gather(part, 0);
      REQUIRE(geom::isValid(type, cell.nodes()));
      for (size_t f = 0; f < tfs.size(); ++f) {
        const OpticalDepthTable tau(tfs[f]);
        CellSummary sum;
        summarizeCell(part, 0, tau, sum);
        if (sum.status == CellSummary::Status::Empty) continue;
        REQUIRE(sum.ok());
        const glm::dvec3 c(sum.center[0], sum.center[1], sum.center[2]);
        const Reference ref = bruteForce(cell, tau, c, 48);
        const bool smooth = tau.segmentOver(cell.lo, cell.hi) != nullptr;
        analytic += smooth;
        // Non-analytic ranges are counted by refined subdivision, whose convergence test is not a proof:
        // as in particle_count_test, within 2.5 % there. A cell grazing the spike (1e-4 of its volume
        // inside) converges slowly in both the reference and the refinement (the reference moved by
        // 30 % from m = 48 to m = 192, the refinement was within 5 % of the latter): plus 3e-5 of the
        // cell's largest possible T (tau_max times its volume; measured 1.7e-6 there).
        const double t_max = double(sum.tau_max) * geom::volume(type, cell.nodes());
        const double ref_tol = smooth ? 1e-4 * ref.t : 0.025 * ref.t + 3e-5 * t_max;
        INFO(cellTypeName(type) << " trial " << trial << " tf " << f << ": T " << sum.integral << " +- "
                                << sum.integral_error << ", reference " << ref.t);
        CHECK(std::abs(sum.integral - ref.t) <= sum.integral_error + ref_tol);

        const glm::dvec3 d(sum.moment[0], sum.moment[1], sum.moment[2]);
        INFO("D error " << glm::length(d - ref.d) << " bound " << sum.moment_error);
        CHECK(glm::length(d - ref.d) <= sum.moment_error + ref_tol * sum.radius);
        // Where the fit applies, its error is a small fraction of T: the view-dependent count can use
        // it without subdivision.
        if (smooth) CHECK(sum.integral_error <= 1e-3 * sum.integral);
        // The sphere holds the cell.
        for (const auto& x : cell.nodes()) CHECK(glm::length(x - c) <= sum.radius);
        // Before its integrals (and where they make no claim) the summary's T is the one-point estimate,
        // tau at the mean node value times the volume (hexahedra: det J at the centre), marked by an
        // infinite error; it is only a statistic, but close to T where tau is smooth over the range.
        CellSummary shape;
        summarizeShape(cell, tau, shape);
        CHECK(!shape.integrals);
        CHECK(std::isinf(shape.integral_error));
        if (!std::isfinite(sum.integral_error)) CHECK(sum.integral == shape.integral);
        if (smooth) {
          INFO("one-point estimate " << shape.integral);
          CHECK(std::abs(shape.integral - ref.t) <= 0.25 * ref.t);
        }
        ++checked;
      }
    }
  CHECK(checked > 60);
  CHECK(analytic > 30);
}

TEST_CASE("a hexahedron's shape leaves det J's validity test to validateShape, which the integrals run") {
  const OpticalDepthTable tau(rampTf());
  // A unit cube sheared along x (det J = 1; Hadamard's bound |e_w| = sqrt(1 + 1/16)), the same inverted
  // (top and bottom faces swapped) and flat (the top face on the bottom one).
  const std::vector<glm::dvec3> cube = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                        {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  auto make = [](const std::vector<glm::dvec3>& x) {
    Partition part;
    for (const auto& p : x) part.points.push_back(p + glm::dvec3(0.25 * p.z, 0, 0) + glm::dvec3(5, 1, -2));
    for (size_t i = 0; i < x.size(); ++i) part.scalars.push_back(float(0.2 + 0.05 * double(i)));
    const std::vector<uint32_t> ids = {0, 1, 2, 3, 4, 5, 6, 7};
    part.addCell(CellType::Hexahedron, ids);
    return part;
  };
  std::vector<glm::dvec3> inverted = cube, flat = cube;
  for (size_t i = 0; i < 4; ++i) std::swap(inverted[i], inverted[i + 4]);
  for (size_t i = 4; i < 8; ++i) flat[i].z = 0;

  const Partition good = make(cube);
  GatheredCell cell;
  cell.gather(good, 0);
  CellSummary shape;
  summarizeShape(cell, tau, shape);
  CHECK(shape.ok());
  CHECK_FALSE(shape.validated);
  CHECK(double(shape.jacobian) >= std::sqrt(1 + 0.25 * 0.25));
  validateShape(cell, shape);
  CHECK(shape.ok());
  CHECK(shape.validated);
  const geom::JacobianBounds b = geom::jacobianBounds(CellType::Hexahedron, cell.nodes());
  CHECK(double(shape.jacobian) >= b.hi);
  CHECK(double(shape.jacobian) <= b.hi * (1 + 1e-6));  // the Bernstein bound, rounded up to a float
  CellSummary complete;
  summarizeCell(good, 0, tau, complete);
  CHECK(complete.validated);
  CHECK(complete.jacobian == shape.jacobian);

  // The inverted cell passes the shape pass (if its bound of N settles it, it draws nothing either
  // way) and fails validation, which the integrals run first.
  const Partition bad = make(inverted);
  cell.gather(bad, 0);
  CellSummary s;
  summarizeShape(cell, tau, s);
  CHECK(s.ok());
  summarizeIntegrals(cell, tau, s);
  CHECK(s.status == CellSummary::Status::Invalid);
  CHECK_FALSE(s.integrals);
  summarizeCell(bad, 0, tau, s);
  CHECK(s.status == CellSummary::Status::Invalid);
  // A flat cell has a zero bound: invalid at once.
  cell.gather(make(flat), 0);
  summarizeShape(cell, tau, s);
  CHECK(s.status == CellSummary::Status::Invalid);
}
