#include "compute/model/tet_integral.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/glm.hpp>

namespace tessera {

namespace {

double tetVolume6(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  return std::abs(glm::dot(b - a, glm::cross(c - a, d - a)));
}

}  // namespace

ClipMoments clipMoments(const double a[4], double t) {
  const double mean = 0.25 * (a[0] + a[1] + a[2] + a[3]);
  int above = 0;
  for (int i = 0; i < 4; ++i) above += a[i] > t;
  ClipMoments m;
  switch (above) {
    case 0:
      return m;
    case 4:
      return {1.0, mean - t};
    case 1: {
      // The tetrahedron at vertex 3, cut at fractions f_j of the edges towards the others.
      const double d = a[3] - t;
      const double f = (d / (a[3] - a[0])) * (d / (a[3] - a[1])) * (d / (a[3] - a[2]));
      return {f, f * d * 0.25};
    }
    case 3: {
      // Mirror image: the part below is the tetrahedron at vertex 0.
      const double d = t - a[0];
      const double q = (d / (a[1] - a[0])) * (d / (a[2] - a[0])) * (d / (a[3] - a[0]));
      return {1.0 - q, mean - t + q * d * 0.25};
    }
    default: {
      // Two above (vertices 2, 3): the part above is a prism with triangles (V2, P02, P12) and
      // (V3, P03, P13) in the reference tetrahedron V0 = 0, V1 = e_x, V2 = e_y, V3 = e_z (volume 1/6).
      const glm::dvec3 V[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      auto cut = [&](int i, int j) { return V[i] + (V[j] - V[i]) * ((t - a[i]) / (a[j] - a[i])); };
      const glm::dvec3 A0 = V[2], A1 = cut(0, 2), A2 = cut(1, 2);
      const glm::dvec3 B0 = V[3], B1 = cut(0, 3), B2 = cut(1, 3);
      // Values of (s - t) at the prism's vertices: a2 - t, 0, 0 and a3 - t, 0, 0.
      const double vA = a[2] - t, vB = a[3] - t;
      const double w1 = tetVolume6(A0, A1, A2, B0), w2 = tetVolume6(A1, A2, B0, B1),
                   w3 = tetVolume6(A2, B0, B1, B2);
      // Fractions of the reference volume (6 * volume / 1) and the linear integrals (volume * vertex mean).
      const double frac = w1 + w2 + w3;
      const double excess = w1 * (vA + vB) * 0.25 + w2 * vB * 0.25 + w3 * vB * 0.25;
      return {frac, excess};
    }
  }
}

double evaluateCapped(const PiecewiseLinear& g, double s, double cap) {
  const auto& xs = g.s;
  const size_t k = size_t(std::upper_bound(xs.begin(), xs.end(), s) - xs.begin());
  double v;
  if (k == 0)
    v = g.g.front();
  else if (k == xs.size())
    v = g.g.back();
  else
    v = g.g[k - 1] + (s - xs[k - 1]) / (xs[k] - xs[k - 1]) * (g.g[k] - g.g[k - 1]);
  return std::min(v, cap);
}

double levelDensity(const double a[4], double t) {
  if (!(t > a[0] && t < a[3])) return 0.0;
  if (t < a[1]) {  // one vertex below: the slice is a triangle near vertex 0
    const double d = t - a[0];
    return 3.0 * (d / (a[1] - a[0])) * (d / (a[2] - a[0])) / (a[3] - a[0]);
  }
  if (t > a[2]) {  // one vertex above
    const double d = a[3] - t;
    return 3.0 * (d / (a[3] - a[2])) * (d / (a[3] - a[1])) / (a[3] - a[0]);
  }
  // Two below, two above: the derivative of the volume below, written as a sum of non-negative
  // products (the textbook difference of two B-spline terms cancels when a0 ~ a1 or a2 ~ a3).
  const double p1 = t - a[1], q21 = a[2] - a[1], q31 = a[3] - a[1], q20 = a[2] - a[0], q30 = a[3] - a[0];
  const double delta = a[1] - a[0];
  if (!(q21 > 0)) return 3.0 * delta / (q20 * q30);  // a1 = a2 = t: the value where both sides meet
  const double num =
      p1 * (q21 * (a[3] - t) + q31 * (a[2] - t)) + delta * (q21 * (a[3] - t) + p1 * (a[2] - t));
  return 3.0 * num / (q20 * q30 * q21 * q31);
}

LevelQuadratics levelQuadratics(const double a[4]) {
  LevelQuadratics q;
  const double q30 = a[3] - a[0];
  if (!(q30 > 0)) return q;
  if (a[1] > a[0]) q.c[0][2] = 3.0 / ((a[1] - a[0]) * (a[2] - a[0]) * q30);  // 3 d^2 / (...)
  if (a[3] > a[2]) {
    // 3 (a3 - t)^2 / (...) with a3 - t = (a3 - a2) - d.
    const double k = 3.0 / ((a[3] - a[2]) * (a[3] - a[1]) * q30), w = a[3] - a[2];
    q.c[2][0] = k * w * w;
    q.c[2][1] = -2.0 * k * w;
    q.c[2][2] = k;
  }
  const double q21 = a[2] - a[1];
  if (q21 > 0) {
    // levelDensity's two-below-two-above form expanded in p1 = t - a1:
    // num = delta q21 q31 + 2 q21 q31 p1 - (q21 + q31 + delta) p1^2.
    const double q31 = a[3] - a[1], q20 = a[2] - a[0], delta = a[1] - a[0];
    const double k = 3.0 / (q20 * q30 * q21 * q31);
    q.c[1][0] = k * delta * q21 * q31;
    q.c[1][1] = k * 2.0 * q21 * q31;
    q.c[1][2] = -k * (q21 + q31 + delta);
  }
  return q;
}

namespace {

// Gauss-Legendre, 2 points on [0, 1] (exact for cubics).
constexpr double kGauss0 = 0.5 - 0.28867513459481288225, kGauss1 = 0.5 + 0.28867513459481288225;

// Mass of the weighted level density over [s0, s0 + w * y] for a piece with linear weight v0 -> v1
// over [s0, s0 + w] (the weight at fraction y of the piece is v0 + (v1 - v0) y).
double pieceMass(const double a[4], double s0, double w, double v0, double v1, double y) {
  const double f0 = kGauss0 * y, f1 = kGauss1 * y;
  return 0.5 * w * y *
         ((v0 + (v1 - v0) * f0) * levelDensity(a, s0 + w * f0) +
          (v0 + (v1 - v0) * f1) * levelDensity(a, s0 + w * f1));
}

// Calls fn(s0, v0, s1, v1) for the linear pieces of min(g, cap) on [a0, a3] (a sorted), split at the
// cap crossings and at the inner vertex values a1, a2, so that on each piece the weight is linear
// and the level density one quadratic.
template <class Fn>
void forEachPiece(const double a[4], const PiecewiseLinear& g, double cap, Fn&& fn) {
  const auto& xs = g.s;
  const auto& gs = g.g;
  const double lo = a[0], hi = a[3];
  auto capped = [&](double s0, double v0, double s1, double v1) {
    // No cap crossing inside: min(v, cap) is linear. Split at the inner vertex values.
    v0 = std::min(v0, cap);
    v1 = std::min(v1, cap);
    for (const double b : {a[1], a[2]})
      if (b > s0 && b < s1) {
        const double vb = v0 + (v1 - v0) * ((b - s0) / (s1 - s0));
        fn(s0, v0, b, vb);
        s0 = b;
        v0 = vb;
      }
    fn(s0, v0, s1, v1);
  };
  double prev_s = lo, prev_v;
  size_t k = size_t(std::upper_bound(xs.begin(), xs.end(), lo) - xs.begin());
  if (k == 0)
    prev_v = gs.front();
  else if (k == xs.size())
    prev_v = gs.back();
  else
    prev_v = gs[k - 1] + (lo - xs[k - 1]) / (xs[k] - xs[k - 1]) * (gs[k] - gs[k - 1]);
  // Consecutive pieces at or above the cap are one constant piece (a ramp to alpha = 1 crowds some 300
  // knots above a cap there): [run_s0, run_s1], emitted when it ends.
  double run_s0 = 0, run_s1 = -INFINITY;
  auto endRun = [&] {
    if (run_s1 > run_s0) capped(run_s0, cap, run_s1, cap);
    run_s1 = -INFINITY;
  };
  auto segmentTo = [&](double s, double v) {
    if (s > prev_s && prev_v >= cap && v >= cap) {
      if (run_s1 == -INFINITY) run_s0 = prev_s;  // a run is open until a piece below the cap ends it
      run_s1 = s;
    } else if (s > prev_s) {
      endRun();
      if ((prev_v - cap) * (v - cap) < 0) {
        const double sc = prev_s + (cap - prev_v) / (v - prev_v) * (s - prev_s);
        capped(prev_s, prev_v, sc, cap);
        capped(sc, cap, s, v);
      } else {
        capped(prev_s, prev_v, s, v);
      }
    }
    // At a jump (equal knots) only the value changes.
    prev_s = s;
    prev_v = v;
  };
  for (; k < xs.size() && xs[k] < hi; ++k) segmentTo(xs[k], gs[k]);
  // The value at hi from the left (a jump exactly at hi has zero measure).
  double v_hi;
  if (k == 0)
    v_hi = gs.front();
  else if (k == xs.size())
    v_hi = gs.back();
  else
    v_hi = gs[k - 1] + (hi - xs[k - 1]) / (xs[k] - xs[k - 1]) * (gs[k] - gs[k - 1]);
  segmentTo(hi, v_hi);
  endRun();
}

}  // namespace

double tetMean(const double values[4], const PiecewiseLinear& g, double cap) {
  double a[4] = {values[0], values[1], values[2], values[3]};
  std::sort(a, a + 4);
  if (!(a[3] > a[0])) return evaluateCapped(g, a[0], cap);
  double sum = 0;
  forEachPiece(a, g, cap, [&](double s0, double v0, double s1, double v1) {
    sum += pieceMass(a, s0, s1 - s0, v0, v1, 1.0);
  });
  return std::max(sum, 0.0);
}

double levelPieces(const double a[4], const PiecewiseLinear& g, double cap, std::vector<LevelPiece>& out) {
  double sum = 0;
  forEachPiece(a, g, cap, [&](double s0, double v0, double s1, double v1) {
    const double m = pieceMass(a, s0, s1 - s0, v0, v1, 1.0);
    if (!(m > 0)) return;
    sum += m;
    out.push_back({s0, s1, v0, v1, sum});
  });
  return sum;
}

double sampleLevel(const double a[4], std::span<const LevelPiece> pieces, double u) {
  const double target = u * pieces.back().cumulative;
  const auto it = std::lower_bound(pieces.begin(), pieces.end(), target,
                                   [](const LevelPiece& p, double t) { return p.cumulative < t; });
  const LevelPiece& p = it == pieces.end() ? pieces.back() : *it;
  const double before = &p == pieces.data() ? 0.0 : (&p - 1)->cumulative;
  const double w = p.s1 - p.s0;
  const double want = std::clamp(target - before, 0.0, p.cumulative - before);
  // Newton on F(y) = mass over the first fraction y of the piece, bracketed by bisection: F is a
  // monotone quartic, F'(y) = w v(y) f(s0 + w y).
  double lo = 0, hi = 1, y = (p.cumulative > before) ? want / (p.cumulative - before) : 0.5;
  for (int iter = 0; iter < 60; ++iter) {
    const double r = pieceMass(a, p.s0, w, p.v0, p.v1, y) - want;
    if (r > 0)
      hi = y;
    else
      lo = y;
    const double slope = w * (p.v0 + (p.v1 - p.v0) * y) * levelDensity(a, p.s0 + w * y);
    double next = slope > 0 ? y - r / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - y) <= 1e-15) {
      y = next;
      break;
    }
    y = next;
  }
  return p.s0 + w * y;
}

}  // namespace tessera
