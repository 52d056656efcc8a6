#include "compute/model/particle_count.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "compute/model/adaptive_count.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/cell_subdivision.h"
#include "compute/model/poisson.h"
#include "compute/model/tau_pieces.h"
#include "compute/model/tet_integral.h"

namespace tessera {

uint64_t drawCount(CountMode mode, double expected, CellRandom& rng) {
  switch (mode) {
    case CountMode::Poisson:
      return drawPoisson(expected, rng);
    case CountMode::Paper:
      return roundStochastically(expected, rng.uniform());
  }
  return 0;
}

namespace {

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

// N from the level-k split: sum over the straight tetrahedra of volume x 1/(A dt) x E[min(tau, cap)]
// with the density at each centroid, rescaled to the cell's exact volume (faces that are not planar
// make the tetrahedra's union differ from the cell by O(1/k^2)).
double splitCount(const CellShape& cell, double volume, const OpticalDepthTable& tau,
                  const CountDensity& density, int k) {
  double sum = 0, tet_volume = 0;
  forEachSubTet(cell.type, cell.nodes, cell.values, k, [&](const SubTet& t) {
    const double v = geom::tetVolume(t.x[0], t.x[1], t.x[2], t.x[3]);
    if (!(v > 0)) return;
    const PointDensity d = density.at(0.25 * (t.x[0] + t.x[1] + t.x[2] + t.x[3]));
    tet_volume += v;
    sum += v * d.inv_area_dt * cappedTetMean(tau, t.s.data(), d.cap());
  });
  return tet_volume > 0 ? sum * (volume / tet_volume) : 0.0;
}

// Levels k = 1, 2, 4, 8 until two agree within tolerance; piecewise-linear approximations converge
// as 1/k^2, so between levels the finer one is extrapolated (Richardson) for the next comparison.
CellCount refine(const CellShape& cell, double volume, const OpticalDepthTable& tau,
                 const CountDensity& density) {
  double prev = splitCount(cell, volume, tau, density, 1);
  double n = prev;
  for (int k = 2; k <= kMaxSubdivision; k *= 2) {
    n = splitCount(cell, volume, tau, density, k);
    if (std::abs(n - prev) <= countTolerance(n)) return {std::max(n, 0.0), k, 0};
    const double extrapolated = (4.0 * n - prev) / 3.0;
    prev = n;
    n = extrapolated;
  }
  return {std::max(n, 0.0), kMaxSubdivision, 0};
}

CellCount countWith(const CellShape& cell, const CellMoments& m, const OpticalDepthTable& tau,
                    const CountDensity& density, bool refined) {
  const PiecewiseLinear g{tau.knots(), tau.values()};
  const int n = nodeCount(cell.type);
  double lo = cell.values[0], hi = cell.values[0];
  for (int i = 1; i < n; ++i) {
    lo = std::min(lo, cell.values[size_t(i)]);
    hi = std::max(hi, cell.values[size_t(i)]);
  }
  const double tau_max = tau.maxOver(lo, hi);
  CellCount result;

  if (!density.view || density.view->uniform()) {
    // One density everywhere: cap and 1/(A dt) are constants.
    const PointDensity d = density.view ? density.view->at(cell.origin) : density.uniform;
    const double cap = d.cap(), to_particles = m.volume * d.inv_area_dt;
    result.clamp_ratio = tau_max / cap;
    if (cell.type == CellType::Tetra) {
      result.expected = to_particles * cappedTetMean(tau, cell.values.data(), cap);
      return result;
    }
    if (!(hi > lo)) {
      result.expected = to_particles * evaluateCapped(g, lo, cap);
      if (!refined) return result;
    }
    if (!refined && hi > lo) {
      // If min(tau, cap) is within `dev` of its chord on [lo, hi], E[g(s)] is within dev of the
      // chord at E[s] (the chord is linear, so its mean is exact): use that when the error is
      // negligible in particles.
      double glo, ghi;
      const double dev = chordDeviation(tau, g, lo, hi, cap, glo, ghi);
      const double linear = std::max(0.0, glo + (m.mean_scalar - lo) / (hi - lo) * (ghi - glo));
      if (dev * to_particles <= countTolerance(linear * to_particles)) {
        result.expected = linear * to_particles;
        return result;
      }
    }
    const CellCount r = refined || cell.type == CellType::Wedge ? refine(cell, m.volume, tau, density)
                                                                : adaptiveCount(cell, tau, density, cap);
    result.expected = r.expected;
    result.subdivision = r.subdivision;
    result.line_rule = r.line_rule;
    return result;
  }

  // Perspective: bounds of the density over the cell (inside the convex hull of its nodes).
  DensityBounds b;
  if (density.bounds) {
    b = *density.bounds;
  } else {
    std::array<glm::dvec3, geom::kMaxNodes> corners;
    for (int i = 0; i < n; ++i) corners[size_t(i)] = cell.origin + cell.nodes[size_t(i)];
    b = density.view->over(std::span<const glm::dvec3>(corners.data(), size_t(n)));
  }
  result.clamp_ratio = tau_max / b.cap_lo;
  const bool never_clamped = tau_max <= b.cap_lo;
  if (!refined && gaussDepthOk(b, density.view->nearDistance())) {
    // Small depth range: the volume rule integrates the smooth perspective factors (z^-2, z^-3)
    // against the polynomial field and Jacobian to well within tolerance.
    auto rule = [&](auto&& f) {
      double sum = 0;
      for (int q = 0; q < m.count; ++q) sum += m.points[size_t(q)].weight * f(m.points[size_t(q)]);
      return sum;
    };
    if (tau.minOver(lo, hi) >= b.cap_hi) {
      // Fully clamped: rho = rho_max everywhere.
      result.expected = rule([&](const CellMoments::Point& p) { return density.at(p.x).rho_max; });
      return result;
    }
    if (never_clamped && hi > lo) {
      // rho = tau(s) / (A dt). Split tau into its chord over [lo, hi] and the remainder r (|r| <= dev):
      // the chord's product with 1/(A dt) is integrated by the rule; r's integral times the mean of
      // 1/(A dt) has an error |integral of r (1/(A dt) - mean)| <= V dev max |1/(A dt) - mean|.
      double glo, ghi;
      const double dev = chordDeviation(tau, g, lo, hi, INFINITY, glo, ghi);
      const double slope = (ghi - glo) / (hi - lo);
      double inv_integral = 0, linear = 0;
      for (int q = 0; q < m.count; ++q) {
        const CellMoments::Point& p = m.points[size_t(q)];
        const double w = p.weight * density.at(p.x).inv_area_dt;
        inv_integral += w;
        linear += w * (glo + (p.s - lo) * slope);
      }
      if (dev * inv_integral <= countTolerance(linear)) {
        result.expected = std::max(0.0, linear);
        return result;
      }
      if (cell.type == CellType::Tetra) {
        // The tetrahedron's remainder mean is exact (tetMean of tau minus the chord at the mean s).
        const double inv_mean = inv_integral / m.volume;
        const double remainder =
            cappedTetMean(tau, cell.values.data(), INFINITY) - (glo + (m.mean_scalar - lo) * slope);
        const double n_tet = linear + inv_integral * remainder;
        const double spread = std::max(b.inv_hi - inv_mean, inv_mean - b.inv_lo);
        if (m.volume * dev * spread <= countTolerance(n_tet)) {
          result.expected = std::max(0.0, n_tet);
          return result;
        }
      }
    }
  }
  const CellCount r = refined || cell.type == CellType::Tetra || cell.type == CellType::Wedge
                          ? refine(cell, m.volume, tau, density)
                          : adaptiveCount(cell, tau, density, b.cap_lo);
  result.expected = r.expected;
  result.subdivision = r.subdivision;
  result.line_rule = r.line_rule;
  return result;
}

}  // namespace

CellMoments cellMoments(const CellShape& cell) {
  CellMoments m;
  if (cell.type == CellType::Tetra) {
    // The 4-point degree-2 rule: the volume rule's single point would ignore the perspective factor's
    // variation. The volume and mean are exact.
    const glm::dvec3 a = cell.nodes[0], b = cell.nodes[1], c = cell.nodes[2], d = cell.nodes[3];
    m.volume = geom::tetVolume(a, b, c, d);
    m.mean_scalar = 0.25 * (cell.values[0] + cell.values[1] + cell.values[2] + cell.values[3]);
    const double p = 0.5854101966249685, q = 0.1381966011250105;
    const glm::dvec3 x[4] = {a, b, c, d};
    for (int i = 0; i < 4; ++i) {
      glm::dvec3 pos(0);
      double s = 0;
      for (int j = 0; j < 4; ++j) {
        const double w = i == j ? p : q;
        pos += w * x[j];
        s += w * cell.values[size_t(j)];
      }
      m.points[size_t(i)] = {pos, 0.25 * m.volume, s};
    }
    m.count = 4;
    return m;
  }
  const auto rule = geom::volumeRule(cell.type);
  double scalar_sum = 0;
  for (size_t k = 0; k < rule.size(); ++k) {
    const double w = rule[k].weight * geom::jacobianDeterminant(cell.type, cell.nodes, rule[k].p);
    const double s = geom::interpolate(cell.type, cell.values, rule[k].p);
    m.points[k] = {geom::toPhysical(cell.type, cell.nodes, rule[k].p), w, s};
    m.volume += w;
    scalar_sum += w * s;
  }
  m.count = int(rule.size());
  m.mean_scalar = m.volume > 0 ? scalar_sum / m.volume : 0.0;
  return m;
}

CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const ViewDensity& density, bool refined) {
  CountDensity source;
  source.view = &density;
  source.origin = cell.origin;
  return countWith(cell, moments, tau, source, refined);
}

CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const ViewDensity& density, const DensityBounds& bounds, bool refined) {
  CountDensity source;
  source.view = &density;
  source.origin = cell.origin;
  source.bounds = &bounds;
  return countWith(cell, moments, tau, source, refined);
}

CellCount countParticles(const CellShape& cell, const CellMoments& moments, const OpticalDepthTable& tau,
                         const PointDensity& density, bool refined) {
  CountDensity source;
  source.uniform = density;
  return countWith(cell, moments, tau, source, refined);
}

double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, const OpticalDepthTable& tau, const DensityParams& density) {
  // Relative to the first node, as the generator works.
  std::array<glm::dvec3, geom::kMaxNodes> local;
  const int n = nodeCount(type);
  for (int i = 0; i < n; ++i) local[size_t(i)] = nodes[size_t(i)] - nodes[0];
  CellShape cell{type, std::span<const glm::dvec3>(local.data(), size_t(n)), values, nodes[0]};
  CellMoments m = cellMoments(cell);
  m.volume = volume;
  return countParticles(cell, m, tau, density.point()).expected;
}

}  // namespace tessera
