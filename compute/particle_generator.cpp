#include "compute/particle_generator.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "compute/cell_sampler.h"
#include "compute/density.h"
#include "compute/tet_integral.h"

namespace tessera {

void GenerationStats::add(const GenerationStats& o) {
  cells += o.cells;
  cells_empty += o.cells_empty;
  cells_invalid += o.cells_invalid;
  cells_nonfinite += o.cells_nonfinite;
  cells_culled += o.cells_culled;
  particles += o.particles;
  particles_given_up += o.particles_given_up;
  bound_exceeded += o.bound_exceeded;
  expected_particles += o.expected_particles;
}

ParticleGenerator::ParticleGenerator(const OpticalDepthTable& tau, const View& view, const GeneratorSettings& settings)
    : tau_(tau), view_(view), settings_(settings) {}

namespace {

// Parametric points where |det J| is evaluated to bound it: corners, edge and face midpoints, centre.
double jacobianBound(CellType type, std::span<const glm::dvec3> nodes) {
  double m = 0;
  for (int a = 0; a <= 2; ++a)
    for (int b = 0; b <= 2; ++b)
      for (int c = 0; c <= 2; ++c) {
        glm::dvec3 p(a * 0.5, b * 0.5, c * 0.5);
        if (type == CellType::Wedge && p.x + p.y > 1.0) continue;
        m = std::max(m, std::abs(glm::determinant(geom::jacobian(type, nodes, p))));
      }
  // det J of a trilinear map is a polynomial that can peak between these points: keep a margin (an
  // underestimate only biases the rare samples above it, which are counted in bound_exceeded).
  return 1.25 * m;
}

}  // namespace

bool ParticleGenerator::plan(const Partition& part, size_t cell, CellRandom& rng, CellPlan& p,
                             GenerationStats& stats) const {
  ++stats.cells;
  p.type = part.types[cell];
  const auto ids = part.cellNodes(cell);
  p.n = int(ids.size());
  double lo = INFINITY, hi = -INFINITY;
  bool finite = true;
  for (int i = 0; i < p.n; ++i) {
    p.nodes[i] = part.points[ids[i]];
    p.values[i] = part.scalars[ids[i]];
    finite = finite && std::isfinite(p.values[i]);
    lo = std::min(lo, p.values[i]);
    hi = std::max(hi, p.values[i]);
  }
  if (!finite) {
    ++stats.cells_nonfinite;
    return false;
  }
  // Cells whose scalar range maps to zero opacity produce no work (DESIGN.md section 9).
  if (tau_.zeroOver(lo, hi)) {
    ++stats.cells_empty;
    return false;
  }
  const std::span<const glm::dvec3> nodes(p.nodes.data(), p.n);
  const std::span<const double> values(p.values.data(), p.n);
  if (!geom::isValid(p.type, nodes)) {
    ++stats.cells_invalid;
    return false;
  }
  // View culling: every node behind the near plane, or all on one side outside the canvas.
  bool behind = true, left = true, right = true, above = true, below = true;
  glm::dvec3 centroid(0);
  for (int i = 0; i < p.n; ++i) {
    centroid += p.nodes[i];
    double px, py, depth;
    if (!view_.project(p.nodes[i], px, py, depth)) {
      left = right = above = below = false;
      continue;
    }
    behind = false;
    left = left && px < 0;
    right = right && px >= view_.width();
    above = above && py < 0;
    below = below && py >= view_.height();
  }
  if (behind || left || right || above || below) {
    ++stats.cells_culled;
    return false;
  }
  centroid /= double(p.n);
  const double volume = geom::volume(p.type, nodes);
  if (!(volume > 0)) {
    ++stats.cells_invalid;
    return false;
  }

  // Eqs. 5-7 at this cell's depth: l is the object-space length of one pixel there.
  const double depth = std::max(view_.depthOf(centroid), view_.nearDistance());
  const double l = view_.pixelLength(depth);
  const double radius = particleRadius(l, settings_.level);
  DensityParams dp;
  dp.cross_section = particleCrossSection(l, settings_.level);
  dp.dt = settings_.dt;
  dp.tau_cap = dp.cross_section * maxDensity(radius) * settings_.dt;
  const double expected = expectedParticleCount(p.type, nodes, values, volume, tau_, dp);
  stats.expected_particles += expected;
  p.count = roundStochastically(expected, rng.uniform());  // eq. 9: the cell's first random number
  if (p.count == 0) return false;
  p.tau_cap = dp.tau_cap;
  const double g_max = std::min(tau_.maxOver(lo, hi), dp.tau_cap);
  const double j_max = hasConstantJacobian(p.type) ? 1.0 : jacobianBound(p.type, nodes);
  p.accept_max = g_max * j_max;
  return p.accept_max > 0;
}

bool ParticleGenerator::draw(const CellPlan& p, CellRandom& rng, Particle& out, GenerationStats& stats) const {
  const std::span<const glm::dvec3> nodes(p.nodes.data(), p.n);
  const std::span<const double> values(p.values.data(), p.n);
  const PiecewiseLinear g{tau_.knots(), tau_.values()};
  const bool constant_j = hasConstantJacobian(p.type);
  for (uint32_t attempt = 0; attempt < settings_.max_attempts_per_particle; ++attempt) {
    const glm::dvec3 q = sampleParametric(p.type, rng);
    const double u = rng.uniform();
    const double s = geom::interpolate(p.type, values, q);
    double weight = evaluateCapped(g, s, p.tau_cap);
    if (!constant_j) weight *= std::abs(glm::determinant(geom::jacobian(p.type, nodes, q)));
    if (u * p.accept_max < weight) {
      if (weight > p.accept_max) ++stats.bound_exceeded;
      out.position = geom::toPhysical(p.type, nodes, q);
      out.scalar = s;
      ++stats.particles;
      return true;
    }
  }
  ++stats.particles_given_up;
  return false;
}

}  // namespace tessera
