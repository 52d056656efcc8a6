// The view-independent part of a cell's plan (see cell_summary.h).
#include "compute/model/cell_summary.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "compute/model/adaptive_count.h"
#include "compute/model/gauss_rules.h"
#include "compute/model/particle_count.h"
#include "compute/model/tau_polynomial.h"
#include "compute/model/tet_integral.h"

namespace tessera {

namespace {

// float(v) rounded towards +infinity (v >= 0): stored bounds stay bounds.
float roundUp(double v) {
  float f = float(v);
  if (double(f) < v) f = std::nextafter(f, INFINITY);
  return f;
}

// Relative rounding of a float: |float(v) - v| <= kFloatUlp |v|.
constexpr double kFloatUlp = 0x1p-24;

// Stores T and D as floats: their rounding joins the error bounds.
void store(double t, double t_err, const glm::dvec3& d, double d_err, CellSummary& out) {
  out.integral = float(t);
  out.integral_error = roundUp((t_err + 2 * kFloatUlp * std::abs(t)) * (1.0 + 1e-6));
  for (int a = 0; a < 3; ++a) out.moment[a] = float(d[a]);
  out.moment_error = roundUp((d_err + 2 * kFloatUlp * glm::length(d)) * (1.0 + 1e-6));
}

// The line rule's T and D across a feature of tau: two levels agree within this fraction of T (D: of R T).
constexpr double kLineRelative = 1e-3;

// A polynomial fit counts as accurate once its integral's error is within this fraction of the
// integral (a tenth of the count's tolerance, which the view-dependent part must also meet).
constexpr double kFitTolerance = 2e-4;

struct Integrals {
  double volume = 0;
  double tau = 0;                 // integral of P(s)
  glm::dvec3 moment{0};           // integral of P(s) x (x relative to the first node)
  glm::dvec3 centroid_moment{0};  // integral of x
};

// Integrals over a hexahedron, pyramid or wedge by the tensor Gauss rule of n points per axis (the
// wedge's triangle through u = a, v = (1 - a) b, weight (1 - a)). With P of degree d, s trilinear
// (wedge: linear in (u, v) and in w), det J of degree 2 per axis (wedge: 1 in (u, v), 2 in w) and x of
// degree 1: P(s) det J x has degree d + 3 per axis (wedge, through the collapsed map: d + 4 in a,
// d + 3 in b and w), so n = 3 is exact for d <= 2 and n = 4 for d <= 4 (2n - 1 >= degree).
template <class Fn>
Integrals gaussIntegrals(CellType type, const CellMap& map, int n, Fn&& p_of_s) {
  const GaussRule& g = n == 2 ? kGauss2 : n == 3 ? kGauss3 : kGauss4;
  Integrals r;
  if (type != CellType::Wedge) {
    // On the tensor grid the trilinear map factors: x = a(v, w) + u dx/du(v, w), s = s0(v, w) + u
    // ds/du(v, w), and each column of J depends on two of the three coordinates, so a point costs a
    // triple product and two multiply-adds instead of the polynomials' 8 terms (what CellMap::jacobian,
    // position and scalar evaluate, in another order of the same terms).
    const auto& x = map.x;
    const auto& c = map.s;
    glm::dvec3 du[4][4], a[4][4], dv[4][4], dw[4][4];  // du, a: [v][w]; dv: [u][w]; dw: [u][v]
    double ds[4][4], s0[4][4];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        // (p, q) is (v, w) for du, a, ds and s0, (u, w) for dv, (u, v) for dw.
        const double p = g.x[i], q = g.x[j], pq = p * q;
        du[i][j] = x[1] + p * x[4] + q * x[5] + pq * x[7];
        a[i][j] = x[0] + p * x[2] + q * x[3] + pq * x[6];
        ds[i][j] = c[1] + p * c[4] + q * c[5] + pq * c[7];
        s0[i][j] = c[0] + p * c[2] + q * c[3] + pq * c[6];
        dv[i][j] = x[2] + p * x[4] + q * x[6] + pq * x[7];
        dw[i][j] = x[3] + p * x[5] + q * x[6] + pq * x[7];
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const double u = g.x[i];
          const double wj = g.w[i] * g.w[j] * g.w[k] * glm::dot(du[j][k], glm::cross(dv[i][k], dw[i][j]));
          const glm::dvec3 p = a[j][k] + u * du[j][k];
          const double wp = wj * p_of_s(s0[j][k] + u * ds[j][k]);
          r.volume += wj;
          r.centroid_moment += wj * p;
          r.tau += wp;
          r.moment += wp * p;
        }
    return r;
  }
  // The wedge, through the collapsed map.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const glm::dvec3 p(g.x[i], (1.0 - g.x[i]) * g.x[j], g.x[k]);
        const double weight = g.w[i] * g.w[j] * g.w[k] * (1.0 - g.x[i]);
        const auto m = CellMap::monomials(p);
        const double wj = weight * map.jacobian(p);
        const glm::dvec3 x = map.position(m);
        const double wp = wj * p_of_s(map.scalar(m));
        r.volume += wj;
        r.centroid_moment += wj * x;
        r.tau += wp;
        r.moment += wp * x;
      }
  return r;
}

