// Adaptive full count of hexahedra and pyramids (see adaptive_count.h).
#include "compute/model/adaptive_count.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>

#include "compute/model/cell_geometry.h"
#include "compute/model/cell_map.h"
#include "compute/model/cell_subdivision.h"
#include "compute/model/gauss_rules.h"
#include "compute/model/line_integral.h"
#include "compute/model/tau_pieces.h"
#include "compute/model/tau_polynomial.h"

namespace tessera {

namespace {

// The octants' depth is limited by the sub-cubes they evaluate: at most as many as depths 1 to 4 with
// none settled (8 + 64 + 512 + 4096), the worst case of the fixed limit of 4 they had; and sub-cubes of
// 2^-10 of the parametric edge. Across a feature surface inside the cell the unsettled sub-cubes grow
// 4 times a depth, so the budget stops them at depth 4 as before; where the line rule settles the
// sub-cubes on a face (a ramp to alpha = 1 reached on whole faces) only those on edges and corners are
// left, 2 times a depth, and the count goes on until two depths agree.
constexpr int kMaxDepth = 10;
constexpr size_t kMaxSubCubes = 8 + 64 + 512 + 4096;
// A sub-cube integrated with a polynomial is within this fraction of its integral, or within its
// volume's share of kAbsoluteShare particles: together at most a fifth of the count's tolerance.
constexpr double kFitShare = 2e-4;
constexpr double kAbsoluteShare = 0.1 * kCountTolerance;
// The line rule's finest grid: 33 x 33 lines (then the octants).
constexpr int kMaxPanels = 32;

constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

// A sub-cube [p0, p0 + h]^3 of the parametric unit cube.
struct Box {
  glm::dvec3 p0;
  double h;
};

struct Corners {
  std::array<glm::dvec3, 8> x;  // relative to the cell's origin
  std::array<double, 8> s;
  double lo, hi;  // the scalar's range over the sub-cube (trilinear: its corners' range)
};

// The Gauss points of one sub-cube: scalar and weight (rule weight x h^3 x |det J| x 1/(A dt)).
struct Samples {
  int count = 0;
  std::array<double, 64> s, w;
  double total = 0;  // sum of the weights: the weighted volume
};

class Counter {
 public:
  Counter(const CellShape& cell, const OpticalDepthTable& tau, const CountDensity& density, double cap_lo)
      : tau_(tau), density_(density), cap_lo_(cap_lo) {
    GatheredCell gathered;
    gathered.type = cell.type;
    gathered.n = nodeCount(cell.type);
    for (int i = 0; i < gathered.n; ++i) {
      gathered.local[size_t(i)] = cell.nodes[size_t(i)];
      gathered.values[size_t(i)] = cell.values[size_t(i)];
    }
    map_ = makeCellMap(gathered);
    // The map with the parametric axes exchanged so that axis a comes first (lines along it).
    axis_maps_[0] = map_;
    constexpr int kSwapUV[8] = {0, 2, 1, 3, 4, 6, 5, 7}, kSwapUW[8] = {0, 3, 2, 1, 6, 5, 4, 7};
    for (size_t i = 0; i < 8; ++i) {
      axis_maps_[1].x[i] = map_.x[size_t(kSwapUV[i])];
      axis_maps_[1].s[i] = map_.s[size_t(kSwapUV[i])];
      axis_maps_[2].x[i] = map_.x[size_t(kSwapUW[i])];
      axis_maps_[2].s[i] = map_.s[size_t(kSwapUW[i])];
    }
    lo_ = *std::min_element(cell.values.begin(), cell.values.end());
    hi_ = *std::max_element(cell.values.begin(), cell.values.end());
    // The perspective weight is smooth enough for the Gauss rules over the whole cell, or the
    // sub-cubes check their own depth range.
    if (!density.constant()) {
      DensityBounds b;
      if (density.bounds) {
        b = *density.bounds;
      } else {
        std::array<glm::dvec3, geom::kMaxNodes> corners;
        for (int i = 0; i < gathered.n; ++i) corners[size_t(i)] = density.origin + cell.nodes[size_t(i)];
        b = density.view->over(std::span<const glm::dvec3>(corners.data(), size_t(gathered.n)));
      }
      depth_ok_ = gaussDepthOk(b, density.view->nearDistance());
      depth_lo_ = b.depth_lo;
      depth_hi_ = b.depth_hi;
    }
  }

