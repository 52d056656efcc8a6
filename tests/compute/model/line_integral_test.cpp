// The count's integral along one line of a trilinear cell (compute/model/line_integral.h).
#include "compute/model/line_integral.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/catch.h"

#include "common/base/counter_rng.h"
#include "compute/model/gauss_rules.h"
#include "compute/model/tau_pieces.h"
#include "tests/support/test_tf.h"

using namespace tessera;

namespace {

// The integral over u in [0, h] of f(s0 + u s1) P(u) by 4-point Gauss rules on 64 equal parts of each
// interval between the parameters where s crosses one of `breaks`: exact to rounding where f is a
// polynomial of degree <= 4 between the breaks, and within ~1e-13 for an analytic f.
template <class F, class W>
double reference(F&& f, const std::vector<double>& breaks, double s0, double s1, double h, W&& weight) {
  std::vector<double> us = {0.0, h};
  for (double b : breaks) {
    const double u = s1 != 0 ? (b - s0) / s1 : -1.0;
    if (u > 0 && u < h) us.push_back(u);
  }
  std::sort(us.begin(), us.end());
  double sum = 0;
  for (size_t i = 0; i + 1 < us.size(); ++i)
    for (int part = 0; part < 64; ++part) {
      const double a = us[i] + (us[i + 1] - us[i]) * part / 64.0, d = (us[i + 1] - us[i]) / 64.0;
      for (int q = 0; q < 4; ++q) {
        const double u = a + d * kGauss4.x[q];
        sum += d * kGauss4.w[q] * f(s0 + u * s1) * weight(u);
      }
    }
  return sum;
}

}  // namespace

