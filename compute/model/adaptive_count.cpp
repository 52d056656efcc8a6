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
#include "compute/model/tau_pieces.h"
#include "compute/model/tau_polynomial.h"

namespace tessera {

namespace {

// Sub-cubes of 1/16 of the parametric edge at most (the uniform split stops at 1/8: only the feature's
// sub-cubes reach this depth, so it costs about what that split's finest level did).
constexpr int kMaxDepth = 4;
// A sub-cube integrated with a polynomial is within this fraction of its integral, or within its
// volume's share of kAbsoluteShare particles: together at most a fifth of the count's tolerance.
constexpr double kFitShare = 2e-4;
constexpr double kAbsoluteShare = 0.1 * kCountTolerance;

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
      depth_ok_ = b.depth_hi <= kGaussDepthRatio * b.depth_lo;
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
      if (!(db.depth_hi <= kGaussDepthRatio * db.depth_lo)) return false;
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
    // The exact volume: the 2-point rule integrates det J (degree 2 per axis) exactly.
    double volume = 0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const glm::dvec3 p = b.p0 + b.h * glm::dvec3(kGauss2.x[i], kGauss2.x[j], kGauss2.x[k]);
          volume += 0.125 * std::abs(map_.jacobian(p));
        }
    return sum * (volume * b.h * b.h * b.h / tet_volume);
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
    const auto& X = map_.x;
    const auto& S = map_.s;
    for (int j = 0; j < rule.n; ++j)
      for (int k = 0; k < rule.n; ++k) {
        const double v = b.p0.y + b.h * rule.x[j], w = b.p0.z + b.h * rule.x[k], vw = v * w;
        const double s0 = S[0] + v * S[2] + w * S[3] + vw * S[6], s1 = S[1] + v * S[4] + w * S[5] + vw * S[7];
        const glm::dvec3 x0 = X[0] + v * X[2] + w * X[3] + vw * X[6],
                         x1 = X[1] + v * X[4] + w * X[5] + vw * X[7];
        // dx/du is x1; dx/dv = a0 + u a1 and dx/dw = c0 + u c1.
        const glm::dvec3 a0 = X[2] + w * X[6], a1 = X[4] + w * X[7];
        const glm::dvec3 c0 = X[3] + v * X[6], c1 = X[5] + v * X[7];
        const double j0 = glm::dot(x1, glm::cross(a0, c0));
        const double j1 = glm::dot(x1, glm::cross(a0, c1) + glm::cross(a1, c0));
        const double j2 = glm::dot(x1, glm::cross(a1, c1));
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
  double lo_ = 0, hi_ = 0;
  bool depth_ok_ = true;
  std::vector<Fit> fits_;
  Samples s2_, s3_, s4_;
  glm::dvec3 sampled_p0_[3] = {glm::dvec3(-1), glm::dvec3(-1), glm::dvec3(-1)};
  double sampled_h_[3] = {0, 0, 0};
};

}  // namespace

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
  // Sub-cubes still across the feature, and the integral of the others so far.
  thread_local std::vector<Box> across, next;
  across.assign(1, root);
  double settled = 0;
  double previous = counter.tetSplit(root, rc);
  for (int depth = 1; depth <= kMaxDepth; ++depth) {
    next.clear();
    double split = 0;
    for (const Box& b : across) {
      const double h = 0.5 * b.h;
      for (const auto& o : kCorner) {
        const Box child{b.p0 + h * glm::dvec3(o[0], o[1], o[2]), h};
        const Corners c = counter.corners(child);
        if (counter.smooth(child, c, value)) {
          settled += value;
        } else {
          split += counter.tetSplit(child, c);
          next.push_back(child);
        }
      }
    }
    const double n = settled + split;
    if (std::abs(n - previous) <= countTolerance(std::max(n, 0.0)) || next.empty()) {
      result.expected = std::max(n, 0.0);
      result.subdivision = std::min(1 << depth, kMaxSubdivision);
      return result;
    }
    previous = n;
    across.swap(next);
  }
  result.expected = std::max(previous, 0.0);
  result.subdivision = kMaxSubdivision;
  return result;
}

}  // namespace tessera
