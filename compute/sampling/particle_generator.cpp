#include "compute/sampling/particle_generator.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "compute/model/cell_subdivision.h"
#include "compute/model/density.h"
#include "compute/model/tau_pieces.h"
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
  cells_bounded += o.cells_bounded;
  cells_full_count += o.cells_full_count;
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
      g_{tau.knots(), tau.values()} {
  // The frustum's four side planes from the rays through the canvas corners: through the eye in
  // perspective, along the view axis in orthographic views; oriented so the centre ray is inside.
  const double w = view.width(), h = view.height();
  const double px[4] = {0, w, w, 0}, py[4] = {0, 0, h, h};
  glm::dvec3 o[4], d[4], oc, dc;
  for (int i = 0; i < 4; ++i) view.ray(px[i], py[i], o[i], d[i]);
  view.ray(0.5 * w, 0.5 * h, oc, dc);
  const glm::dvec3 inside = oc + dc;
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    glm::dvec3 n = view.orthographic() ? glm::cross(o[j] - o[i], d[i]) : glm::cross(d[i], d[j]);
    const double len = glm::length(n);
    n = len > 0 ? n / len : glm::dvec3(0);
    double offset = -glm::dot(n, view.orthographic() ? o[i] : view.eye());
    if (glm::dot(n, inside) + offset < 0) {
      n = -n;
      offset = -offset;
    }
    side_normal_[size_t(i)] = n;
    side_offset_[size_t(i)] = offset;
  }
}

namespace {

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

// The rejection test of the pieces' sampler: accept (x, s) with probability weight / bound.
bool accept(double u, double weight, double bound, const glm::dvec3& x, double s, Particle& out,
            GenerationStats& stats) {
  if (!(u * bound < weight)) return false;
  if (weight > bound) ++stats.bound_exceeded;  // would mean a bound is not rigorous
  out.position = x;
  out.scalar = s;
  ++stats.particles;
  return true;
}

// The upper bound of N is widened by this factor before it is compared with the count's random
// number, and N itself is capped at it: the count drawn from N is then zero whenever the bound says
// so, despite rounding (see ParticleGenerator::plan).
constexpr double kBoundSlack = 1.0 + 1e-6;

}  // namespace

bool ParticleGenerator::countStatus(const CellSummary& s, GenerationStats& stats) {
  ++stats.cells;
  switch (s.status) {
    case CellSummary::Status::Ok:
      return true;
    case CellSummary::Status::NonFinite:
      ++stats.cells_nonfinite;
      return false;
    case CellSummary::Status::Empty:
      ++stats.cells_empty;  // zero opacity over the range: no work (DESIGN.md section 9)
      return false;
    case CellSummary::Status::Invalid:
    case CellSummary::Status::Unset:
      ++stats.cells_invalid;
      return false;
  }
  return false;
}

ParticleGenerator::ViewCheck ParticleGenerator::check(const Partition& part, size_t cell,
                                                      const glm::dvec3& origin, const CellSummary& s) const {
  const CellType type = part.types[cell];
  ViewCheck v;
  v.center = origin + glm::dvec3(s.center[0], s.center[1], s.center[2]);
  v.radius = s.radius;
  // Culling: the ball entirely in front of the near plane or outside one side plane (with a margin
  // for rounding: a cell partly inside is never culled).
  const double depth = view_.depthOf(v.center);
  const double margin = v.radius + 1e-9 * (v.radius + glm::length(v.center - view_.eye()));
  bool straddles = depth - margin < view_.nearDistance();
  if (depth + margin < view_.nearDistance()) {
    v.culled = true;
    return v;
  }
  for (size_t i = 0; i < 4; ++i) {
    const double distance = glm::dot(side_normal_[i], v.center) + side_offset_[i];
    if (distance < -margin) {
      v.culled = true;
      return v;
    }
    straddles = straddles || distance < margin;
  }
  // A ball across a plane may still hold a cell entirely outside (all nodes beyond one plane: the
  // cell is inside their hull), which would only draw particles the projection drops.
  if (straddles) {
    const auto ids = part.cellNodes(cell);
    std::array<glm::dvec3, geom::kMaxNodes> corners;
    for (size_t i = 0; i < ids.size(); ++i) corners[i] = part.points[ids[i]];
    if (view_.outsideFrustum(std::span<const glm::dvec3>(corners.data(), ids.size()))) {
      v.culled = true;
      return v;
    }
  }
  // Near the eye (a wide range of depths): split into pieces with their own pixel lengths.
  if (!view_.orthographic())
    v.split = depth + v.radius > kDepthRatio * std::max(depth - v.radius, view_.nearDistance());
  const DensityBounds b = density_.overBall(v.center, v.radius);
  v.inv_hi = b.inv_hi;
  v.may_clamp = double(s.tau_max) > b.cap_lo;
  v.clamp_ratio = double(s.tau_max) / b.cap_lo;
  v.volume_hi =
      type == CellType::Tetra ? double(s.jacobian) : double(s.jacobian) * geom::parametricVolume(type);
  v.n_hi = b.maxDensity(double(s.tau_max)) * v.volume_hi * kBoundSlack;
  return v;
}