  Corners corners(const Box& b) const {
    Corners c;
    c.lo = INFINITY;
    c.hi = -INFINITY;
    for (int k = 0; k < 8; ++k) {
      const glm::dvec3 p = b.p0 + b.h * glm::dvec3(kCorner[k][0], kCorner[k][1], kCorner[k][2]);
      const auto m = CellMap::monomials(p);
      c.x[size_t(k)] = map_.position(m);
      c.s[size_t(k)] = map_.scalar(m);
      c.lo = std::min(c.lo, c.s[size_t(k)]);
      c.hi = std::max(c.hi, c.s[size_t(k)]);
    }
    return c;
  }

  // The sub-cube's integral with a polynomial of tau, if one is provably within its share.
  bool smooth(const Box& b, const Corners& c, double& value) {
    if (!(tau_.maxOver(c.lo, c.hi) <= cap_lo_)) return false;  // the cap's kink may be inside
    if (!depth_ok_) {
      std::array<glm::dvec3, 8> abs;
      for (size_t k = 0; k < 8; ++k) abs[k] = density_.origin + c.x[k];
      const DensityBounds db = density_.view->over(abs);
      if (!gaussDepthOk(db, density_.view->nearDistance())) return false;
    }
    const double h3 = b.h * b.h * b.h;
    const double absolute = kAbsoluteShare * h3;  // the parametric cube has volume 1
    if (!(c.hi > c.lo)) {
      // A constant scalar: tau is one value (the rule is exact for det J; the weight is smooth).
      const Samples& q = samples(b, c, kGauss2);
      value = tau_(c.lo) * q.total;
      return true;
    }
    const OpticalDepthTable::Segment* piece = tau_.segmentOver(c.lo, c.hi);
    if (!piece) return false;
    // Degree 1, 2 and 4 with 2, 3 and 4 points per axis (P(s) det J has degree 1 + 2, 2 + 2, 4 + 2 per
    // axis), each first with the fit over the cell's part of the piece (shared by its sub-cubes), then
    // with one over the sub-cube's own range. After the first integral, a candidate whose error bound
    // (from its fit's error and that integral) is far above the budget is not evaluated.
    double estimate = -1, weight = 0;
    for (const GaussRule* rule : {&kGauss2, &kGauss3, &kGauss4}) {
      const int degree = rule->n == 2 ? 1 : rule->n == 3 ? 2 : 4;
      for (int local = 0; local < 2; ++local) {
        const TauPolynomial& p = local ? fitTau(*piece, c.lo, c.hi, degree) : pieceFit(*piece, degree);
        if (estimate >= 0) {
          const double predicted =
              p.cheb_error * weight * (1.0 + p.table_relative) + p.table_relative * estimate;
          if (predicted > 1.5 * std::max(kFitShare * estimate, absolute)) continue;
        }
        const Samples& q = samples(b, c, *rule);
        double integral = 0;
        for (int i = 0; i < q.count; ++i) integral += q.w[size_t(i)] * p(q.s[size_t(i)]);
        if (p.integralError(q.total, integral) <= std::max(kFitShare * std::abs(integral), absolute)) {
          value = integral;
          return true;
        }
        estimate = std::abs(integral);
        weight = q.total;
      }
    }
    return false;
  }

  // The sub-cube's integral where tau is at or above the cap all over it: the density there is the
  // clamp's rho_max (eq. 7) whatever tau does, so the integral is that of rho_max |det J|. Exact where
  // rho_max is one constant (orthographic: the volume); in perspective with rho_max ~ z^-3 at each
  // point of the 3-point rule (exact for det J times a cubic per axis), where the depth changes by at
  // most kGaussDepthRatio across the sub-cube and all of it is beyond the near plane (gaussDepthOk):
  // there within 1e-5 of it (6.4e-6 for a quadratic det J along one axis at the full ratio, 3e-7 at
  // 1.1).
  bool aboveCap(const Box& b, const Corners& c, double& value) const {
    const double tau_lo = tau_.minOver(c.lo, c.hi);
    if (!(tau_lo >= cap_lo_)) return false;  // below the cap somewhere (cap_lo_ bounds it over the cell)
    if (density_.constant()) {
      const PointDensity d = density_.at(glm::dvec3(0));
      if (!(tau_lo >= d.cap())) return false;
      value = d.rho_max * subVolume(b);
      return true;
    }
    std::array<glm::dvec3, 8> abs;
    for (size_t k = 0; k < 8; ++k) abs[k] = density_.origin + c.x[k];
    const DensityBounds db = density_.view->over(abs);
    if (!(tau_lo >= db.cap_hi && gaussDepthOk(db, density_.view->nearDistance()))) return false;
    double sum = 0;
    for (int i = 0; i < kGauss3.n; ++i)
      for (int j = 0; j < kGauss3.n; ++j)
        for (int k = 0; k < kGauss3.n; ++k) {
          const glm::dvec3 p = b.p0 + b.h * glm::dvec3(kGauss3.x[i], kGauss3.x[j], kGauss3.x[k]);
          const double rho_max = density_.at(map_.position(CellMap::monomials(p))).rho_max;
          sum += kGauss3.w[i] * kGauss3.w[j] * kGauss3.w[k] * std::abs(map_.jacobian(p)) * rho_max;
        }
    value = sum * b.h * b.h * b.h;
    return true;
  }

