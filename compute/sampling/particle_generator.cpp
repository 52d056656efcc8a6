#include "compute/sampling/particle_generator.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/glm.hpp>

#include "compute/model/density.h"
#include "compute/model/tet_integral.h"
#include "compute/sampling/cell_sampler.h"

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

ParticleGenerator::ParticleGenerator(const OpticalDepthTable& tau, const View& view,
                                     const GeneratorSettings& settings)
    : tau_(tau), view_(view), settings_(settings) {}

namespace {

// The rejection test: accept the candidate (x, s) with probability weight / bound (u uniform).
bool accept(double u, double weight, double bound, const glm::dvec3& x, double s, Particle& out,
            GenerationStats& stats) {
  if (!(u * bound < weight)) return false;
  if (weight > bound) ++stats.bound_exceeded;  // the bound was an underestimate here
  out.position = x;
  out.scalar = s;
  ++stats.particles;
  return true;
}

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

DensityParams ParticleGenerator::densityAt(const glm::dvec3& x) const {
  // Eqs. 5-7 at x: the particle radius from the pixel length l at x's depth, the cross-section from
  // the pixel's footprint across the ray (View::pixelFootprint), one sub-pixel of it.
  const double l = view_.pixelLength(std::max(view_.depthOf(x), view_.nearDistance()));
  DensityParams dp;
  dp.cross_section = view_.pixelFootprint(x) / (double(settings_.level) * settings_.level);
  dp.dt = settings_.dt;
  dp.tau_cap = dp.cross_section * maxDensity(particleRadius(l, settings_.level)) * settings_.dt;
  return dp;
}

namespace {

// Refinement depth bound of the near-eye split: at most 8^5 pieces per tetrahedron of the cell.
constexpr int kMaxSplitDepth = 5;

struct Tet {
  std::array<glm::dvec3, 4> x;
  std::array<double, 4> s;
};

// Bey's red refinement of a tetrahedron into 8 children of equal volume (edge midpoints).
void refineTet(const Tet& t, Tet out[8]) {
  glm::dvec3 m[4][4];
  double ms[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      m[i][j] = m[j][i] = 0.5 * (t.x[i] + t.x[j]);
      ms[i][j] = ms[j][i] = 0.5 * (t.s[i] + t.s[j]);
    }
  auto mk = [&](int k, std::array<int, 4> a, std::array<int, 4> b) {
    // Vertex v is corner a[v] if b[v] < 0, otherwise the midpoint of edge (a[v], b[v]).
    for (int v = 0; v < 4; ++v) {
      out[k].x[v] = b[v] < 0 ? t.x[a[v]] : m[a[v]][b[v]];
      out[k].s[v] = b[v] < 0 ? t.s[a[v]] : ms[a[v]][b[v]];
    }
  };
  mk(0, {0, 0, 0, 0}, {-1, 1, 2, 3});
  mk(1, {0, 1, 1, 1}, {1, -1, 2, 3});
  mk(2, {0, 1, 2, 2}, {2, 2, -1, 3});
  mk(3, {0, 1, 2, 3}, {3, 3, 3, -1});
  // The inner octahedron, cut along its diagonal m02-m13.
  mk(4, {0, 0, 0, 1}, {1, 2, 3, 3});
  mk(5, {0, 0, 1, 1}, {1, 2, 2, 3});
  mk(6, {0, 0, 1, 2}, {2, 3, 3, 3});
  mk(7, {0, 1, 1, 2}, {2, 2, 3, 3});
}

}  // namespace

void ParticleGenerator::planSplit(CellPlan& p, CellRandom& rng, GenerationStats& stats) const {
  p.split = true;
  p.pieces.clear();
  const PiecewiseLinear g{tau_.knots(), tau_.values()};
  const double near = view_.nearDistance();
  std::vector<std::pair<Tet, int>> stack;
  for (const geom::TetCorners& corners : geom::tetDecomposition(p.type)) {
    Tet tet;
    for (int v = 0; v < 4; ++v) {
      tet.x[size_t(v)] = p.nodes[size_t(corners[size_t(v)])];
      tet.s[size_t(v)] = p.values[size_t(corners[size_t(v)])];
    }
    stack.push_back({tet, 0});
  }
  // Depth-first in a fixed order, so the pieces (and their random numbers) are always the same.
  double expected = 0;
  while (!stack.empty()) {
    auto [tet, level] = stack.back();
    stack.pop_back();
    double zmin = INFINITY, zmax = -INFINITY;
    for (const auto& x : tet.x) {
      const double z = view_.depthOf(x);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    // Pieces outside the view produce nothing visible: near the eye they would hold most particles.
    if (view_.outsideFrustum(tet.x)) continue;
    if (level < kMaxSplitDepth && zmax > kPieceDepthRatio * std::max(zmin, near)) {
      Tet children[8];
      refineTet(tet, children);
      for (int c = 7; c >= 0; --c) stack.push_back({children[c], level + 1});
      continue;
    }
    const double volume = geom::tetVolume(tet.x[0], tet.x[1], tet.x[2], tet.x[3]);
    if (!(volume > 0)) continue;
    const glm::dvec3 centroid = 0.25 * (tet.x[0] + tet.x[1] + tet.x[2] + tet.x[3]);
    const DensityParams dp = densityAt(centroid);
    const double footprint_c = view_.pixelFootprint(centroid);
    // Mean over the piece of the cross-section ratio A(x_c) / A(x) by the 5-point rule (exact for cubics).
    auto weight = [&](const glm::dvec3& x) { return footprint_c / view_.pixelFootprint(x); };
    double w_mean = -0.8 * weight(centroid);
    for (int v = 0; v < 4; ++v) w_mean += 0.45 * weight(tet.x[size_t(v)] / 3.0 + centroid * (2.0 / 3.0));
    w_mean = std::max(w_mean, 0.0);
    const double n = volume * tetMean(tet.s.data(), g, dp.tau_cap) * w_mean / (dp.cross_section * dp.dt);
    expected += n;
    TetPiece piece;
    piece.x = tet.x;
    piece.s = tet.s;
    piece.count = roundStochastically(n, rng.uniform());
    if (piece.count == 0) continue;
    const double lo = std::min({tet.s[0], tet.s[1], tet.s[2], tet.s[3]});
    const double hi = std::max({tet.s[0], tet.s[1], tet.s[2], tet.s[3]});
    piece.tau_cap = dp.tau_cap;
    piece.footprint_center = footprint_c;
    double w_max = 0;
    for (const auto& x : tet.x) w_max = std::max(w_max, weight(x));
    w_max *= kWeightMargin;
    piece.accept_max = std::min(tau_.maxOver(lo, hi), dp.tau_cap) * w_max;
    if (piece.accept_max > 0) p.pieces.push_back(piece);
  }
  stats.expected_particles += expected;
  if (p.pieces.empty()) p.split = false;
}

bool ParticleGenerator::drawInPiece(const TetPiece& piece, CellRandom& rng, Particle& out,
                                    GenerationStats& stats) const {
  const PiecewiseLinear g{tau_.knots(), tau_.values()};
  for (uint32_t attempt = 0; attempt < settings_.max_attempts_per_particle; ++attempt) {
    const glm::dvec3 q = sampleParametric(CellType::Tetra, rng);
    const double u = rng.uniform();
    const double w0 = 1.0 - q.x - q.y - q.z;
    const double s = w0 * piece.s[0] + q.x * piece.s[1] + q.y * piece.s[2] + q.z * piece.s[3];
    const glm::dvec3 x = w0 * piece.x[0] + q.x * piece.x[1] + q.y * piece.x[2] + q.z * piece.x[3];
    const double w = piece.footprint_center / view_.pixelFootprint(x);
    const double weight = evaluateCapped(g, s, piece.tau_cap) * w;
    if (accept(u, weight, piece.accept_max, x, s, out, stats)) return true;
  }
  ++stats.particles_given_up;
  return false;
}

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
  if (view_.outsideFrustum(std::span<const glm::dvec3>(p.nodes.data(), size_t(p.n)))) {
    ++stats.cells_culled;
    return false;
  }
  glm::dvec3 centroid(0);
  for (int i = 0; i < p.n; ++i) centroid += p.nodes[i];
  centroid /= double(p.n);
  // One pass of the volume rule (cell_geometry.h) gives the volume, the volume mean of the scalar
  // (used by eq. 8 when the density is linear in s) and the quadrature points for the footprint weight.
  // Jacobians from node-0-relative positions keep tiny cells far from the origin accurate.
  std::array<glm::dvec3, geom::kMaxNodes> local{};
  for (int i = 0; i < p.n; ++i) local[size_t(i)] = p.nodes[size_t(i)] - p.nodes[0];
  const std::span<const glm::dvec3> local_nodes(local.data(), size_t(p.n));
  const auto rule = geom::volumeRule(p.type);
  std::array<double, 8> det_w{};
  std::array<glm::dvec3, 8> rule_x{};
  double volume = 0, scalar_sum = 0;
  for (size_t k = 0; k < rule.size(); ++k) {
    det_w[k] = rule[k].weight * glm::determinant(geom::jacobian(p.type, local_nodes, rule[k].p));
    rule_x[k] = p.nodes[0] + geom::toPhysical(p.type, local_nodes, rule[k].p);
    volume += det_w[k];
    scalar_sum += det_w[k] * geom::interpolate(p.type, values, rule[k].p);
  }
  if (!(volume > 0)) {
    ++stats.cells_invalid;
    return false;
  }

  // A cell spanning a wide range of depths (near the eye) is split into pieces with their own pixel lengths.
  if (!view_.orthographic()) {
    double zmin = INFINITY, zmax = -INFINITY;
    for (int i = 0; i < p.n; ++i) {
      const double z = view_.depthOf(p.nodes[i]);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    if (zmax > kDepthRatio * std::max(zmin, view_.nearDistance())) {
      planSplit(p, rng, stats);
      return p.split;
    }
  }
  // Eqs. 5-7 at this cell's centroid: l is the object-space length of one pixel there. Inside the
  // cell the cross-section varies as A(x) (View::pixelFootprint): the weight A(x_c) / A(x) corrects
  // the count (by its volume mean) and the sampling (in the rejection test).
  const DensityParams dp = densityAt(centroid);
  p.footprint_center = view_.pixelFootprint(centroid);
  double w_mean = 1.0, w_max = 1.0;
  p.weighted = !view_.orthographic();
  if (p.weighted) {
    double sum = 0;
    w_max = 0;
    if (p.type == CellType::Tetra) {
      // The 4-point degree-2 rule (the volume rule's single point would ignore the variation).
      const double a = 0.5854101966249685, b = 0.1381966011250105;
      for (const glm::dvec3 q :
           {glm::dvec3(b, b, b), glm::dvec3(a, b, b), glm::dvec3(b, a, b), glm::dvec3(b, b, a)})
        sum += 0.25 * volume * p.footprint_center / view_.pixelFootprint(geom::toPhysical(p.type, nodes, q));
    } else {
      for (size_t k = 0; k < rule.size(); ++k)
        sum += det_w[k] * p.footprint_center / view_.pixelFootprint(rule_x[k]);
    }
    const double wsum = volume;
    w_mean = wsum > 0 ? sum / wsum : 1.0;
    for (int i = 0; i < p.n; ++i)
      w_max = std::max(w_max, p.footprint_center / view_.pixelFootprint(p.nodes[i]));
    w_max *= kWeightMargin;
  }
  const double mean_scalar = p.type == CellType::Tetra
                                 ? 0.25 * (p.values[0] + p.values[1] + p.values[2] + p.values[3])
                                 : scalar_sum / volume;
  const double expected =
      expectedParticleCount(p.type, nodes, values, volume, mean_scalar, tau_, dp) * w_mean;
  stats.expected_particles += expected;
  p.count = roundStochastically(expected, rng.uniform());  // eq. 9: the cell's first random number
  if (p.count == 0) return false;
  p.tau_cap = dp.tau_cap;
  const double g_max = std::min(tau_.maxOver(lo, hi), dp.tau_cap);
  const double j_max = hasConstantJacobian(p.type) ? 1.0 : jacobianBound(p.type, nodes);
  p.accept_max = g_max * j_max * w_max;
  return p.accept_max > 0;
}

bool ParticleGenerator::draw(const CellPlan& p, CellRandom& rng, Particle& out,
                             GenerationStats& stats) const {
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
    const glm::dvec3 x = geom::toPhysical(p.type, nodes, q);
    if (p.weighted) weight *= p.footprint_center / view_.pixelFootprint(x);
    if (accept(u, weight, p.accept_max, x, s, out, stats)) return true;
  }
  ++stats.particles_given_up;
  return false;
}

}  // namespace tessera