CellCount ParticleGenerator::fullCount(const GatheredCell& g, GenerationStats& stats) const {
  const CellShape shape{g.type, g.nodes(), g.scalars(), g.origin};
  std::array<glm::dvec3, geom::kMaxNodes> corners;
  for (int i = 0; i < g.n; ++i) corners[size_t(i)] = g.origin + g.local[size_t(i)];
  const DensityBounds b = density_.over(std::span<const glm::dvec3>(corners.data(), size_t(g.n)));
  const CellCount c = countParticles(shape, cellMoments(shape), tau_, density_, b);
  countClamp(c.clamp_ratio, c.expected, settings_.level, stats);
  ++stats.cells_full_count;
  return c;
}

FrameCell ParticleGenerator::frameFromCheck(const Partition& part, size_t cell, const CellSummary& s,
                                            const ViewCheck& v, GenerationStats& stats) const {
  FrameCell f;
  f.tau_max = s.tau_max;
  f.jacobian = s.jacobian;
  if (v.culled) {
    ++stats.cells_culled;
    return f;
  }
  if (v.split) {
    GatheredCell g;
    g.gather(part, cell);
    thread_local CellPlan tmp;  // its vectors keep their capacity
    setUp(tmp, g);
    f.split = true;
    f.expected = planSplit(tmp, {g.type, g.nodes(), g.scalars(), g.origin}, &stats) ? tmp.expected : 0.0;
    return f;
  }
  // N from the summary (issue 8: no subdivision for smooth transfer functions; countFromIntegrals).
  // Where the hard-core clamp may act, or the estimate's error exceeds the count's tolerance, the full
  // count decides.
  double n = 0;
  bool done = false;
  if (!v.may_clamp) {
    const SummaryCount c =
        countFromIntegrals(&density_, v.inv_hi, v.center, v.radius, s.integral, s.integral_error,
                           glm::dvec3(s.moment[0], s.moment[1], s.moment[2]), s.moment_error);
    n = c.n;
    done = c.accepted;
    f.subdivision = s.subdivision;
  }
  if (!done) {
    GatheredCell g;
    g.gather(part, cell);
    const CellCount c = fullCount(g, stats);
    n = c.expected;
    f.subdivision = uint8_t(std::clamp(c.subdivision, 0, 255));
  }
  // N never exceeds the rigorous bound the early zero test of `plan` uses (capping can only reduce
  // an error: the true N is below the bound).
  f.expected = std::clamp(n, 0.0, v.n_hi);
  stats.expected_particles += f.expected;
  return f;
}

// A cell whose count's random number already gives no particle under the upper bound of N draws none
// under N either (N <= n_hi): Poisson inversion gives 0 iff u <= exp(-N) (means below 10), eq. 9 gives
// 0 iff N < 1 and u > N. Cells split near the eye are never settled so (they are drawn from pieces
// with their own counts). Cells the clamp may limit are (n_hi includes the clamp): a small or distant
// view of a large mesh clamps most of its cells, which would otherwise all need the full count.
bool ParticleGenerator::zeroByBound(CellRandom& count_stream, const ViewCheck& v) const {
  if (v.culled || v.split) return false;
  const bool poisson = settings_.count_mode == CountMode::Poisson;
  const double n = v.n_hi;
  if (!(n < (poisson ? 10.0 : 1.0))) return false;  // never zero by the bound: no number drawn
  const double u = count_stream.uniform();
  count_stream.rewind();
  if (!poisson) return u > n;
  // 1 - n <= exp(-n), and the factors' gap (9e-12) exceeds the rounding of both sides (a few 1e-16):
  // u under the first bound is under the second, so most cells skip the exponential, same answer.
  return u <= (1.0 - n) * (1.0 - 1e-11) || u <= std::exp(-n) * (1.0 - 1e-12);
}