  // The uniform split's estimate on one sub-cube: 6 straight tetrahedra with linear fields, rescaled
  // to the sub-cube's exact volume.
  double tetSplit(const Box& b, const Corners& c) {
    double sum = 0, tet_volume = 0;
    for (const geom::TetCorners& tc : geom::tetDecomposition(CellType::Hexahedron)) {
      const glm::dvec3 &x0 = c.x[size_t(tc[0])], &x1 = c.x[size_t(tc[1])], &x2 = c.x[size_t(tc[2])],
                       &x3 = c.x[size_t(tc[3])];
      const double v = geom::tetVolume(x0, x1, x2, x3);
      if (!(v > 0)) continue;
      const double s[4] = {c.s[size_t(tc[0])], c.s[size_t(tc[1])], c.s[size_t(tc[2])], c.s[size_t(tc[3])]};
      const PointDensity d = density_.at(0.25 * (x0 + x1 + x2 + x3));
      tet_volume += v;
      sum += v * d.inv_area_dt * cappedTetMean(tau_, s, d.cap());
    }
    if (!(tet_volume > 0)) return 0.0;
    return sum * (subVolume(b) / tet_volume);
  }
  // The sub-cube's volume: the 2-point rule integrates det J (degree 2 per axis) exactly.
  double subVolume(const Box& b) const {
    double volume = 0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const glm::dvec3 p = b.p0 + b.h * glm::dvec3(kGauss2.x[i], kGauss2.x[j], kGauss2.x[k]);
          volume += 0.125 * std::abs(map_.jacobian(p));
        }
    return volume * b.h * b.h * b.h;
  }

  // 1/(A dt) along the lines. Linear in the position, inv + gradient . (x - centre), where that is
  // exact (orthographic) or, in perspective, the first-order expansion about the centre is within
  // 2.5e-4 of it (its remainder |H| r^2 / 2 over the ball around the corners, against the linear
  // weight's least value there: `relative` bounds the integral's share, a quarter of what lineRule
  // accepts). Else the view's own at each point, each line cut into `parts` along which the depth
  // changes by at most a quarter of the cell's least depth and which are at most half of it long: the
  // 4-point rule's remainder for the z^-3 in 1/(A dt) is then (4!)^4 / (9 (8!)^3) (10! / 2) (1/4)^8
  // = 1.5e-8 of it (times (z_max / z_min)^3 <= 2), and for |d| along a part half the distance long
  // 3e-9 (measured; as long as the distance: 6e-7), not budgeted: against the 1e-3 lineRule accepts. False
  // where the ball reaches the near plane (a kink) or the cell needs more than 8 parts (the near-eye split
  // takes such cells).
  struct LineWeight {
    bool linear = true;
    double inv = 0;
    glm::dvec3 gradient{0}, centre{0};
    double relative = 0;  // |integral with the weight - with the linear weight| <= relative x the latter
    int parts = 1;
  };
  bool lineWeight(const Corners& c, LineWeight& out) const {
    out.inv = density_.at(glm::dvec3(0)).inv_area_dt;
    if (density_.constant()) return true;
    out.centre = map_.position(CellMap::monomials(glm::dvec3(0.5)));
    double radius = 0;
    for (const glm::dvec3& x : c.x) radius = std::max(radius, glm::length(x - out.centre));
    ViewDensity::Expansion e;
    if (!density_.view->expand(density_.origin + out.centre, radius, e)) return false;
    const double floor = e.value - glm::length(e.gradient) * radius;
    out.relative = floor > 0 ? 0.5 * e.hessian * radius * radius / floor : INFINITY;
    if (out.relative <= 2.5e-4) {
      out.inv = e.value;
      out.gradient = e.gradient;
      return true;
    }
    out.linear = false;
    out.relative = 0;
    const double spread = (depth_hi_ - depth_lo_) / depth_lo_, length = 2.0 * radius / depth_lo_;
    while (out.parts <= 8 && (spread > 0.25 * out.parts || length > 0.5 * out.parts)) out.parts *= 2;
    return out.parts <= 8;
  }

