#include "compute/model/particle_count.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "compute/model/cell_geometry.h"
#include "compute/model/tet_integral.h"

namespace tessera {

namespace {

struct TetSum {
  double volume = 0, integral = 0;
  // Adds the tetrahedra of `type`'s split of the cell with corners x and values s.
  void add(CellType type, const glm::dvec3* x, const double* s, const PiecewiseLinear& g, double cap) {
    for (const geom::TetCorners& i : geom::tetDecomposition(type)) {
      const double v = geom::tetVolume(x[i[0]], x[i[1]], x[i[2]], x[i[3]]);
      if (!(v > 0)) continue;
      const double vals[4] = {s[i[0]], s[i[1]], s[i[2]], s[i[3]]};
      volume += v;
      integral += v * tetMean(vals, g, cap);
    }
  }
};

// Largest deviation of min(tau, cap) from its chord between lo and hi (at the knots and the cap
// crossings inside: the function is piecewise linear, so that is its maximum). A jump inside counts
// as its full height. Also returns the chord's end values.
double chordDeviation(const OpticalDepthTable& tau, const PiecewiseLinear& g, double lo, double hi,
                      double cap, double& glo, double& ghi) {
  glo = evaluateCapped(g, lo, cap);
  ghi = evaluateCapped(g, hi, cap);
  auto chord = [&](double s) { return glo + (s - lo) / (hi - lo) * (ghi - glo); };
  const auto ks = tau.knots();
  const auto vs = tau.values();
  double dev = 0;
  for (size_t k = tau.upper(lo); k < ks.size() && ks[k] < hi; ++k) {
    dev = std::max(dev, std::abs(std::min(vs[k], cap) - chord(ks[k])));
    if (k + 1 < ks.size() && ks[k + 1] == ks[k])
      dev = std::max(dev, std::abs(std::min(vs[k + 1], cap) - std::min(vs[k], cap)));
    // A crossing of the cap between knot k-1 (or lo) and knot k is a kink at value cap.
    const double s0 = k > 0 ? std::max(ks[k - 1], lo) : lo;
    const double t0 = tau(s0), t1 = vs[k];
    if ((t0 - cap) * (t1 - cap) < 0) {
      const double sc = s0 + (cap - t0) / (t1 - t0) * (ks[k] - s0);
      dev = std::max(dev, std::abs(cap - chord(sc)));
    }
  }
  // Crossing in the last piece (last knot inside .. hi).
  const size_t last = tau.upper(hi);
  const double s0 = last > 0 ? std::max(ks[last - 1], lo) : lo;
  const double t0 = tau(s0), t1 = tau(hi);
  if ((t0 - cap) * (t1 - cap) < 0 && t1 != t0) {
    const double sc = s0 + (cap - t0) / (t1 - t0) * (hi - s0);
    dev = std::max(dev, std::abs(cap - chord(sc)));
  }
  return dev;
}

// Volume mean of s over the cell by the volume rule (cell_geometry.h).
double meanScalar(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values) {
  double sum = 0, wsum = 0;
  for (const geom::QuadraturePoint& q : geom::volumeRule(type)) {
    const double j = q.weight * glm::determinant(geom::jacobian(type, nodes, q.p));
    sum += j * geom::interpolate(type, values, q.p);
    wsum += j;
  }
  return wsum > 0 ? sum / wsum : 0.0;
}

// Mean of min(g(s), cap) over a hexahedron from the 6-tetrahedron split of k^3 parametric sub-cells
// (trilinear positions and values at the sub-cell corners).
double hexMean(std::span<const glm::dvec3> nodes, std::span<const double> values, int k,
               const PiecewiseLinear& g, double cap) {
  constexpr int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  TetSum sum;
  glm::dvec3 x[8];
  double s[8];
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b)
      for (int c = 0; c < k; ++c) {
        for (int i = 0; i < 8; ++i) {
          const glm::dvec3 p((a + corner[i][0]) / double(k), (b + corner[i][1]) / double(k),
                             (c + corner[i][2]) / double(k));
          x[i] = geom::toPhysical(CellType::Hexahedron, nodes, p);
          s[i] = geom::interpolate(CellType::Hexahedron, values, p);
        }
        sum.add(CellType::Hexahedron, x, s, g, cap);
      }
  return sum.volume > 0 ? sum.integral / sum.volume : 0.0;
}

}  // namespace

double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, const OpticalDepthTable& tau, const DensityParams& density) {
  const double mean_scalar = type == CellType::Tetra ? 0.25 * (values[0] + values[1] + values[2] + values[3])
                                                     : meanScalar(type, nodes, values);
  return expectedParticleCount(type, nodes, values, volume, mean_scalar, tau, density);
}

double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, double mean_scalar, const OpticalDepthTable& tau,
                             const DensityParams& density) {
  const PiecewiseLinear g{tau.knots(), tau.values()};
  const double cap = density.tau_cap;
  const double per_depth =
      1.0 / (density.cross_section * density.dt);  // particles per unit volume per unit tau
  const int n = nodeCount(type);
  double lo = values[0], hi = values[0];
  for (int i = 1; i < n; ++i) {
    lo = std::min(lo, values[i]);
    hi = std::max(hi, values[i]);
  }
  if (type == CellType::Tetra) return volume * tetMean(values.data(), g, cap) * per_depth;
  if (!(hi > lo)) return volume * evaluateCapped(g, lo, cap) * per_depth;
  // If min(tau, cap) is within `dev` of its chord on [lo, hi], E[g(s)] is within dev of the chord at
  // E[s] (the chord is linear, so its mean is exact): use that when the error is negligible in particles.
  double glo, ghi;
  const double dev = chordDeviation(tau, g, lo, hi, cap, glo, ghi);
  const double linear = std::max(0.0, glo + (mean_scalar - lo) / (hi - lo) * (ghi - glo));
  const double to_particles = volume * per_depth;
  if (dev * to_particles <= std::max(kCountTolerance, kRelativeCountTolerance * linear * to_particles))
    return linear * to_particles;
  if (type == CellType::Hexahedron) {
    // Piecewise-linear approximations on k^3 sub-hexahedra converge as 1/k^2: refine k = 1, 2, 4, 8
    // until two levels agree, then extrapolate (Richardson). Smooth data stops at k = 2.
    double prev = hexMean(nodes, values, 1, g, cap);
    double mean = prev;
    for (int k = 2; k <= kMaxHexSubdivision; k *= 2) {
      mean = hexMean(nodes, values, k, g, cap);
      const double change = std::abs(mean - prev) * to_particles;
      if (change <= std::max(kCountTolerance, kRelativeCountTolerance * mean * to_particles))
        return mean * to_particles;
      const double extrapolated = (4.0 * mean - prev) / 3.0;
      prev = mean;
      mean = extrapolated;
    }
    return std::max(mean, 0.0) * to_particles;
  }
  TetSum sum;  // wedges and pyramids
  sum.add(type, nodes.data(), values.data(), g, cap);
  if (!(sum.volume > 0)) return 0.0;
  return (sum.integral / sum.volume) * to_particles;
}

}  // namespace tessera
