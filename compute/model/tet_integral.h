// Exact means of piecewise-linear functions of a scalar that is linear on a tetrahedron, and the
// distribution of that scalar (the "level"), for counts (eq. 8) and for exact sampling.
//
// With s linear on a tetrahedron, s is distributed over the volume with a piecewise-quadratic density
// f(t) (the area of the slice s = t, normalised; breaks at the vertex values). For g piecewise linear
// in s (with jumps), E[g(s)] is the sum over the pieces between g's knots, the cap crossings and the
// vertex values of the integral of g f, which is a cubic there: the 2-point Gauss rule is exact. Each
// piece is integrated on its own, so a spike or step narrower than 1e-10 of the scalar range keeps
// full relative precision (a sum of slope changes times clipped moments cancels catastrophically:
// 0.4 % error at a width of 1e-7, 9.5 % at 1e-8), and f is evaluated in a form with only non-negative
// terms, stable for equal or nearly equal vertex values.
#pragma once

#include <span>
#include <vector>

namespace tessera {

struct ClipMoments {
  double above_fraction = 0;  // P(s > t): volume fraction above the level t
  double mean_excess = 0;     // E[(s - t)_+]
};

// For s linear on a tetrahedron with vertex values `sorted` (ascending).
ClipMoments clipMoments(const double sorted[4], double t);

// The density f(t) of s at level t (integrates to 1 over [sorted[0], sorted[3]]), for vertex values
// `sorted` (ascending, sorted[3] > sorted[0]); 0 outside.
double levelDensity(const double sorted[4], double t);

// The same density as three quadratics, one per interval between the sorted vertex values: on
// [sorted[i], sorted[i+1]], f(t) = c[i][0] + c[i][1] d + c[i][2] d^2 with d = t - sorted[i] (what a
// quadrature over many points of one tetrahedron evaluates). Intervals of zero width have zeros.
struct LevelQuadratics {
  double c[3][3] = {};
  double at(int piece, double d) const { return c[piece][0] + d * (c[piece][1] + d * c[piece][2]); }
};
LevelQuadratics levelQuadratics(const double sorted[4]);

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

// One piece of the level distribution weighted by min(g, cap): on [s0, s1] the weight is linear from
// v0 to v1 and f is one quadratic. `cumulative` is the weighted mass of this and all earlier pieces
// (so the last one's is tetMean's result).
struct LevelPiece {
  double s0, s1, v0, v1, cumulative;
};

// Appends the pieces of the tetrahedron's level distribution to `out` (values `sorted`, ascending,
// with sorted[3] > sorted[0]) and returns their total mass E[min(g(s), cap)]. Pieces of zero mass are
// left out.
double levelPieces(const double sorted[4], const PiecewiseLinear& g, double cap,
                   std::vector<LevelPiece>& out);

// The level t at which the weighted distribution function reaches `u` times the total (u in (0, 1)):
// the piece by binary search, then Newton's method on the quartic distribution function inside it,
// bracketed. Exact to round-off.
double sampleLevel(const double sorted[4], std::span<const LevelPiece> pieces, double u);

}  // namespace tessera