  // The count by the line rule (lines, below), where the weight allows it (lineWeight) and the cell stays
  // below the cap or the cap is one constant: Simpson's rule on n = 2, 4, 8, ... panels per axis until
  // two agree. Once the panels resolve the transfer function's pieces (firstPanels), halving them
  // divides the error by 4 to 8 (the integrand is C1 where lines end on a kink at a slant, analytic
  // where none ends on a feature; only continuous at a step, where the error still falls by 2 or more),
  // so the finer estimate is within their difference: accepted where that difference and the weight's
  // linearisation bound are within half the count's tolerance. A convergence test, not a proof: on 600
  // random distorted hexahedra (adaptive_count_test with kCells = 600) every count was within 0.53 of
  // the tolerance; a stricter first comparison sent more cells to the octants, which were not.
  // What the line rule accepts: a difference within `share` of the count's tolerance (relative, or
  // `absolute` particles), where the line integrals are smooth across if `smooth_only`, with at most
  // `max_panels` panels.
  struct LineTolerance {
    double absolute, share;
    bool smooth_only;
    int max_panels;
  };
  bool lineRule(const Corners& rc, const LineTolerance& tol, double& value, int& panels) const {
    LineWeight lw;
    if (!lineWeight(rc, lw)) return false;
    // A cap the cell may reach: only where it is one constant (orthographic), walking the table with
    // it; its crossings are kinks the faces' test does not see.
    const bool capped = !belowCap(rc);
    if (capped && !density_.constant()) return false;
    const double cap = capped ? density_.at(glm::dvec3(0)).cap() : INFINITY;  // the cap, not a bound
    int axis;
    const bool smooth = lineAxis(rc, capped, axis);
    if (tol.smooth_only && !smooth) return false;
    thread_local std::vector<double> grid;
    grid.clear();
    const int first = firstPanels(smooth);
    double coarse = 0;
    for (int n = first; n <= tol.max_panels; n *= 2) {
      const double fine = lines(axis, lw, cap, n, grid);
      if (n == first) coarse = coarser(grid, n);
      if (std::abs(coarse - fine) + lw.relative * std::abs(fine) <=
          tol.share * std::max(tol.absolute, kRelativeCountTolerance * fine)) {
        value = fine;
        panels = n;
        return true;
      }
      coarse = fine;
    }
    return false;
  }