void ParticleGenerator::countBounded(const CellSummary& s, const ViewCheck& v, GenerationStats& stats) const {
  ++stats.cells_bounded;
  // T w(centre), T from the summary: its integral or, without a claim, its one-point estimate; where
  // the clamp may act, at most rho_max(centre) times the volume's bound. The clamp's statistics are
  // those of the ball's bounds (as the full count's are of the nodes' bounds).
  const PointDensity d = density_.at(v.center);
  double estimate = double(s.integral) * d.inv_area_dt;
  if (v.may_clamp) {
    estimate = std::min(estimate, d.rho_max * v.volume_hi);
    countClamp(v.clamp_ratio, estimate, settings_.level, stats);
  }
  stats.expected_particles += estimate;
}

bool ParticleGenerator::complete(const Partition& part, size_t cell, const ViewCheck& v, CellSummary& s,
                                 GenerationStats& stats, const GatheredCell* gathered) const {
  if (v.culled) return true;                        // draws nothing: its validity does not matter
  const bool integrals = !s.integrals && !v.split;  // only N from the summary reads them
  if (s.validated && !integrals) return true;
  GatheredCell local;
  if (!gathered) {
    local.gather(part, cell);
    gathered = &local;
  }
  if (integrals)
    summarizeIntegrals(*gathered, tau_, s);  // validates first
  else
    validateShape(*gathered, s);
  if (!s.ok()) ++stats.cells_invalid;
  return s.ok();
}

FrameCell ParticleGenerator::frameCell(const Partition& part, size_t cell, CellSummary& summary,
                                       uint32_t first_repetition, uint32_t repetitions,
                                       GenerationStats& stats) const {
  if (!countStatus(summary, stats)) return {};
  const glm::dvec3& origin = part.points[part.connectivity[part.offsets[cell]]];
  const ViewCheck v = check(part, cell, origin, summary);
  // Zero in every repetition of the frame by the bound: N is never needed (expected 0 draws nothing).
  // Where the bound says most repetitions draw nothing (u <= 1 - n_hi implies it: below 0.5 more than
  // half do), each of the first 32 is tested and the ones that draw nothing are marked, so that
  // planning them needs no count (a test costs one Philox block, a count one and an exponential);
  // elsewhere the tests stop at the first repetition that may draw.
  const uint64_t id = part.cellId(cell).value;
  const uint32_t marked = !v.culled && !v.split && v.n_hi < 0.5 ? std::min<uint32_t>(repetitions, 32) : 0;
  uint32_t zeros = 0;
  bool zero = repetitions > 0;
  for (uint32_t r = 0; (zero || r < marked) && r < repetitions; ++r) {
    CellRandom count_stream(settings_.seed, id, first_repetition + r);
    const bool z = zeroByBound(count_stream, v);
    if (z && r < marked) zeros |= uint32_t(1) << r;
    zero = zero && z;
  }
  if (zero) {
    countBounded(summary, v, stats);
    FrameCell f;
    f.tau_max = summary.tau_max;
    f.jacobian = summary.jacobian;
    return f;
  }
  if (!complete(part, cell, v, summary, stats)) return {};
  FrameCell f = frameFromCheck(part, cell, summary, v, stats);
  f.zero_repetitions = zeros;
  f.zero_first = first_repetition;
  return f;
}

