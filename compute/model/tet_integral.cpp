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

double tetMean(const double values[4], const PiecewiseLinear& g, double cap) {
  double a[4] = {values[0], values[1], values[2], values[3]};
  std::sort(a, a + 4);
  const double lo = a[0], hi = a[3];
  const double mean = 0.25 * (a[0] + a[1] + a[2] + a[3]);
  if (!(hi > lo)) return evaluateCapped(g, lo, cap);

  // The points of min(g, cap) on [lo, hi]: the ends, g's knots inside, and the crossings of the cap.
  struct Point {
    double s, v;
  };
  Point buf[64];
  std::vector<Point> heap;
  size_t n = 0;
  auto push = [&](double s, double v) {
    if (n < 64)
      buf[n] = {s, v};
    else {
      if (heap.empty()) heap.assign(buf, buf + 64);
      heap.push_back({s, v});
    }
    ++n;
  };
  auto at = [&](size_t i) -> Point& { return heap.empty() ? buf[i] : heap[i]; };

  const auto& xs = g.s;
  const auto& gs = g.g;
  size_t k = size_t(std::upper_bound(xs.begin(), xs.end(), lo) - xs.begin());
  double prev_s = lo;
  double prev_v = [&] {
    if (k == 0) return gs.front();
    if (k == xs.size()) return gs.back();
    return gs[k - 1] + (lo - xs[k - 1]) / (xs[k] - xs[k - 1]) * (gs[k] - gs[k - 1]);
  }();
  push(lo, std::min(prev_v, cap));
  auto segment_to = [&](double s, double v) {
    // Linear piece (prev_s, prev_v) -> (s, v); insert the cap crossing if it crosses.
    if (s > prev_s && (prev_v - cap) * (v - cap) < 0) {
      const double sc = prev_s + (cap - prev_v) / (v - prev_v) * (s - prev_s);
      push(sc, cap);
    }
    push(s, std::min(v, cap));
    prev_s = s;
    prev_v = v;
  };
  for (; k < xs.size() && xs[k] < hi; ++k) segment_to(xs[k], gs[k]);
  {
    double v_hi;
    const size_t kh = size_t(std::upper_bound(xs.begin(), xs.end(), hi) - xs.begin());
    if (kh == 0)
      v_hi = gs.front();
    else if (kh == xs.size())
      v_hi = gs.back();
    else
      v_hi = gs[kh - 1] + (hi - xs[kh - 1]) / (xs[kh] - xs[kh - 1]) * (gs[kh] - gs[kh - 1]);
    // A jump exactly at hi has zero measure; interpolating from the left keeps the function continuous here.
    if (k < xs.size() && xs[k] == hi && k > 0 && xs[k - 1] < hi)
      v_hi = gs[k - 1] + (hi - xs[k - 1]) / (xs[k] - xs[k - 1]) * (gs[k] - gs[k - 1]);
    segment_to(hi, v_hi);
  }

  // E[g] = g(lo) + sum over breakpoints of slope changes * E[(s - t)_+] + jumps * P(s > t).
  double result = at(0).v;
  double slope = 0.0;
  for (size_t i = 0; i + 1 < n; ++i) {
    const Point& p = at(i);
    const Point& q = at(i + 1);
    if (q.s == p.s) {  // jump at p.s
      if (q.v != p.v) result += (q.v - p.v) * clipMoments(a, p.s).above_fraction;
      continue;
    }
    const double new_slope = (q.v - p.v) / (q.s - p.s);
    if (new_slope != slope) {
      const double excess = p.s <= lo ? mean - lo : clipMoments(a, p.s).mean_excess;
      result += (new_slope - slope) * excess;
      slope = new_slope;
    }
  }
  return std::max(result, 0.0);
}

}  // namespace tessera
