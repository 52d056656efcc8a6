// Exact means of piecewise-linear functions of a scalar that is linear on a tetrahedron.
//
// With s linear on a tetrahedron and g piecewise linear in s (with jumps), E[g(s)] over the
// tetrahedron's volume is computed exactly from g's knots: g = g(s_min) + slope * (s - s_min)
// + sum of slope changes * (s - t_k)_+ + sum of jumps * H(s - t_k), and E[(s - t)_+], P(s > t) come
// from clipping the tetrahedron by the plane s = t. The clipping uses only edge fractions in [0, 1],
// so it is stable for nearly equal vertex values (no divided differences).
#pragma once

#include <span>

namespace tessera {

struct ClipMoments {
  double above_fraction = 0;  // P(s > t): volume fraction above the level t
  double mean_excess = 0;     // E[(s - t)_+]
};

// For s linear on a tetrahedron with vertex values `sorted` (ascending).
ClipMoments clipMoments(const double sorted[4], double t);

// A piecewise-linear function of s given by points (s_i, g_i) with s non-decreasing; equal
// consecutive s give a jump. Constant outside the first/last point.
struct PiecewiseLinear {
  std::span<const double> s;
  std::span<const double> g;
};

// E[min(g(s), cap)] over the tetrahedron with vertex values `values` (any order).
double tetMean(const double values[4], const PiecewiseLinear& g, double cap);

// min(g(s), cap) at one s (right-hand value at a jump).
double evaluateCapped(const PiecewiseLinear& g, double s, double cap);

}  // namespace tessera
