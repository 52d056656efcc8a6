// tau as a piecewise quartic with a proven error, for the means of the count (eq. 8) over straight
// tetrahedra in O(pieces in the range) instead of O(table knots in the range).
//
// The optical-depth table (optical_depth_table.h) is piecewise linear, so its knots crowd where tau
// curves (295 for a 10 %-wide opacity spike): a tetrahedron whose scalar range spans the spike walks
// every knot inside (tetMean). On each analytic piece of the transfer function (alpha linear, tau =
// -ln(1 - alpha) smooth; on a piece rising to alpha = 1, its part below the sliver at the opaque end)
// tau is cut instead into intervals on which its degree-4 Chebyshev interpolant (tau_polynomial.h) is
// within kRelativeError of tau; on a tetrahedron's range a few such intervals and the level density's
// three quadratic pieces (tet_integral.h) give E[min(tau(s), cap)] as a sum of polynomial integrals
// and the cap's share, each exact with 4 Gauss points, and a bound on its error.
#pragma once

#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "compute/model/optical_depth_table.h"
#include "compute/model/tau_polynomial.h"

namespace tessera {

// The accuracy cappedTetMean asks of the pieces by default: a tenth of the count's tolerance.
inline constexpr double kPiecesRelative = 2e-4;
// cappedTetMean and lineIntegral walk the table where a range holds at most this many knots (the walk
// is then as cheap as the pieces, and exact).
inline constexpr size_t kWalkKnots = 4;

class TauPieces {
 public:
  // An interval's fit is within this fraction of tau's largest value on it.
  static constexpr double kRelativeError = 1e-5;

  // From the table's pieces of the transfer function (OpticalDepthTable::segments()).
  explicit TauPieces(std::span<const OpticalDepthTable::Segment> segments);

  struct Mean {
    double value = 0;  // E[min(P(s), cap)] over the tetrahedron
    double error = 0;  // >= |that - E[min(tau(s), cap)]| (tau the exact optical depth); infinite: no claim
  };
  // E[min(tau(s), cap)] for s linear on a tetrahedron with vertex values `values` (any order). tau is
  // monotone on each piece of the transfer function, so the cap is crossed at most once in a piece, where
  // alpha = 1 - e^-cap: below it the polynomial, above it the cap, exactly. No claim (error infinite)
  // where the range reaches, below the cap, a piece without one (where alpha reaches 1). A NaN cap
  // fails every comparison and is no cap, as in the table's walk.
  Mean tetMean(const double values[4], double cap = INFINITY) const;
  size_t size() const { return pieces_.size(); }

  struct Piece {
    double s0, s1;  // [s0, s1]; the first and last reach -inf and +inf
    TauPolynomial p;
    double error;  // >= |P - tau| on the piece; infinite: no claim
    // The exact tau's least and largest values on the piece (tau_hi = kOpaqueDepth on a piece without
    // a claim reaching alpha = 1), and the piece of the transfer function it is part of (where alpha
    // is linear and tau monotone).
    double tau_lo, tau_hi;
    OpticalDepthTable::Segment segment;
  };
  // The pieces that overlap [lo, hi] (lo <= hi), in increasing s (line_integral.h walks them).
  std::span<const Piece> over(double lo, double hi) const;

 private:
  void addSegment(const OpticalDepthTable::Segment& seg, double lo, double hi, int depth);
  // A piece on [lo, hi] of segment `seg` without a claim (where alpha reaches 1): tau is at least its
  // value at the end where alpha is smaller.
  void addUnclaimed(const OpticalDepthTable::Segment& seg, double lo, double hi);
  std::vector<Piece> pieces_;
};

// E[min(tau(s), cap)] over a tetrahedron with vertex values `values`: from the table's pieces where
// the range holds more than kWalkKnots knots and their error is within `relative` of the result, else
// exactly for the table (tetMean's walk of its knots).
double cappedTetMean(const OpticalDepthTable& tau, const double values[4], double cap,
                     double relative = kPiecesRelative);

}  // namespace tessera