TEST_CASE("line integrals of tau are exact for the table and within the pieces' bound of the exact tau") {
  // Random lines (forwards, backwards, constant) with positive cubic weights (det J times a linear
  // 1/(A dt)) across a kink, a step, a curved flank with many knots and a spike 1e-9 wide. Three
  // deterministic checks, no false alarms: against the exact tau within the larger of the table's
  // tolerance and the pieces' accepted error (2e-4, the value's bound when the pieces are used), and,
  // where the line crosses few knots (the table is walked), against the table itself to rounding; with
  // a cap, against the table's min(tau, cap) to rounding.
  const std::vector<std::vector<TfOpacityPoint>> tfs = {
      {{0.0, 0.0}, {0.5, 0.3}, {1.0, 0.05}},
      {{0.0, 0.1}, {0.4, 0.1}, {0.4, 0.7}, {0.7, 0.7}, {0.7, 0.2}, {1.0, 0.2}},
      {{0.0, 0.0}, {0.3, 0.9}, {1.0, 0.1}},
      {{0.0, 0.0}, {0.5 - 5e-10, 0.0}, {0.5, 0.8}, {0.5 + 5e-10, 0.0}, {1.0, 0.0}},
  };
  CellRandom rng(11, 2, 0);
  int walked = 0, by_pieces = 0, capped = 0;
  for (const auto& pts : tfs) {
    const OpticalDepthTable tau(test::makeTf(pts));
    std::vector<double> points;
    for (const TfOpacityPoint& p : pts) points.push_back(p.s);
    const std::vector<double> knots(tau.knots().begin(), tau.knots().end());
    for (int t = 0; t < 400; ++t) {
      const double h = 0.1 + 0.9 * rng.uniform();
      double s0 = 1.4 * rng.uniform() - 0.2, s1 = 4.0 * rng.uniform() - 2.0;
      if (t % 10 == 0) s1 = 0;
      if (t % 10 == 1) s1 = (0.5 - s0) / (0.5 * h);  // s = 0.5 at mid-line: the kink, the spike
      const double g0 = 0.5 + 1.5 * rng.uniform(), g1 = 0.6 * rng.uniform() - 0.3,
                   g2 = 0.4 * rng.uniform() - 0.2;
      const double e0 = 0.5 + 1.5 * rng.uniform(), e1 = 0.4 * rng.uniform() - 0.2;
      const std::array<double, 4> p = {g0 * e0, g1 * e0 + g0 * e1, g2 * e0 + g1 * e1, g2 * e1};
      const double value = lineIntegral(tau, s0, s1, h, CubicWeight{p});
      const double exact =
          reference([&](double s) { return test::exactTau(pts, s); }, points, s0, s1, h, CubicWeight{p});
      INFO("tf " << pts.size() << " points, s0 " << s0 << ", s1 " << s1 << ", h " << h);
      CHECK(std::abs(value - exact) <= 2e-4 * exact + 1e-15);
      const double lo = std::min(s0, s0 + s1 * h), hi = std::max(s0, s0 + s1 * h);
      if (tau.upper(hi) - tau.upper(lo) <= kWalkKnots) {
        ++walked;
        const double table = reference([&](double s) { return tau(s); }, knots, s0, s1, h, CubicWeight{p});
        CHECK(std::abs(value - table) <= 1e-12 * table + 1e-15);
      } else {
        ++by_pieces;
      }
      // A cap above tau changes nothing; a weight that is no polynomial (like the view's z^-3 along
      // a line whose depth changes by half: the 4-point rule's remainder about 4e-6 of it).
      CHECK(lineIntegral(tau, s0, s1, h, CubicWeight{p}, 2.0 * tau.maxOver(lo, hi) + 1.0) == value);
      auto smooth = [&](double u) { return CubicWeight{p}(u) / std::pow(1.0 + 0.5 * u, 3); };
      const double smooth_exact =
          reference([&](double s) { return test::exactTau(pts, s); }, points, s0, s1, h, smooth);
      CHECK(std::abs(lineIntegral(tau, s0, s1, h, smooth) - smooth_exact) <= 2.1e-4 * smooth_exact + 1e-15);
      // Capped at half the largest tau on the line: the table's min(tau, cap), exact to rounding
      // (the reference cut at the knots and where the table crosses the cap).
      const double cap = 0.5 * tau.maxOver(lo, hi);
      if (cap > 0) {
        ++capped;
        std::vector<double> breaks = knots;
        const auto vs = tau.values();
        for (size_t k = 0; k + 1 < knots.size(); ++k)
          if ((vs[k] - cap) * (vs[k + 1] - cap) < 0)
            breaks.push_back(knots[k] + (cap - vs[k]) / (vs[k + 1] - vs[k]) * (knots[k + 1] - knots[k]));
        const double table =
            reference([&](double s) { return std::min(tau(s), cap); }, breaks, s0, s1, h, CubicWeight{p});
        CHECK(std::abs(lineIntegral(tau, s0, s1, h, CubicWeight{p}, cap) - table) <= 1e-12 * table + 1e-15);
      }
    }
  }
  // Every path is exercised.
  CHECK(walked > 200);
  CHECK(by_pieces > 200);
  CHECK(capped > 1000);
}

TEST_CASE("a line through a spike 1e-9 wide integrates it with full relative precision") {
  // The spike holds the whole integral: a sum of antiderivative differences would cancel to ~1e-8
  // relative error there. Against the exact tau with the line's weight 1 (the integral is that of tau
  // over s, divided by the slope).
  const double w = 1e-9;
  const std::vector<TfOpacityPoint> pts = {
      {0.0, 0.0}, {0.5 - 0.5 * w, 0.0}, {0.5, 0.6}, {0.5 + 0.5 * w, 0.0}, {1.0, 0.0}};
  const OpticalDepthTable tau(test::makeTf(pts));
  for (const double s1 : {1.0, -1.0, 3.7}) {
    const double s0 = s1 > 0 ? 0.5 - 0.3 * s1 : 0.5 + 0.3 * std::abs(s1);
    const double value = lineIntegral(tau, s0, s1, 0.6, CubicWeight{{1.0, 0.0, 0.0, 0.0}});
    // On each flank of width w / 2: (w / 2) times the integral of -ln(1 - a t) for t from 0 to 1,
    // 1 + (1 - a) ln(1 - a) / a; over |s1|.
    const double a = 0.6;
    const double per_flank = (0.5 * w) * ((1 - a) * std::log1p(-a) / a + 1.0);
    const double exact = 2 * per_flank / std::abs(s1);
    INFO("s1 " << s1 << ": " << value << " against " << exact);
    CHECK(std::abs(value - exact) <= 2e-4 * exact);
  }
}