  // The integral over the cube of min(tau(s), cap) |det J| / (A dt) by Simpson's rule with n panels
  // (n even) on each of the two axes across parametric axis `axis`, of integrals along that axis
  // (lineIntegral: s and x are linear and det J quadratic on such a line; exact for the table, or within
  // 2e-4 of the exact tau from its quartics, with a linear weight). The line
  // integrals are continuous with their first derivatives across a transfer-function point (the kink
  // is integrated out, line_integral.h), so the rule converges where one over the whole cube does not.
  // `grid` keeps the line integrals at the (n + 1)^2 points; those of n / 2 are every other one.
  double lines(int axis, const LineWeight& lw, double cap, int n, std::vector<double>& grid) const {
    return acrossLines(axis, n, grid, [&](const CellMap::Line& l) {
      const double s0 = l.s0, s1 = l.s1, j0 = l.j0, j1 = l.j1, j2 = l.j2;
      const glm::dvec3 x0 = l.x0, x1 = l.x1;
      if (lw.linear) {
        // The weight e0 + e1 u along the line.
        const double e0 = lw.inv + glm::dot(lw.gradient, x0 - lw.centre), e1 = glm::dot(lw.gradient, x1);
        return lineIntegral(tau_, s0, s1, 1.0,
                            CubicWeight{{j0 * e0, j1 * e0 + j0 * e1, j2 * e0 + j1 * e1, j2 * e1}}, cap);
      }
      double line = 0;
      const double step = 1.0 / lw.parts;
      for (int part = 0; part < lw.parts; ++part) {
        const double u0 = part * step;
        line += lineIntegral(
            tau_, s0 + u0 * s1, s1, step,
            [&](double t) {
              const double u = u0 + t;
              return (j0 + u * (j1 + u * j2)) * density_.at(x0 + u * x1).inv_area_dt;
            },
            cap);
      }
      return line;
    });
  }
  // The same lines with the weights of the summary's integrals (cell_summary.h): |det J| and |det J|
  // (x - centre), giving (T, D) over the cube, exact along each line for the table's tau (near an opaque
  // end for the exact tau: MomentWeight is a cubic that says so).
  glm::dvec4 momentLines(int axis, const glm::dvec3& centre, int n, std::vector<glm::dvec4>& grid) const {
    return acrossLines(axis, n, grid, [&](const CellMap::Line& l) {
      return lineIntegral(tau_, l.s0, l.s1, 1.0, MomentWeight{l.j0, l.j1, l.j2, l.x0 - centre, l.x1});
    });
  }
  // det J and det J (x - centre) along a line, x - centre = a + b u: cubic in u.
  struct MomentWeight {
    double j0, j1, j2;
    glm::dvec3 a, b;
    glm::dvec4 operator()(double u) const {
      const double det = j0 + u * (j1 + u * j2);
      return glm::dvec4(det, det * (a.x + u * b.x), det * (a.y + u * b.y), det * (a.z + u * b.z));
    }
    std::array<glm::dvec4, 4> coefficients() const {
      const glm::dvec4 one_a(1.0, a), zero_b(0.0, b);
      return {j0 * one_a, j1 * one_a + j0 * zero_b, j2 * one_a + j1 * zero_b, j2 * zero_b};
    }
  };
  // simpsonGrid over the lines along parametric axis `axis`: line(l) is the integral along the line l
  // (CellMap::alongU of the axis' map), its det J coefficients signed so that det J > 0 (the sign at
  // the centre, constant over a valid cell).
  template <class Value, class Line>
  Value acrossLines(int axis, int n, std::vector<Value>& grid, Line&& line) const {
    const CellMap& map = axis_maps_[size_t(axis)];
    const double sign = map.jacobian(glm::dvec3(0.5)) < 0 ? -1.0 : 1.0;
    return simpsonGrid(n, grid, [&](int j, int k) {
      CellMap::Line l = map.alongU(double(j) / n, double(k) / n);
      l.j0 *= sign;
      l.j1 *= sign;
      l.j2 *= sign;
      return line(l);
    });
  }
  // Simpson's rule with n panels (n even) on each axis of the grid of lines: line(j, k) is the integral
  // along the line through (j / n, k / n), kept in `grid` at the (n + 1)^2 points; a grid of n / 2 there
  // gives every other one.
  template <class Value, class Line>
  static Value simpsonGrid(int n, std::vector<Value>& grid, Line&& line) {
    const bool reuse = grid.size() == size_t((n / 2 + 1) * (n / 2 + 1));
    thread_local std::vector<Value> previous;
    if (reuse) previous.swap(grid);
    grid.resize(size_t((n + 1) * (n + 1)));
    Value sum(0);
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        Value& value = grid[size_t(j * (n + 1) + k)];
        value =
            reuse && j % 2 == 0 && k % 2 == 0 ? previous[size_t(j / 2 * (n / 2 + 1) + k / 2)] : line(j, k);
        sum += simpson(j, n) * simpson(k, n) * value;
      }
    return sum / (9.0 * n * n);
  }
  // Simpson's weights x 3 on n panels: 1, 4, 2, 4, ..., 4, 1.
  static double simpson(int i, int n) { return i == 0 || i == n ? 1.0 : i % 2 ? 4.0 : 2.0; }
  // The same rule with n / 2 panels from the grid of n.
  template <class Value>
  static Value coarser(const std::vector<Value>& grid, int n) {
    const int m = n / 2;
    Value sum(0);
    for (int j = 0; j <= m; ++j)
      for (int k = 0; k <= m; ++k)
        sum += simpson(j, m) * simpson(k, m) * grid[size_t(2 * j * (n + 1) + 2 * k)];
    return sum / (9.0 * m * m);
  }