// T and D of a hexahedron or pyramid by the line rule to kLineRelative of T (adaptive_count.h; the
// error claimed is twice the last difference plus the quartics' share), a tolerance that does not
// depend on the view: a frame takes N from it where the claimed error is within the count's tolerance
// (0.01 particles, or 2e-3 of N from 5 particles on; a large N whose rule converged near the limit is
// counted in full). False for wedges and where the rule does not settle the cell.
bool lineSummary(const GatheredCell& cell, const OpticalDepthTable& tau, const glm::dvec3& c, double radius,
                 LineMoments& m) {
  return cell.type != CellType::Wedge && lineMoments({cell.type, cell.nodes(), cell.scalars(), cell.origin},
                                                     tau, c, radius, kLineRelative, m);
}

}  // namespace

void summarizeShape(const GatheredCell& cell, const OpticalDepthTable& tau, CellSummary& out) {
  out = CellSummary{};
  if (!cell.finite) {
    out.status = CellSummary::Status::NonFinite;
    return;
  }
  // Cells whose scalar range maps to zero opacity produce no work (DESIGN.md section 9).
  const double tau_max = tau.maxOver(cell.lo, cell.hi);
  if (!(tau_max > 0)) {
    out.status = CellSummary::Status::Empty;
    return;
  }
  const auto nodes = cell.nodes();
  // det J's bounds: for hexahedra Hadamard's (validation later, validateShape), for the others the
  // Bernstein bounds, the validity test and the rejection bound from one evaluation.
  const bool hex = cell.type == CellType::Hexahedron;
  double jacobian_hi;
  if (hex) {
    jacobian_hi = geom::hexDetBound(nodes);
    if (!(jacobian_hi > 0) || !std::isfinite(jacobian_hi)) {  // flat (det J = 0 throughout) or not finite
      out.status = CellSummary::Status::Invalid;
      return;
    }
    jacobian_hi *= 1.0 + 1e-12;  // the rounding of three roots and two products
  } else {
    const geom::JacobianBounds jacobian = geom::jacobianBounds(cell.type, nodes);
    if (!geom::isValid(cell.type, nodes, jacobian)) {
      out.status = CellSummary::Status::Invalid;
      return;
    }
    jacobian_hi = jacobian.hi;
    out.validated = true;
  }
  glm::dvec3 c(0);
  for (const glm::dvec3& x : nodes) c += x;
  c /= double(cell.n);
  double radius = 0;
  for (const glm::dvec3& x : nodes) radius = std::max(radius, glm::length(x - c));
  // The stored centre is c rounded to float: the sphere around it grows by that rounding.
  const glm::dvec3 cf(float(c.x), float(c.y), float(c.z));
  radius += glm::length(cf - c);
  for (int a = 0; a < 3; ++a) out.center[a] = float(c[a]);
  out.radius = roundUp(radius * (1.0 + 1e-12));
  out.tau_max = roundUp(tau_max);
  double volume;
  if (cell.type == CellType::Tetra) {
    volume = geom::tetVolume(nodes[0], nodes[1], nodes[2], nodes[3]);
    if (!(volume > 0)) {
      out.status = CellSummary::Status::Invalid;
      return;
    }
    out.jacobian = roundUp(volume);
  } else {
    // The estimate's volume: det J at the centre for hexahedra (one triple product of edge blends), the
    // volume rule for the rarer wedges and pyramids (det J at their centre is far from its mean).
    volume = hex ? std::abs(geom::jacobianDeterminant(cell.type, nodes, glm::dvec3(0.5)))
                 : geom::volume(cell.type, nodes);
    out.jacobian = roundUp(jacobian_hi);
  }
  double mean = 0;
  for (int i = 0; i < cell.n; ++i) mean += cell.values[size_t(i)];
  out.integral = float(tau.at(mean / double(cell.n)) * volume);  // the estimate (no claim yet)
  out.status = CellSummary::Status::Ok;
}

