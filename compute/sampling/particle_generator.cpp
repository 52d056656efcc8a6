#include "compute/sampling/particle_generator.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/glm.hpp>

#include "compute/model/cell_subdivision.h"
#include "compute/model/density.h"
#include "compute/sampling/cell_sampler.h"
#include "compute/sampling/tet_slice_sampler.h"

namespace tessera {

void GenerationStats::add(const GenerationStats& o) {
  cells += o.cells;
  cells_empty += o.cells_empty;
  cells_invalid += o.cells_invalid;
  cells_nonfinite += o.cells_nonfinite;
  cells_culled += o.cells_culled;
  cells_split += o.cells_split;
  cells_exact += o.cells_exact;
  cells_clamped += o.cells_clamped;
  cells_extreme += o.cells_extreme;
  max_cell_particles = std::max(max_cell_particles, o.max_cell_particles);
  level_unclamped = std::max(level_unclamped, o.level_unclamped);
  particles += o.particles;
  particles_given_up += o.particles_given_up;
  bound_exceeded += o.bound_exceeded;
  expected_particles += o.expected_particles;
  expected_particles_clamped += o.expected_particles_clamped;
}

ParticleGenerator::ParticleGenerator(const OpticalDepthTable& tau, const View& view,
                                     const GeneratorSettings& settings)
    : tau_(tau),
      view_(view),
      settings_(settings),
      density_(view, settings.level, settings.dt),
      g_{tau.knots(), tau.values()} {}

namespace {

// The rejection test: accept the candidate (x, s) with probability weight / bound (u uniform).
bool accept(double u, double weight, double bound, const glm::dvec3& x, double s, Particle& out,
            GenerationStats& stats) {
  if (!(u * bound < weight)) return false;
  if (weight > bound) ++stats.bound_exceeded;  // would mean a bound is not rigorous
  out.position = x;
  out.scalar = s;
  ++stats.particles;
  return true;
}

// Records the clamp statistics of one counted cell (or piece set): `ratio` = tau_max / cap_min.
void countClamp(double ratio, double expected, int level, GenerationStats& stats) {
  if (!(ratio > 1.0)) return;
  ++stats.cells_clamped;
  stats.expected_particles_clamped += expected;
  const double lift = std::ceil(ratio * level * (1.0 + 1e-12));
  stats.level_unclamped = std::max(stats.level_unclamped, lift >= 4294967295.0 ? UINT32_MAX : uint32_t(lift));
}

SubTet sortedByValue(const SubTet& t) {
  std::array<int, 4> order = {0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return t.s[size_t(a)] < t.s[size_t(b)]; });
  SubTet out;
  for (size_t v = 0; v < 4; ++v) {
    out.x[v] = t.x[size_t(order[v])];
    out.s[v] = t.s[size_t(order[v])];
  }
  return out;
}

}  // namespace

void ParticleGenerator::addPiece(CellPlan& p, const SubTet& tet, double n) const {
  if (!(n > 0)) return;
  const SubTet t = sortedByValue(tet);
  TetPiece piece;
  piece.x = t.x;
  piece.s = t.s;
  std::array<glm::dvec3, 4> corners;
  for (size_t v = 0; v < 4; ++v) corners[v] = p.origin + t.x[v];
  const DensityBounds b = density_.over(corners);
  const double tau_max = tau_.maxOver(t.s[0], t.s[3]);
  const double volume = geom::tetVolume(t.x[0], t.x[1], t.x[2], t.x[3]);
  const double bound = b.maxDensity(tau_max);
  // Rejection from uniform points accepts n / (volume * bound) of them; below kMinAcceptance (a
  // narrow spike or step in the piece's range) draw the level exactly instead.
  if (n >= kMinAcceptance * volume * bound || !(t.s[3] > t.s[0])) {
    piece.accept_max = bound;
  } else {
    piece.cap = b.cap_hi;
    piece.accept_max = b.inv_hi;
    piece.levels_begin = uint32_t(p.levels.size());
    levelPieces(t.s.data(), g_, piece.cap, p.levels);
    piece.levels_count = uint32_t(p.levels.size() - piece.levels_begin);
    if (piece.levels_count == 0) return;
  }
  piece.cumulative = (p.pieces.empty() ? 0.0 : p.pieces.back().cumulative) + n;
  p.pieces.push_back(piece);
}