  // T and D by the lines (lineMoments in adaptive_count.h): the panels doubled as in lineRule until two
  // levels agree within `relative` of T, and D's within `relative` R T. The errors claimed: twice the
  // difference (lineRule accepts a difference within half the count's tolerance; a frame accepts the
  // summary's errors up to all of it), plus the quartics' share where lines take them (lineIntegral:
  // within kPiecesRelative of the value; of D's, within R times T's).
  bool lineMoments(const Corners& rc, const glm::dvec3& centre, double radius, double relative,
                   LineMoments& out) const {
    int axis;
    const bool smooth = lineAxis(rc, false, axis);
    thread_local std::vector<glm::dvec4> grid;
    grid.clear();
    const int first = firstPanels(smooth);
    glm::dvec4 coarse(0);
    for (int n = first; n <= kMaxPanels; n *= 2) {
      const glm::dvec4 fine = momentLines(axis, centre, n, grid);
      if (n == first) coarse = coarser(grid, n);
      const glm::dvec3 d(fine.y, fine.z, fine.w);
      const double t_err = std::abs(coarse.x - fine.x);
      const double d_err = glm::length(glm::dvec3(coarse.y, coarse.z, coarse.w) - d);
      if (t_err <= relative * std::abs(fine.x) && d_err <= relative * radius * std::abs(fine.x)) {
        out.t = fine.x;
        out.t_err = 2.0 * t_err + kPiecesRelative * std::abs(fine.x);
        out.d = d;
        out.d_err = 2.0 * d_err + kPiecesRelative * radius * std::abs(fine.x);
        out.subdivision = std::clamp(n / 2, 2, kMaxSubdivision);
        return true;
      }
      coarse = fine;
    }
    return false;
  }