void validateShape(const GatheredCell& cell, CellSummary& out) {
  if (!out.ok() || out.validated) return;
  out.validated = true;
  const geom::JacobianBounds jacobian = geom::jacobianBounds(cell.type, cell.nodes());
  if (!geom::isValid(cell.type, cell.nodes(), jacobian)) {
    out.status = CellSummary::Status::Invalid;
    return;
  }
  out.jacobian = roundUp(jacobian.hi);
}

void summarizeIntegrals(const GatheredCell& cell, const OpticalDepthTable& tau, CellSummary& out) {
  validateShape(cell, out);
  if (!out.ok()) return;
  out.integrals = true;
  const auto nodes = cell.nodes();
  const glm::dvec3 c(out.center[0], out.center[1], out.center[2]);  // the stored centre, exactly
  const double radius = out.radius;
  const double lo = cell.lo, hi = cell.hi;
  double t = 0, t_err = 0, d_err = 0;
  glm::dvec3 d(0);
  const OpticalDepthTable::Segment* piece = tau.segmentOver(lo, hi);

  if (cell.type == CellType::Tetra) {
    const double v = geom::tetVolume(nodes[0], nodes[1], nodes[2], nodes[3]);
    const PiecewiseLinear g{tau.knots(), tau.values()};
    if (!(hi > lo)) {
      t = v * tau(lo);  // a constant field: exact, and D = 0 (c is the centroid)
      t_err = 1e-15 * t;
    } else if (piece) {
      // s is linear: with a_i the centred node values and x_i the centred nodes, the uniform
      // distribution on the tetrahedron (barycentric coordinates Dirichlet(1,1,1,1)) has
      // E[(s - s_mean)^2] = sum a_i^2 / 20, E[(s - s_mean)(x - c)] = sum a_i x_i / 20 and
      // E[(s - s_mean)^2 (x - c)] = sum a_i^2 x_i / 60, so a quadratic P has exact integrals.
      const TauPolynomial p = fitTau(*piece, lo, hi, 2);
      const glm::dvec3 centre = 0.25 * (nodes[0] + nodes[1] + nodes[2] + nodes[3]);
      const double mean = 0.25 * (cell.values[0] + cell.values[1] + cell.values[2] + cell.values[3]);
      double var = 0;
      glm::dvec3 c1(0), c2(0);
      for (int i = 0; i < 4; ++i) {
        const double a = cell.values[size_t(i)] - mean;
        const glm::dvec3 x = nodes[size_t(i)] - centre;
        var += a * a;
        c1 += a * x;
        c2 += (a * a) * x;
      }
      var /= 20.0;
      c1 /= 20.0;
      c2 /= 60.0;
      // P in powers of (s - mean): t = (s - mid) / half = (s - mean) / half + delta.
      const double delta = (mean - p.mid) / p.half;
      const double b0 = p.c[0] + delta * (p.c[1] + delta * p.c[2]);
      const double b1 = (p.c[1] + 2.0 * delta * p.c[2]) / p.half;
      const double b2 = p.c[2] / (p.half * p.half);
      const double tp = v * (b0 + b2 * var);
      const double fit_err = p.integralError(v, tp);
      // D about the stored centre c (the centroid rounded): the moment about the centroid, whose
      // error is at most max |x - centroid| <= radius + shift times the fit's, plus (centroid - c) T.
      const double shift = glm::length(centre - c);
      d = v * (b1 * c1 + b2 * c2);
      d_err = (radius + shift) * fit_err;
      if (fit_err <= kFitTolerance * std::abs(tp)) {
        t = tp;
        t_err = fit_err;
      } else {
        // The quadratic is too coarse for T (a wide range near alpha = 1): T exactly, D as above.
        t = v * tetMean(cell.values.data(), g, INFINITY);
        t_err = 1e-13 * t;
      }
      d += (centre - c) * t;
      d_err += shift * t_err;
      // A coarse quadratic's D bound can exceed the trivial one, |D| <= R T for any cell in the ball.
      if (!(d_err <= radius * (t + t_err))) {
        d = glm::dvec3(0);
        d_err = radius * (t + t_err);
      }
    } else {
      // A transfer-function point inside the range: T exactly, D only bounded (|D| <= R T).
      t = v * tetMean(cell.values.data(), g, INFINITY);
      t_err = 1e-13 * t;
      d_err = radius * (t + t_err);
    }
  } else {
    const CellMap map = makeCellMap(cell);
    if (!(hi > lo)) {
      const double value = tau(lo);
      const Integrals r = gaussIntegrals(cell.type, map, 2, [](double) { return 1.0; });
      t = value * r.volume;
      t_err = 1e-13 * t;
      d = value * (r.centroid_moment - c * r.volume);
      d_err = 1e-13 * radius * t;
    } else {
      double fit_err = INFINITY;
      if (piece) {
        // Degree 2 with 3 points per axis, else degree 4 with 4 (both exact for P(s) det J x).
        TauPolynomial p = fitTau(*piece, lo, hi, 2);
        Integrals r = gaussIntegrals(cell.type, map, 3, [&](double s) { return p(s); });
        fit_err = p.integralError(r.volume, r.tau);
        if (fit_err > kFitTolerance * std::abs(r.tau)) {
          p = fitTau(*piece, lo, hi, 4);
          r = gaussIntegrals(cell.type, map, 4, [&](double s) { return p(s); });
          fit_err = p.integralError(r.volume, r.tau);
        }
        t = r.tau;
        t_err = fit_err + 1e-13 * std::abs(t);
        d = r.moment - c * r.tau;
        d_err = radius * t_err;
      }
      // The line rule: across a transfer-function point, step or spike, and where the quartic is coarser
      // than the rule's tolerance (a wide range where tau curves strongly: its derivatives grow as
      // 1 / (1 - alpha)^k) if the rule claims less. Where it does not settle a cell without a quartic,
      // and for wedges, no claim: the frame's count subdivides with the view's density
      // (particle_count.cpp).
      LineMoments m;
      if ((!piece || fit_err > kLineRelative * std::abs(t)) && lineSummary(cell, tau, c, radius, m) &&
          (!piece || m.t_err < t_err)) {
        t = m.t;
        t_err = m.t_err;
        d = m.d;
        d_err = m.d_err;
        out.subdivision = uint8_t(m.subdivision);
      } else if (!piece) {
        out.integral_error = INFINITY;  // `integral` keeps the shape's estimate
        out.moment_error = INFINITY;
        return;
      }
    }
  }
  store(t, t_err, d, d_err, out);
}

void summarizeCell(const Partition& part, size_t cell, const OpticalDepthTable& tau, CellSummary& out) {
  GatheredCell g;
  g.gather(part, cell);
  summarizeShape(g, tau, out);
  summarizeIntegrals(g, tau, out);
}

}  // namespace tessera