TEST_CASE("a line reaching where alpha = 1 integrates the exact tau there in closed form") {
  // Pieces reaching full opacity (rising, falling, narrow and far from 0, after a kink), lines that end
  // on the opaque end, near it or cross most of the piece, with positive cubic weights, and a weight of
  // four values (the summary's moments: det J and det J (x - c)). The reference integrates
  // -ln(1 - alpha) = -ln(k d), d the distance to the opaque end, by 4-point Gauss rules on 16 parts of
  // each of 60 geometric intervals towards the end (d from d_far 2^-m to d_far 2^-(m+1)); the rest,
  // below d_far 2^-60, holds less than 1e-16 of the integral. Lines within a quarter of their far end's
  // distance take the closed form: against this reference to 1e-11 (deterministic; rounding of the
  // log's terms); the others tau's pieces on the ramp's analytic part (within 1e-5 of the exact tau)
  // or, reaching the sliver at the opaque end, the table: within the table's tolerance of it.
  struct Ramp {
    std::vector<TfOpacityPoint> pts;
    double sa, aa, sb;  // the piece from (sa, aa) to (sb, 1) or, with sb < sa, from (sb, 1) to (sa, aa)
  };
  const std::vector<Ramp> ramps = {{{{0.0, 0.0}, {1.0, 1.0}}, 0.0, 0.0, 1.0},
                                   {{{0.0, 1.0}, {1.0, 0.3}}, 1.0, 0.3, 0.0},
                                   {{{300.0, 0.0}, {300.01, 1.0}}, 300.0, 0.0, 300.01},
                                   {{{0.0, 0.0}, {0.6, 0.2}, {1.0, 1.0}}, 0.6, 0.2, 1.0}};
  CellRandom rng(12, 4, 0);
  int closed = 0, walked = 0;
  double worst_smooth = 0;
  for (const Ramp& r : ramps) {
    const OpticalDepthTable tau(test::makeTf(r.pts));
    const double width = std::abs(r.sb - r.sa), k = (1.0 - r.aa) / width;
    const OpticalDepthTable::Segment* piece = tau.pieceOver(std::min(r.sa, r.sb), std::max(r.sa, r.sb));
    REQUIRE(piece);
    REQUIRE(!piece->analytic);
    for (int t = 0; t < 300; ++t) {
      // d at the line's two ends: the near one on the opaque end (the line starts there), near it, or
      // anywhere.
      const double d_far = width * (0.02 + 0.98 * rng.uniform());
      const int kind = t % 3;
      const double d_near = kind == 0   ? 0.0
                            : kind == 1 ? d_far * 1e-6 * (0.5 + 0.5 * rng.uniform())
                                        : d_far * rng.uniform();
      const bool towards = kind != 0 && t % 2 == 0;  // u runs towards the opaque end
      const double h = 0.2 + 0.8 * rng.uniform();
      const double sign = r.sb > r.sa ? 1.0 : -1.0;  // s grows towards the end
      const double d0 = towards ? d_far : d_near, d1 = towards ? d_near : d_far;
      const double s0 = r.sb - sign * d0, s1 = -sign * (d1 - d0) / h;
      const double g0 = 0.5 + 1.5 * rng.uniform(), g1 = 0.6 * rng.uniform() - 0.3,
                   g2 = 0.4 * rng.uniform() - 0.2;
      const double e0 = 0.5 + 1.5 * rng.uniform(), e1 = 0.4 * rng.uniform() - 0.2;
      const CubicWeight w{{g0 * e0, g1 * e0 + g0 * e1, g2 * e0 + g1 * e1, g2 * e1}};
      // The reference, on the line as given: d = (s_b - s0) - s1 u (rising; falling the negatives).
      const double e_0 = sign * (r.sb - s0), e_d = -sign * s1, e_h = e_0 + e_d * h;
      const double far = std::max(e_0, e_h), near = std::max(std::min(e_0, e_h), 0.0);
      // A weight that is no polynomial, like the view's z^-3 along a part of a line whose depth changes
      // by a quarter: the closed form takes its interpolating cubic, within the pieces' bound
      // kPiecesRelative (which lineIntegral claims for such weights; measured: 1.1e-4 at most).
      const auto smooth = [&](double u) { return w(u) / std::pow(1.0 + 0.25 * u / h, 3); };
      double exact = 0, smooth_exact = 0;
      for (int m = 0; m < 60; ++m) {
        const double hi = far * std::ldexp(1.0, -m), lo = std::max(far * std::ldexp(1.0, -m - 1), near);
        if (!(hi > lo)) break;
        const double ua = (hi - e_0) / e_d, ub = (lo - e_0) / e_d, step = (ub - ua) / 16;
        for (int part = 0; part < 16; ++part)
          for (int q = 0; q < 4; ++q) {
            const double u = ua + step * (part + kGauss4.x[q]);
            const double tau_u = -std::log(k * (e_0 + e_d * u));
            exact += std::abs(step) * kGauss4.w[q] * tau_u * w(u);
            smooth_exact += std::abs(step) * kGauss4.w[q] * tau_u * smooth(u);
          }
      }
      const double value = lineIntegral(tau, s0, s1, h, w);
      INFO("ramp " << r.sa << " to " << r.sb << ": s " << s0 << " + " << s1 << " u, h " << h << ": " << value
                   << " against " << exact);
      if (d_near <= 0.25 * d_far) {
        ++closed;
        CHECK(std::abs(value - exact) <= 1e-13 * exact);
        const double smooth_value = lineIntegral(tau, s0, s1, h, smooth);
        worst_smooth = std::max(worst_smooth, std::abs(smooth_value - smooth_exact) / smooth_exact);
        CHECK(std::abs(smooth_value - smooth_exact) <= kPiecesRelative * smooth_exact);
      } else {
        ++walked;
        CHECK(std::abs(value - exact) <= piece->relative_error * exact + 1e-15);
      }
      // Four weights at once, as the summary's moments: a quadratic det J, and det J times a linear
      // function (cubics, positive first). Each against the same line with its own CubicWeight.
      struct Moments {
        std::array<double, 3> det;  // quadratic
        double a, b;
        glm::dvec4 operator()(double u) const {
          const double j = det[0] + u * (det[1] + u * det[2]);
          return glm::dvec4(j, j * (a + b * u), j * a, j * b * u);
        }
        std::array<glm::dvec4, 4> coefficients() const {
          const auto& p = det;
          return {glm::dvec4(p[0], p[0] * a, p[0] * a, 0.0),
                  glm::dvec4(p[1], p[1] * a + p[0] * b, p[1] * a, p[0] * b),
                  glm::dvec4(p[2], p[2] * a + p[1] * b, p[2] * a, p[1] * b),
                  glm::dvec4(0.0, p[2] * b, 0.0, p[2] * b)};
        }
      };
      static_assert(PolynomialWeight<Moments>);
      const Moments mw{{g0 * e0, g1 * e0 + g0 * e1, g2 * e0}, 0.3, -0.7};
      const glm::dvec4 four = lineIntegral(tau, s0, s1, h, mw);
      const double det_only =
          lineIntegral(tau, s0, s1, h, CubicWeight{{mw.det[0], mw.det[1], mw.det[2], 0.0}});
      const double det_u = lineIntegral(tau, s0, s1, h, CubicWeight{{0.0, mw.det[0], mw.det[1], mw.det[2]}});
      CHECK(std::abs(four.x - det_only) <= 1e-13 * det_only);
      CHECK(std::abs(four.z - 0.3 * det_only) <= 1e-13 * det_only);
      CHECK(std::abs(four.w - -0.7 * det_u) <= 1e-13 * std::abs(det_u) + 1e-15);
      CHECK(std::abs(four.y - four.z - four.w) <= 1e-13 * det_only + 1e-15);  // linear in the weight
    }
  }
  INFO("the largest relative error with the weight that is no polynomial: " << worst_smooth);  // 1.1e-4
  CHECK(closed > 600);
  CHECK(walked > 150);
}