bool ParticleGenerator::planSplit(CellPlan& p, const CellShape& shape, GenerationStats& stats) const {
  ++stats.cells_split;
  // Start from the split that linearises this cell's field within the count tolerance (the level a
  // count with the density of the centroid settles on), not from the cell's own 6/3/2 tetrahedra.
  int k0 = 1;
  if (p.type != CellType::Tetra) {
    const CellMoments m = cellMoments(shape);
    glm::dvec3 centroid(0);
    for (int i = 0; i < p.n; ++i) centroid += p.nodes[size_t(i)];
    const PointDensity centre = density_.at(p.origin + centroid / double(p.n));
    k0 = std::max(1, countParticles(shape, m, tau_, centre, true).subdivision);
  }
  std::vector<std::pair<SubTet, int>> stack;
  forEachSubTet(shape.type, shape.nodes, shape.values, k0, [&](const SubTet& t) { stack.push_back({t, 0}); });
  std::reverse(stack.begin(), stack.end());
  // Depth-first in a fixed order, so the pieces are always the same.
  const double near = view_.nearDistance();
  double expected = 0, clamp_ratio = 0;
  bool culled = false;
  while (!stack.empty()) {
    auto [tet, level] = stack.back();
    stack.pop_back();
    std::array<glm::dvec3, 4> corners;
    double zmin = INFINITY, zmax = -INFINITY;
    for (size_t v = 0; v < 4; ++v) {
      corners[v] = p.origin + tet.x[v];
      const double z = view_.depthOf(corners[v]);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    // Pieces outside the view produce nothing visible: near the eye they would hold most particles.
    if (view_.outsideFrustum(corners)) {
      culled = true;
      continue;
    }
    if (level < kMaxSplitDepth && zmax > kPieceDepthRatio * std::max(zmin, near)) {
      SubTet children[8];
      refineTet(tet, children);
      for (int c = 7; c >= 0; --c) stack.push_back({children[c], level + 1});
      continue;
    }
    // The piece as a tetrahedral cell of its own (relative to its first vertex).
    std::array<glm::dvec3, 4> local;
    for (size_t v = 0; v < 4; ++v) local[v] = tet.x[v] - tet.x[0];
    const CellShape piece{CellType::Tetra, local, tet.s, p.origin + tet.x[0]};
    const CellMoments m = cellMoments(piece);
    if (!(m.volume > 0)) continue;
    const CellCount c = countParticles(piece, m, tau_, density_);
    expected += c.expected;
    clamp_ratio = std::max(clamp_ratio, c.clamp_ratio);
    addPiece(p, tet, c.expected);
  }
  if (p.pieces.empty()) return false;
  // Where the pieces cover the whole cell, they give the distribution and the count is the cell's
  // own, refined with the density at the centroid of every sub-tetrahedron and extrapolated between
  // levels, which the pieces (the finest level's linearisation, unextrapolated) fall short of by up
  // to a few 0.1 %. Where pieces were dropped (outside the view, behind the near plane) their sum is
  // the count.
  p.expected = expected;
  if (!culled) {
    const double n = countParticles(shape, cellMoments(shape), tau_, density_).expected;
    if (n > 0 && expected > 0) {
      for (TetPiece& piece : p.pieces) piece.cumulative *= n / expected;
      p.expected = n;
    }
  }
  stats.expected_particles += p.expected;
  countClamp(clamp_ratio, p.expected, settings_.level, stats);
  return true;
}

bool ParticleGenerator::planExact(CellPlan& p, const CellShape& shape, const CellCount& count) const {
  if (p.type == CellType::Tetra) {
    SubTet t;
    for (size_t v = 0; v < 4; ++v) {
      t.x[v] = p.nodes[v];
      t.s[v] = p.values[v];
    }
    addPiece(p, t, count.expected);
    return !p.pieces.empty();
  }
  // The straight tetrahedra of the split the count converged on, each with its share of N.
  int k = count.subdivision;
  if (k == 0) k = std::max(1, countParticles(shape, cellMoments(shape), tau_, density_, true).subdivision);
  std::vector<std::pair<SubTet, double>> tets;
  double total = 0;
  forEachSubTet(shape.type, shape.nodes, shape.values, k, [&](const SubTet& t) {
    const double v = geom::tetVolume(t.x[0], t.x[1], t.x[2], t.x[3]);
    if (!(v > 0) ||
        tau_.zeroOver(std::min({t.s[0], t.s[1], t.s[2], t.s[3]}), std::max({t.s[0], t.s[1], t.s[2], t.s[3]})))
      return;
    const PointDensity d = density_.at(p.origin + 0.25 * (t.x[0] + t.x[1] + t.x[2] + t.x[3]));
    const double w = v * d.inv_area_dt * tetMean(t.s.data(), g_, d.cap());
    if (!(w > 0)) return;
    tets.push_back({t, w});
    total += w;
  });
  if (!(total > 0)) return false;
  for (const auto& [t, w] : tets) addPiece(p, t, w * (count.expected / total));
  return !p.pieces.empty();
}

bool ParticleGenerator::plan(const Partition& part, size_t cell, uint32_t repetition, CellPlan& p,
                             GenerationStats& stats) const {
  ++stats.cells;
  p.cell_id = part.cellId(cell).value;
  p.repetition = repetition;
  p.count = 0;
  p.expected = 0;
  p.pieces.clear();
  p.levels.clear();
  p.type = part.types[cell];
  const auto ids = part.cellNodes(cell);
  p.n = int(ids.size());
  std::array<glm::dvec3, geom::kMaxNodes> absolute{};
  double lo = INFINITY, hi = -INFINITY;
  bool finite = true;
  for (int i = 0; i < p.n; ++i) {
    absolute[size_t(i)] = part.points[ids[size_t(i)]];
    p.values[size_t(i)] = part.scalars[ids[size_t(i)]];
    finite = finite && std::isfinite(p.values[size_t(i)]);
    lo = std::min(lo, p.values[size_t(i)]);
    hi = std::max(hi, p.values[size_t(i)]);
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
  const std::span<const glm::dvec3> corners(absolute.data(), size_t(p.n));
  // View culling first (cheap): every node behind the near plane, or all on one side outside the
  // canvas. An invalid cell outside the view is counted as culled.
  if (view_.outsideFrustum(corners)) {
    ++stats.cells_culled;
    return false;
  }
  // Everything below works relative to the first node: a 1e-6 cell at an offset of 1e7 keeps its
  // Jacobian (and the sampled positions) accurate.
  p.origin = absolute[0];
  for (int i = 0; i < p.n; ++i) p.nodes[size_t(i)] = absolute[size_t(i)] - p.origin;
  const std::span<const glm::dvec3> local(p.nodes.data(), size_t(p.n));
  // det J's Bernstein bounds: the validity test and the rejection bound from one evaluation.
  const geom::JacobianBounds jacobian = geom::jacobianBounds(p.type, local);
  if (!geom::isValid(p.type, local, jacobian)) {
    ++stats.cells_invalid;
    return false;
  }
  const CellShape shape{p.type, local, std::span<const double>(p.values.data(), size_t(p.n)), p.origin};
  const CellMoments moments = cellMoments(shape);
  if (!(moments.volume > 0)) {
    ++stats.cells_invalid;
    return false;
  }
  CellRandom rng(settings_.seed, p.cell_id, repetition);  // the cell's own stream: its count
  p.uniform = density_.uniform();
  p.density = density_.at(p.origin);

  // A cell spanning a wide range of depths (near the eye) is split into pieces with their own pixel lengths.
  if (!view_.orthographic()) {
    double zmin = INFINITY, zmax = -INFINITY;
    for (const glm::dvec3& x : corners) {
      const double z = view_.depthOf(x);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    if (zmax > kDepthRatio * std::max(zmin, view_.nearDistance())) {
      if (!planSplit(p, shape, stats)) return false;
      p.count = drawCount(settings_.count_mode, p.expected, rng);
      stats.max_cell_particles = std::max(stats.max_cell_particles, p.count);
      stats.cells_extreme += p.count > kExtremeCellParticles;
      return p.count > 0;
    }
  }

  const DensityBounds b = density_.over(corners);
  const CellCount count = countParticles(shape, moments, tau_, density_, b);
  p.expected = count.expected;
  stats.expected_particles += count.expected;
  countClamp(count.clamp_ratio, count.expected, settings_.level, stats);
  p.count = drawCount(settings_.count_mode, count.expected, rng);
  stats.max_cell_particles = std::max(stats.max_cell_particles, p.count);
  stats.cells_extreme += p.count > kExtremeCellParticles;
  if (p.count == 0) return false;

  // Rejection over the whole cell: candidates uniform in the parametric domain (tetrahedra:
  // barycentric, uniform in space), accepted with probability rho |det J| / accept_max.
  const double j_max = hasConstantJacobian(p.type) ? 1.0 : jacobian.hi;
  p.inv_hi = b.inv_hi;
  p.rho_max_hi = b.rho_max_hi;
  p.accept_max = b.maxDensity(tau_.maxOver(lo, hi)) * j_max;
  // Accepted fraction: N over (the domain's measure x bound); tetrahedra sample their physical volume.
  const double measure = hasConstantJacobian(p.type) ? moments.volume : geom::parametricVolume(p.type);
  if (count.expected >= kMinAcceptance * measure * p.accept_max) return p.accept_max > 0;
  // A narrow feature: exact sampling from straight tetrahedra.
  if (!planExact(p, shape, count)) return false;
  ++stats.cells_exact;
  return true;
}

bool ParticleGenerator::drawInPiece(const CellPlan& plan, const TetPiece& piece, CellRandom& rng,
                                    Particle& out, GenerationStats& stats) const {
  for (uint32_t attempt = 0; attempt < settings_.max_attempts_per_particle; ++attempt) {
    if (piece.levels_count == 0) {
      // Rejection: uniform in the tetrahedron, accepted with probability rho / bound.
      const glm::dvec3 q = sampleParametric(CellType::Tetra, rng);
      const double u = rng.uniform();
      const double w0 = 1.0 - q.x - q.y - q.z;
      const double s = w0 * piece.s[0] + q.x * piece.s[1] + q.y * piece.s[2] + q.z * piece.s[3];
      const glm::dvec3 x = plan.origin + (q.x * (piece.x[1] - piece.x[0]) + q.y * (piece.x[2] - piece.x[0]) +
                                          q.z * (piece.x[3] - piece.x[0]) + piece.x[0]);
      const PointDensity d = plan.uniform ? plan.density : density_.at(x);
      if (accept(u, d(tauAt(s)), piece.accept_max, x, s, out, stats)) return true;
      continue;
    }
    // Exact: the level from the piece's weighted level distribution, the point uniform on its slice.
    const std::span<const LevelPiece> levels(plan.levels.data() + piece.levels_begin, piece.levels_count);
    const double t = sampleLevel(piece.s.data(), levels, rng.uniform());
    const glm::dvec3 x = plan.origin + pointOnSlice(piece.x, piece.s, t, rng);
    if (plan.uniform) {
      out.position = x;
      out.scalar = t;
      ++stats.particles;
      return true;
    }
    // Perspective: the proposal used the largest cap and 1/(A dt) of the piece; correct to the
    // density at x by rejection (min(tau, cap(x)) / (A(x) dt) <= min(tau, cap) accept_max).
    const double tau = tauAt(t);
    const double u = rng.uniform();
    if (accept(u, density_.at(x)(tau), std::min(tau, piece.cap) * piece.accept_max, x, t, out, stats))
      return true;
  }
  ++stats.particles_given_up;
  return false;
}

bool ParticleGenerator::drawParticle(const CellPlan& p, uint64_t sample, Particle& out,
                                     GenerationStats& stats) const {
  CellRandom rng(settings_.seed, p.cell_id, p.repetition, sample);
  if (!p.pieces.empty()) {
    // The piece by its share of the expected count.
    const TetPiece* piece = &p.pieces.front();
    if (p.pieces.size() > 1) {
      const double target = rng.uniform() * p.pieces.back().cumulative;
      const auto it = std::upper_bound(p.pieces.begin(), p.pieces.end(), target,
                                       [](double t, const TetPiece& q) { return t < q.cumulative; });
      piece = it == p.pieces.end() ? &p.pieces.back() : &*it;
    }
    return drawInPiece(p, *piece, rng, out, stats);
  }
  const std::span<const glm::dvec3> nodes(p.nodes.data(), size_t(p.n));
  const std::span<const double> values(p.values.data(), size_t(p.n));
  const bool constant_j = hasConstantJacobian(p.type);
  for (uint32_t attempt = 0; attempt < settings_.max_attempts_per_particle; ++attempt) {
    const glm::dvec3 q = sampleParametric(p.type, rng);
    const double u = rng.uniform();
    const double s = geom::interpolate(p.type, values, q);
    const double tau = tauAt(s);
    const double j = constant_j ? 1.0 : std::abs(geom::jacobianDeterminant(p.type, nodes, q));
    const glm::dvec3 x = p.origin + geom::toPhysical(p.type, nodes, q);
    if (p.uniform) {
      if (accept(u, p.density(tau) * j, p.accept_max, x, s, out, stats)) return true;
      continue;
    }
    // Rejected whatever the density at x is (its bound already fails): skip evaluating it.
    if (!(u * p.accept_max < std::min(tau * p.inv_hi, p.rho_max_hi) * j)) continue;
    if (accept(u, density_.at(x)(tau) * j, p.accept_max, x, s, out, stats)) return true;
  }
  ++stats.particles_given_up;
  return false;
}

}  // namespace tessera