  // The axis the lines run along: the steepest (steepestAxis), or, unless the cap may be reached, the first
  // one across which the line integrals are smooth (smoothAcross) if that one is not. True if smooth.
  bool lineAxis(const Corners& rc, bool capped, int& axis) const {
    axis = steepestAxis();
    if (capped) return false;
    if (smoothAcross(rc, axis)) return true;
    for (int a = 0; a < 3; ++a)
      if (smoothAcross(rc, a)) {
        axis = a;
        return true;
      }
    return false;
  }
  // The parametric axis along which the scalar changes most (its mean derivative over the cell).
  int steepestAxis() const {
    const auto& S = map_.s;
    const double du = std::abs(S[1] + 0.5 * (S[4] + S[5]) + 0.25 * S[7]);
    const double dv = std::abs(S[2] + 0.5 * (S[4] + S[6]) + 0.25 * S[7]);
    const double dw = std::abs(S[3] + 0.5 * (S[5] + S[6]) + 0.25 * S[7]);
    return du >= dv && du >= dw ? 0 : dv >= dw ? 1 : 2;
  }
  // True if the line integrals along parametric axis `axis` are smooth across the cube: the faces across
  // the axis hold no transfer-function point (their scalar ranges, bilinear on each face: the ranges of
  // their corners), so that a feature is crossed inside every line or by none, and where lines do
  // cross one, s changes along each by at least a quarter of the cell's range (ds/du is bilinear in the
  // other two coordinates: its extremes are the 4 edges' differences), so that no line runs along the
  // feature's level set and smooths its kink over a tiny width only.
  bool smoothAcross(const Corners& c, int axis) const {
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t k = 0; k < 8; ++k) {
      const int side = kCorner[k][axis];
      lo[side] = std::min(lo[side], c.s[k]);
      hi[side] = std::max(hi[side], c.s[k]);
    }
    if (tau_.segmentOver(std::min(lo[0], lo[1]), std::max(hi[0], hi[1]))) return true;  // no line crosses one
    for (int side = 0; side < 2; ++side)
      if (hi[side] > lo[side] && !tau_.segmentOver(lo[side], hi[side])) return false;
    double d_lo = INFINITY, d_hi = -INFINITY;
    for (size_t k = 0; k < 8; ++k)
      if (kCorner[k][axis] == 0) {
        // The corner across the axis from corner k.
        int o[3] = {kCorner[k][0], kCorner[k][1], kCorner[k][2]};
        o[axis] = 1;
        for (size_t m = 0; m < 8; ++m)
          if (kCorner[m][0] == o[0] && kCorner[m][1] == o[1] && kCorner[m][2] == o[2]) {
            d_lo = std::min(d_lo, c.s[m] - c.s[k]);
            d_hi = std::max(d_hi, c.s[m] - c.s[k]);
          }
      }
    const double margin = 0.25 * (hi_ - lo_);
    return d_lo >= margin || d_hi <= -margin;
  }
  // The panels the line rule starts from: 2 per axis where the line integrals are smooth; else 4, and
  // at least as many as the transfer function's narrowest piece inside the cell's range fits into that
  // range (a feature narrower than the panels is missed alike by two coarse grids, which then agree by
  // chance). Above kMaxPanels: the octants.
  int firstPanels(bool smooth) const {
    if (smooth) return 4;
    double narrowest = INFINITY;
    for (const OpticalDepthTable::Segment& seg : tau_.segments())
      if (seg.s1 > lo_ && seg.s0 < hi_ && std::isfinite(seg.s0) && std::isfinite(seg.s1))
        narrowest = std::min(narrowest, seg.s1 - seg.s0);
    int n = 8;
    while (n <= kMaxPanels && n * narrowest < hi_ - lo_) n *= 2;
    return n;
  }
  bool belowCap(const Corners& c) const { return tau_.maxOver(c.lo, c.hi) <= cap_lo_; }

  // A sub-cube's integral by the line rule, the sub-cube a hexahedron of its own (the trilinear map
  // restricted to it is the trilinear map of its corners), where the line integrals are smooth across
  // (lineAxis: else the rule's finer grids cost more than the octants), accepted within a quarter of
  // the sub-cube's share of the count's tolerance (relative, or its volume's of the absolute one).
  bool subLineRule(const Box& b, const Corners& c, double& value) const {
    CountDensity density = density_;
    density.bounds = nullptr;  // the sub-cube's own, in perspective
    const Counter sub(CellShape{CellType::Hexahedron, c.x, c.s, glm::dvec3(0)}, tau_, density, cap_lo_);
    int panels;
    return sub.lineRule(sub.corners({glm::dvec3(0), 1.0}), {kCountTolerance * b.h * b.h * b.h, 0.25, true, 8},
                        value, panels);
  }

 private:
  // `c`: the sub-cube's corners (their positions bound the ball the perspective expansion needs).
  const Samples& samples(const Box& b, const Corners& c, const GaussRule& rule) {
    Samples& q = rule.n == 2 ? s2_ : rule.n == 3 ? s3_ : s4_;
    if (q.count > 0 && sampled_p0_[rule.n - 2] == b.p0 && sampled_h_[rule.n - 2] == b.h) return q;
    sampled_p0_[rule.n - 2] = b.p0;
    sampled_h_[rule.n - 2] = b.h;
    q.count = 0;
    q.total = 0;
    const double h3 = b.h * b.h * b.h;
    // The weight 1/(A dt): one constant (orthographic); in perspective its first-order expansion about
    // the sub-cube's centre where the expansion's remainder (|H| r^2 / 2 over the ball around the
    // corners) is below 1e-5 of it, else its value at each point.
    double inv = density_.at(glm::dvec3(0)).inv_area_dt;
    glm::dvec3 gradient(0), centre(0);
    bool each_point = false;
    const bool constant = density_.constant();
    if (!constant) {
      centre = map_.position(CellMap::monomials(b.p0 + glm::dvec3(0.5 * b.h)));
      double radius = 0;
      for (const glm::dvec3& x : c.x) radius = std::max(radius, glm::length(x - centre));
      ViewDensity::Expansion e;
      if (density_.view->expand(density_.origin + centre, radius, e) &&
          0.5 * e.hessian * radius * radius <= 1e-5 * e.value) {
        inv = e.value;
        gradient = e.gradient;
      } else {
        each_point = true;
      }
    }
    // Along u, for fixed (v, w), the scalar and position are linear and det J quadratic in u: each
    // line of points costs one set of coefficients, each point a few multiply-adds.
    for (int j = 0; j < rule.n; ++j)
      for (int k = 0; k < rule.n; ++k) {
        const CellMap::Line l = map_.alongU(b.p0.y + b.h * rule.x[j], b.p0.z + b.h * rule.x[k]);
        const double s0 = l.s0, s1 = l.s1, j0 = l.j0, j1 = l.j1, j2 = l.j2;
        const glm::dvec3 x0 = l.x0, x1 = l.x1;
        const double wjk = rule.w[j] * rule.w[k] * h3;
        for (int i = 0; i < rule.n; ++i) {
          const double u = b.p0.x + b.h * rule.x[i];
          double weight = rule.w[i] * wjk * std::abs(j0 + u * (j1 + u * j2));
          if (constant) {
            weight *= inv;
          } else {
            const glm::dvec3 x = x0 + u * x1;
            weight *= each_point ? density_.at(x).inv_area_dt : inv + glm::dot(gradient, x - centre);
          }
          q.s[size_t(q.count)] = s0 + u * s1;
          q.w[size_t(q.count)] = weight;
          q.total += weight;
          ++q.count;
        }
      }
    return q;
  }

  // The fit of degree 2 or 4 over the part of the cell's range inside `piece`.
  const TauPolynomial& pieceFit(const OpticalDepthTable::Segment& piece, int degree) {
    for (const Fit& f : fits_)
      if (f.piece == &piece && f.degree == degree) return f.p;
    const double lo = std::max(lo_, piece.s0), hi = std::min(hi_, piece.s1);
    fits_.push_back({&piece, degree, fitTau(piece, lo, hi, degree)});
    return fits_.back().p;
  }

  struct Fit {
    const OpticalDepthTable::Segment* piece;
    int degree;
    TauPolynomial p;
  };

  const OpticalDepthTable& tau_;
  const CountDensity& density_;
  double cap_lo_;
  CellMap map_;
  std::array<CellMap, 3> axis_maps_;
  double lo_ = 0, hi_ = 0;
  bool depth_ok_ = true;
  double depth_lo_ = 0, depth_hi_ = 0;  // perspective: the cell's depth range
  std::vector<Fit> fits_;
  Samples s2_, s3_, s4_;
  glm::dvec3 sampled_p0_[3] = {glm::dvec3(-1), glm::dvec3(-1), glm::dvec3(-1)};
  double sampled_h_[3] = {0, 0, 0};
};

}  // namespace

