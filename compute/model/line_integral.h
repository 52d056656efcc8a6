// The count's integral (eq. 8) along one line of a trilinear cell, exact for the optical-depth table.
//
// On a line along a parametric axis of a hexahedron or pyramid the scalar and the position are linear
// and det J is quadratic; with a weight 1/(A dt) linear along the line and the table's piecewise-linear
// tau, the integrand is a polynomial of degree 4 between consecutive knots, which the 3-point Gauss rule
// integrates exactly. Integrating the line out leaves a function of the other two parametric
// coordinates that is continuous with its first derivatives across a transfer-function point (the kink
// of tau is integrated over), where a rule over the whole cube meets the kink itself (adaptive_count.h).
#pragma once

#include <array>

#include "compute/model/optical_depth_table.h"

namespace tessera {

// The integral over u in [0, h] of tau(s0 + u s1) P(u), P(u) = p[0] + p[1] u + p[2] u^2 + p[3] u^3, tau
// the table's (right-continuous at a jump), exact to rounding. Each piece between knots is integrated
// on its own with positive weights, so a narrow spike keeps its relative precision.
double lineIntegral(const OpticalDepthTable& tau, double s0, double s1, double h,
                    const std::array<double, 4>& p);

}  // namespace tessera