bool ParticleGenerator::plan(const Partition& part, size_t cell, uint32_t repetition, CellPlan& out,
                             GenerationStats& stats, CellSummary* cached) const {
  out.count = 0;
  out.expected = 0;
  std::optional<CellSummary> local;  // constructed only without a cached summary
  GatheredCell g;
  bool gathered = false;
  if (!cached) {
    g.gather(part, cell);
    gathered = true;
    tessera::summarizeShape(g, tau_, local.emplace());
  }
  CellSummary& s = cached ? *cached : *local;
  if (!countStatus(s, stats)) return false;
  const glm::dvec3 origin = gathered ? g.origin : part.points[part.connectivity[part.offsets[cell]]];
  const ViewCheck v = check(part, cell, origin, s);
  if (!v.culled && v.split) {
    // The pieces give N and the distribution at once: what frameCell + planRepetition give, with one
    // split instead of two.
    if (!gathered) g.gather(part, cell);
    if (!complete(part, cell, v, s, stats, &g)) return false;
    out.cell_id = part.cellId(cell).value;
    out.repetition = repetition;
    setUp(out, g);
    if (!planSplit(out, {g.type, g.nodes(), g.scalars(), g.origin}, &stats)) return false;
    CellRandom rng(settings_.seed, out.cell_id, repetition);  // the cell's own stream: its count
    out.count = drawCount(settings_.count_mode, out.expected, rng);
    stats.max_cell_particles = std::max(stats.max_cell_particles, out.count);
    stats.cells_extreme += out.count > kExtremeCellParticles;
    return out.count > 0;
  }
  // Settled by the bound: the integrals and the count are skipped.
  CellRandom count_stream(settings_.seed, part.cellId(cell).value, repetition);
  if (zeroByBound(count_stream, v)) {
    countBounded(s, v, stats);
    return false;
  }
  if (!complete(part, cell, v, s, stats, gathered ? &g : nullptr)) return false;
  return planRepetition(part, cell, frameFromCheck(part, cell, s, v, stats), repetition, out, stats,
                        &count_stream);
}

bool ParticleGenerator::planRepetition(const Partition& part, size_t cell, const FrameCell& frame,
                                       uint32_t repetition, CellPlan& p, GenerationStats& stats,
                                       CellRandom* count_stream) const {
  p.cell_id = part.cellId(cell).value;
  p.repetition = repetition;
  p.count = 0;
  p.expected = frame.expected;
  p.pieces.clear();  // a plan that draws nothing has no pieces either
  p.levels.clear();
  if (!(frame.expected > 0)) return false;
  const uint32_t r = repetition - frame.zero_first;
  if (r < 32 && (frame.zero_repetitions >> r & 1)) return false;  // no particle by the bound of N
  CellRandom own(settings_.seed, p.cell_id, repetition);          // the cell's own stream: its count
  p.count = drawCount(settings_.count_mode, frame.expected, count_stream ? *count_stream : own);
  stats.max_cell_particles = std::max(stats.max_cell_particles, p.count);
  stats.cells_extreme += p.count > kExtremeCellParticles;
  if (p.count == 0) return false;

  GatheredCell g;
  g.gather(part, cell);
  setUp(p, g);
  const CellShape shape{g.type, g.nodes(), g.scalars(), g.origin};
  if (frame.split) {
    // The same pieces as the frame's count saw (a pure function of the cell and the view).
    if (!planSplit(p, shape, nullptr)) return false;
    p.expected = frame.expected;
    return true;
  }
  // Rejection over the whole cell: candidates uniform in the parametric domain (tetrahedra:
  // barycentric, uniform in space), accepted with probability rho |det J| / accept_max. The bounds
  // are the summary's (floats rounded up), so a cached and a recomputed summary sample alike.
  std::array<glm::dvec3, geom::kMaxNodes> corners;
  for (int i = 0; i < g.n; ++i) corners[size_t(i)] = g.origin + g.local[size_t(i)];
  const DensityBounds b = density_.overUpper(std::span<const glm::dvec3>(corners.data(), size_t(g.n)));
  const bool tet = g.type == CellType::Tetra;
  p.map = makeCellMap(g);
  p.jacobian_hi = tet ? 1.0 : double(frame.jacobian);
  p.inv_hi = b.inv_hi;
  p.rho_max_hi = b.rho_max_hi;
  p.accept_max = b.maxDensity(double(frame.tau_max)) * p.jacobian_hi;
  // Accepted fraction: N over (the domain's measure x bound); tetrahedra sample their physical volume.
  const double measure = tet ? double(frame.jacobian) : geom::parametricVolume(g.type);
  if (frame.expected >= kMinAcceptance * measure * p.accept_max) return p.accept_max > 0;
  // A narrow feature: exact sampling from straight tetrahedra.
  if (!planExact(p, shape, frame.expected, frame.subdivision)) return false;
  ++stats.cells_exact;
  return true;
}

void ParticleGenerator::setUp(CellPlan& p, const GatheredCell& g) const {
  p.pieces.clear();
  p.levels.clear();
  p.type = g.type;
  p.origin = g.origin;
  // Every sampler reads these (the pieces' too, drawInPiece): the density of an orthographic view,
  // or else the density at each candidate (p.density unused).
  p.uniform = density_.uniform();
  p.density = p.uniform ? density_.at(p.origin) : PointDensity{};
}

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