bool lineMoments(const CellShape& cell, const OpticalDepthTable& tau, const glm::dvec3& centre, double radius,
                 double relative, LineMoments& out) {
  CountDensity one;  // the integrals without the view's density
  one.uniform = {1.0, INFINITY};
  const Counter counter(cell, tau, one, INFINITY);
  return counter.lineMoments(counter.corners({glm::dvec3(0), 1.0}), centre, radius, relative, out);
}

CellCount adaptiveCount(const CellShape& cell, const OpticalDepthTable& tau, const CountDensity& density,
                        double cap_lo) {
  Counter counter(cell, tau, density, cap_lo);
  const Box root{glm::dvec3(0), 1.0};
  const Corners rc = counter.corners(root);
  CellCount result;
  double value = 0;
  if (counter.smooth(root, rc, value)) {
    result.expected = std::max(value, 0.0);
    result.subdivision = 1;
    return result;
  }
  int panels = 0;
  if (counter.lineRule(rc, {kCountTolerance, 0.5, false, kMaxPanels}, value, panels)) {
    result.expected = std::max(value, 0.0);
    // The split exact sampling starts from (it refines it until its tetrahedra give N): half the rule's
    // Simpson panels per axis, 2 to kMaxSubdivision.
    result.subdivision = std::clamp(panels / 2, 2, kMaxSubdivision);
    result.line_rule = true;
    return result;
  }
  // Sub-cubes still across the feature, each with its split's integral, and the integral of the
  // others so far. A depth's error is measured sub-cube by sub-cube: the sum over the open sub-cubes of
  // |their children's integral - their own|. The change of the total alone let the sub-cubes' errors
  // cancel (the total of depths 1 and 2 agreed by chance on cells with a spike's surface inside: up to
  // 5 times the tolerance off, 1 in 35 of such cells).
  struct Open {
    Box box;
    double split;
  };
  thread_local std::vector<Open> across, next;
  across.assign(1, {root, counter.tetSplit(root, rc)});
  double settled = 0;
  size_t evaluated = 0;
  for (int depth = 1;; ++depth) {
    next.clear();
    double split = 0, change = 0;
    for (const Open& open : across) {
      const double h = 0.5 * open.box.h;
      double children = 0;
      for (const auto& o : kCorner) {
        const Box child{open.box.p0 + h * glm::dvec3(o[0], o[1], o[2]), h};
        const Corners c = counter.corners(child);
        // A polynomial of tau, the cap's rho_max, else lines (on a face where tau is singular, lines
        // across it are exact).
        if (counter.smooth(child, c, value) || counter.aboveCap(child, c, value) ||
            counter.subLineRule(child, c, value)) {
          settled += value;
          children += value;
        } else {
          const double v = counter.tetSplit(child, c);
          split += v;
          children += v;
          next.push_back({child, v});
        }
      }
      change += std::abs(children - open.split);
    }
    evaluated += 8 * across.size();
    const double n = settled + split;
    const bool agreed = depth >= 2 && change <= countTolerance(std::max(n, 0.0));
    if (agreed || next.empty() || depth == kMaxDepth || evaluated + 8 * next.size() > kMaxSubCubes) {
      result.expected = std::max(n, 0.0);
      result.subdivision = std::min(1 << depth, kMaxSubdivision);
      return result;
    }
    across.swap(next);
  }
}

}  // namespace tessera