bool ParticleGenerator::planSplit(CellPlan& p, const CellShape& shape, GenerationStats* stats) const {
  if (stats) ++stats->cells_split;
  // Start from the split that linearises this cell's field within the count tolerance (the level a
  // count with the density of the centroid settles on), not from the cell's own 6/3/2 tetrahedra.
  int k0 = 1;
  if (p.type != CellType::Tetra) {
    const CellMoments m = cellMoments(shape);
    glm::dvec3 centroid(0);
    for (const glm::dvec3& x : shape.nodes) centroid += x;
    const PointDensity centre = density_.at(p.origin + centroid / double(shape.nodes.size()));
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
  if (stats) {
    stats->expected_particles += p.expected;
    countClamp(clamp_ratio, p.expected, settings_.level, *stats);
  }
  return true;
}

bool ParticleGenerator::planExact(CellPlan& p, const CellShape& shape, double expected,
                                  int subdivision) const {
  if (p.type == CellType::Tetra) {
    SubTet t;
    for (size_t v = 0; v < 4; ++v) {
      t.x[v] = shape.nodes[v];
      t.s[v] = shape.values[v];
    }
    addPiece(p, t, expected);
    return !p.pieces.empty();
  }
  // The straight tetrahedra of the split the count converged on (else the refined count's), each
  // with its share of N.
  int k = subdivision;
  if (k == 0) k = std::max(1, countParticles(shape, cellMoments(shape), tau_, density_, true).subdivision);
  // The split is refined while its tetrahedra's own N misses the cell's by more than the count's
  // tolerance: their linear fields would misplace the feature.
  std::vector<std::pair<SubTet, double>> tets;
  double total = 0;
  for (;;) {
    tets.clear();
    total = 0;
    forEachSubTet(shape.type, shape.nodes, shape.values, k, [&](const SubTet& t) {
      const double v = geom::tetVolume(t.x[0], t.x[1], t.x[2], t.x[3]);
      if (!(v > 0) || tau_.zeroOver(std::min({t.s[0], t.s[1], t.s[2], t.s[3]}),
                                    std::max({t.s[0], t.s[1], t.s[2], t.s[3]})))
        return;
      const PointDensity d = density_.at(p.origin + 0.25 * (t.x[0] + t.x[1] + t.x[2] + t.x[3]));
      const double w = v * d.inv_area_dt * cappedTetMean(tau_, t.s.data(), d.cap());
      if (!(w > 0)) return;
      tets.push_back({t, w});
      total += w;
    });
    if (k >= kMaxSubdivision || std::abs(total - expected) <= countTolerance(expected)) break;
    k *= 2;
  }
  if (!(total > 0)) return false;
  for (const auto& [t, w] : tets) addPiece(p, t, w * (expected / total));
  return !p.pieces.empty();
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

bool ParticleGenerator::drawFromPieces(const CellPlan& p, uint64_t sample, Particle& out,
                                       GenerationStats& stats) const {
  CellRandom rng(settings_.seed, p.cell_id, p.repetition, sample);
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

bool ParticleGenerator::drawParticle(const CellPlan& p, uint64_t sample, Particle& out,
                                     GenerationStats& stats) const {
  if (!p.pieces.empty()) return drawFromPieces(p, sample, out, stats);
  switch (p.type) {
    case CellType::Tetra:
      return p.uniform ? drawOne<CellType::Tetra, true>(p, sample, out, stats)
                       : drawOne<CellType::Tetra, false>(p, sample, out, stats);
    case CellType::Hexahedron:
      return p.uniform ? drawOne<CellType::Hexahedron, true>(p, sample, out, stats)
                       : drawOne<CellType::Hexahedron, false>(p, sample, out, stats);
    case CellType::Wedge:
      return p.uniform ? drawOne<CellType::Wedge, true>(p, sample, out, stats)
                       : drawOne<CellType::Wedge, false>(p, sample, out, stats);
    case CellType::Pyramid:
      return p.uniform ? drawOne<CellType::Pyramid, true>(p, sample, out, stats)
                       : drawOne<CellType::Pyramid, false>(p, sample, out, stats);
  }
  return false;
}

}  // namespace tessera
