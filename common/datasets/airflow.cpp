// The built-in synthetic airflow dataset: geometry, mesh layout and partitions, the analytic flow
// fields, and writing it as .pvtu + .vtu pieces.
//
// Geometry (lengths in channel heights): a channel x in [0, 4], y between the walls, z in [0, 1].
// Two teeth, one on each wall, narrow it around x = 1.5 to a gap of 12% of the height (10-14% along z:
// the teeth's crests are slightly wavy in z, so the mesh is curvilinear in all three directions).
// Each tooth is a half-Gaussian bump on either side of the crest, steeper on the upstream face.
//
// Mesh: a structured (i, j, k) grid whose nodes follow the walls: x = 4 xi / ni, z = zeta / nk and
// y = wall_lo(x, z) + h(x, z) s(eta / nj) with s a tanh stretching that clusters nodes at the walls,
// as CFD boundary-layer meshes do. The coarse i-slabs whose centres lie in x in [1.2, 1.9] (the gap and
// the start of the jet) are subdivided refine x refine x refine; the nodes of the fine cells lie on the
// same analytic map (hanging nodes at the two refinement interfaces). Cells are numbered in
// "structured order": slab by slab along x, and inside a slab j-major, k fastest. Partition p holds the
// hexahedra [p T / P, (p + 1) T / P) of that order, so partitions are slabs along x with equal counts.
//
// Positive volumes by construction: x depends only on i and z only on k, and y grows with j, so every
// hexahedron's trilinear Jacobian is x_u * y_v * z_w > 0, and each of the 6 tetrahedra of the
// Freudenthal split below has det = dx * dz * (a y-edge length) > 0 once ordered by its parity.
#include "common/datasets/airflow.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "common/base/error.h"
#include "common/io/vtu_writer.h"

namespace tessera {
namespace {

// ---- Geometry ---------------------------------------------------------------------------------------

constexpr double kLength = 4.0;
constexpr double kHeight = 1.0;
constexpr double kDepth = 1.0;
constexpr double kToothX = 1.5;        // crest of both teeth: the narrowest section
constexpr double kToothHeight = 0.44;  // gap = 1 - 2 * 0.44 = 0.12 of the height
constexpr double kCrestWave = 0.02;    // relative spanwise waviness of the tooth height
constexpr double kToothUp = 0.25;      // Gaussian width of the upstream face
constexpr double kToothDown = 0.45;    // ... and of the downstream face
constexpr double kRefineX0 = 1.2;      // slabs with centres in [kRefineX0, kRefineX1] are refined
constexpr double kRefineX1 = 1.9;
constexpr double kWallClustering = 1.2;  // tanh stretching strength across the channel
constexpr double kTwoPi = 2 * std::numbers::pi;

double toothAmplitude(double z) {
  return kToothHeight * (1 + kCrestWave * std::cos(kTwoPi * z / kDepth));
}

// The tooth profile (1 at the crest) and its x-derivative.
double bump(double x) {
  const double s = (x - kToothX) / (x < kToothX ? kToothUp : kToothDown);
  return std::exp(-s * s);
}
double bumpSlope(double x) {
  const double w = x < kToothX ? kToothUp : kToothDown;
  const double s = (x - kToothX) / w;
  return -2 * s / w * std::exp(-s * s);
}

double wallLo(double x, double z) {
  return toothAmplitude(z) * bump(x);
}
double channelHeight(double x, double z) {
  return kHeight - 2 * wallLo(x, z);
}

// Node distribution across the channel, t in [0, 1] -> [0, 1], denser at both walls.
double stretch(double t) {
  return 0.5 * (1 + std::tanh(kWallClustering * (2 * t - 1)) / std::tanh(kWallClustering));
}

// ---- Flow fields ------------------------------------------------------------------------------------
//
// All in units of the inlet bulk velocity U0 = 1 and density 1. With eta = (y - wall_lo) / h the
// position across the channel and t = 2 eta - 1 in [-1, 1]:
//
// Channel flow (mass conservation per z-slice): bulk velocity U(x) = U0 H / h(x), blunt turbulent-like
// profile u_ch = U (7/6) (1 - t^6) (its mean over t is U, zero at the walls), and v following the
// mesh lines so the flow is tangent to the walls: v = u dy/dx|eta = -t wall_lo'(x) u.
//
// Jet behind the gap: a Bickley plane jet u_jet = Uj(x) sech^2((y - 0.5) / b(x)) with half-width
// b = b0 + 0.1 (x - 1.5), b0 = 0.45 h_gap, and centreline velocity Uj = Ug (7/6) sqrt(b0 / b)
// (the plane-jet decay; Ug the bulk velocity in the gap). The channel profile blends into the jet over
// x in [1.5, 1.85] and back into channel flow near the outlet (x in [3.3, 4]):
//   u_main = (1 - w_j) u_ch + w_j D u_jet,   D = 1 - t^8 (no-slip damping at the walls).
//
// Vortices: five Lamb-Oseen vortices shed alternately from the upper and lower shear layers of the jet
// (counter-clockwise above, clockwise below, as the shear layers' vorticity), at x_n = 1.95 + 0.42 n,
// core radius rc_n = 0.05 + 0.02 n, peak swirl V_n = 0.4 Uj(x_n) exp(-n / 4) m_n(z). Along z each
// centre wobbles (y_n + 0.03 sin(phase)) and its strength is modulated (m_n = 1 + 0.3 cos(phase),
// phase = 2 pi z + 1.7 n), with an axial core flow w = 0.2 V_n sin(phase) exp(-r^2 / rc^2). Swirl:
//   v_theta(r) = Gamma / (2 pi r) (1 - exp(-r^2 / rc^2)) exp(-r^2 / (4 rc)^2),
// Gamma = 2 pi rc V_n / 0.638 (Lamb-Oseen's peak is 0.638 Gamma / (2 pi rc)); the last factor confines
// the slow 1/r far field to a few core radii. The formula is finite at r = 0 (limit Gamma r / (2 pi
// rc^2)).
//
// Pressure (Bernoulli-like, gauge pressure 0 at the outlet):
//   p = P_ref - K_loss S(x) - (1/2) u_b^2 + p_stag + sum_n p_vortex,n
// with u_b = (1 - w_j) U + w_j u_jet the inviscid core speed (so the converging channel, the gap and
// the jet are low), K_loss = 0.35 (1/2) Ug^2 (7/6)^2 the irreversible loss of the orifice, S a smooth
// step over x in [1.5, 2.5], P_ref = K_loss + (1/2) U0^2, the stagnation rise on the faces that face
// the flow
//   p_stag = 2 (1/2) U^2 max(0, wall_lo') / max(wall_lo') (exp(-(d_lo / 0.06)^2) + exp(-(d_hi / 0.06)^2))
// (d_lo, d_hi: distances above the lower and below the upper wall), and each vortex core's deficit
// p_vortex = -ln 2 (Gamma / (2 pi rc))^2 exp(-r^2 / rc^2) (Lamb-Oseen's exact central value).

struct FlowSample {
  double pressure = 0;
  glm::dvec3 velocity{0, 0, 0};
};

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

FlowSample evaluateFlow(const glm::dvec3& p) {
  constexpr double kU0 = 1.0;
  constexpr double kProfile = 7.0 / 6.0;
  constexpr double kJetSpread = 0.1;
  constexpr double kWallLayer = 0.06;
  constexpr double kStagnationGain = 2.0;
  constexpr int kVortices = 5;

  const double x = p.x, y = p.y, z = p.z;
  const double amplitude = toothAmplitude(z);
  const double lo = amplitude * bump(x);
  const double h = kHeight - 2 * lo;
  const double eta = std::clamp((y - lo) / h, 0.0, 1.0);
  const double t = 2 * eta - 1;
  const double t2 = t * t, t6 = t2 * t2 * t2, t8 = t6 * t2;
  const double damping = 1 - t8;
  const double slope = amplitude * bumpSlope(x);

  const double bulk = kU0 * kHeight / h;
  const double u_channel = bulk * kProfile * (1 - t6);

  const double h_gap = kHeight - 2 * amplitude;
  const double u_gap = kU0 * kHeight / h_gap * kProfile;
  const double b0 = 0.45 * h_gap;
  const auto jetWidth = [&](double xx) { return b0 + kJetSpread * std::max(0.0, xx - kToothX); };
  const auto jetCentre = [&](double xx) { return u_gap * std::sqrt(b0 / jetWidth(xx)); };
  const double yc = 0.5 * kHeight;
  const double a = (y - yc) / jetWidth(x);
  const double sech2 = std::abs(a) > 30 ? 0.0 : 1 / (std::cosh(a) * std::cosh(a));
  const double u_jet = jetCentre(x) * sech2;
  const double w_jet = smoothstep(kToothX, kToothX + 0.35, x) * (1 - smoothstep(3.3, 4.0, x));

  const double u_main = (1 - w_jet) * u_channel + w_jet * damping * u_jet;
  glm::dvec3 vel{u_main, -t * slope * u_main, 0};

  const double k_loss = 0.35 * 0.5 * u_gap * u_gap;
  const double u_core = (1 - w_jet) * bulk + w_jet * u_jet;
  double pressure =
      k_loss + 0.5 * kU0 * kU0 - k_loss * smoothstep(kToothX, kToothX + 1.0, x) - 0.5 * u_core * u_core;

  const double slope_max = amplitude * std::sqrt(2.0) / kToothUp * std::exp(-0.5);
  const double facing = std::max(0.0, slope) / slope_max;
  const double d_lo = (y - lo) / kWallLayer, d_hi = (kHeight - lo - y) / kWallLayer;
  pressure +=
      kStagnationGain * 0.5 * bulk * bulk * facing * (std::exp(-d_lo * d_lo) + std::exp(-d_hi * d_hi));

  // The spanwise phase of vortex n is 2 pi z + 1.7 n; its sine and cosine come from those of 2 pi z
  // by the angle-sum formulas (this function runs once per node, 10^7 times for a large dataset).
  static const auto kPhaseShift = [] {
    std::array<std::array<double, 2>, kVortices> table{};
    for (int n = 0; n < kVortices; ++n) table[n] = {std::sin(1.7 * n), std::cos(1.7 * n)};
    return table;
  }();
  const double sin_z = std::sin(kTwoPi * z / kDepth), cos_z = std::cos(kTwoPi * z / kDepth);
  glm::dvec3 swirl{0, 0, 0};
  for (int n = 0; n < kVortices; ++n) {
    const double xn = kToothX + 0.45 + 0.42 * n;
    const double rc = 0.05 + 0.02 * n;
    const double dx = x - xn;
    // Beyond 25 core radii the envelope is below e^-40: nothing a float field could hold.
    if (dx * dx > 625 * rc * rc) continue;
    const double side = n % 2 == 0 ? 1.0 : -1.0;
    const double sin_phase = sin_z * kPhaseShift[n][1] + cos_z * kPhaseShift[n][0];
    const double cos_phase = cos_z * kPhaseShift[n][1] - sin_z * kPhaseShift[n][0];
    const double strength = 1 + 0.3 * cos_phase;
    const double yn = yc + side * (jetWidth(xn) + rc) + 0.03 * sin_phase;
    const double v_peak = 0.4 * jetCentre(xn) * std::exp(-0.25 * n) * strength;
    const double circulation = side * kTwoPi * rc * v_peak / 0.638;
    const double dy = y - yn;
    const double r2 = dx * dx + dy * dy;
    const double q = r2 / (rc * rc);
    // (1 - exp(-q)) / r^2, with its series near the axis where the quotient loses precision.
    const double core = q < 1e-8 ? (1 - 0.5 * q) / (rc * rc) : -std::expm1(-q) / r2;
    const double envelope = std::exp(-q / 16);
    const double e2 = envelope * envelope, e4 = e2 * e2, e8 = e4 * e4;
    const double gauss = e8 * e8;  // exp(-q)
    const double c = circulation / kTwoPi * core * envelope;
    swirl += glm::dvec3{-c * dy, c * dx, 0.2 * v_peak * sin_phase * gauss};
    const double core_speed = circulation / (kTwoPi * rc);
    pressure -= std::numbers::ln2 * core_speed * core_speed * gauss;
  }
  vel += damping * swirl;
  return {pressure, vel};
}

// ---- Mesh layout ------------------------------------------------------------------------------------

// The structured grid: coarse cells ni x nj x nk; coarse slabs [i0, i1) refined r x r x r. "Slabs" are
// the layers of cells along x at their own level: i0 coarse, (i1 - i0) r fine, ni - i1 coarse.
// "Faces" are the planes between slabs; face g is the left face of slab g. Node positions along x are
// counted in fine units (1 / r of a coarse cell).
struct Layout {
  int ni = 0, nj = 0, nk = 0, r = 2;
  int i0 = 0, i1 = 0;

  int64_t fineSlabs() const { return int64_t(i1 - i0) * r; }
  int64_t slabs() const { return ni + fineSlabs() - (i1 - i0); }
  int level(int64_t s) const { return s >= i0 && s < i0 + fineSlabs() ? r : 1; }
  int faceLevel(int64_t g) const {
    int l = 1;
    if (g > 0) l = std::max(l, level(g - 1));
    if (g < slabs()) l = std::max(l, level(g));
    return l;
  }
  int64_t faceX(int64_t g) const {  // in fine units
    if (g <= i0) return g * r;
    if (g <= i0 + fineSlabs()) return int64_t(i0) * r + (g - i0);
    return (i1 + (g - i0 - fineSlabs())) * int64_t(r);
  }
  uint64_t coarseSlabCells() const { return uint64_t(nj) * nk; }
  uint64_t fineSlabCells() const { return coarseSlabCells() * r * r; }
  uint64_t firstHex(int64_t s) const {
    if (s <= i0) return uint64_t(s) * coarseSlabCells();
    const uint64_t a = uint64_t(i0) * coarseSlabCells();
    if (s <= i0 + fineSlabs()) return a + uint64_t(s - i0) * fineSlabCells();
    return a + uint64_t(fineSlabs()) * fineSlabCells() + uint64_t(s - i0 - fineSlabs()) * coarseSlabCells();
  }
  uint64_t hexes() const { return firstHex(slabs()); }
  int64_t slabOf(uint64_t hex) const {
    const uint64_t a = uint64_t(i0) * coarseSlabCells();
    const uint64_t b = a + uint64_t(fineSlabs()) * fineSlabCells();
    if (hex < a) return int64_t(hex / coarseSlabCells());
    if (hex < b) return i0 + int64_t((hex - a) / fineSlabCells());
    return i0 + fineSlabs() + int64_t((hex - b) / coarseSlabCells());
  }
};

Layout makeLayout(int ni, int nj, int nk, int r) {
  Layout l;
  l.ni = ni;
  l.nj = nj;
  l.nk = nk;
  l.r = r;
  // Coarse slab i is refined if its centre (i + 1/2) L / ni lies in [kRefineX0, kRefineX1].
  l.i0 = std::max(0, int(std::ceil(kRefineX0 * ni / kLength - 0.5)));
  l.i1 = std::min(ni, int(std::floor(kRefineX1 * ni / kLength - 0.5)) + 1);
  if (l.i1 <= l.i0) {  // too coarse for the window: refine the slab holding the crest
    l.i0 = std::min(ni - 1, int(kToothX * ni / kLength));
    l.i1 = l.i0 + 1;
  }
  return l;
}

constexpr int kMinNi = 8, kMinNjk = 2;

// The grid whose hexahedron count is closest to the target, with coarse cells near cubes in the open
// channel (dx ~ dy ~ dz): the count error decides first, the aspect breaks near-ties.
Layout chooseLayout(uint64_t target_hexes, int r) {
  const double refined_fraction = (kRefineX1 - kRefineX0) / kLength;
  const double per_coarse = 1 + refined_fraction * (r * r * r - 1);
  const double n_est = std::cbrt(double(target_hexes) / (kLength / kHeight * per_coarse));
  Layout best;
  double best_score = std::numeric_limits<double>::infinity();
  const int nj_lo = std::max(kMinNjk, int(n_est) - 2), nj_hi = std::max(kMinNjk, int(n_est) + 3);
  for (int nj = nj_lo; nj <= nj_hi; ++nj) {
    for (int nk = std::max(kMinNjk, nj - 1); nk <= nj + 1; ++nk) {
      const double ni_est = double(target_hexes) / (double(nj) * nk * per_coarse);
      for (int ni = std::max(kMinNi, int(ni_est) - 4); ni <= std::max(kMinNi, int(ni_est) + 4); ++ni) {
        const Layout l = makeLayout(ni, nj, nk, r);
        const double err = std::abs(double(l.hexes()) - double(target_hexes)) / double(target_hexes);
        const double aspect = std::abs(std::log(ni * kHeight / (kLength * nj))) +
                              std::abs(std::log(nk * kHeight / (kDepth * nj)));
        const double score = err + 0.002 * aspect;
        if (score < best_score) {
          best_score = score;
          best = l;
        }
      }
    }
  }
  return best;
}

// How each hexahedron of the structured order becomes output cells.
enum class Split { Hex, Wedges, Pyramids, Tets };

Split splitOf(AirflowCellType type, uint64_t hex) {
  switch (type) {
    case AirflowCellType::Hex:
      return Split::Hex;
    case AirflowCellType::Tet:
      return Split::Tets;
    case AirflowCellType::Mixed:
      break;
  }
  // Cycling by index mixes the types finely in space and puts all four in every run of 4 hexahedra.
  constexpr Split kCycle[] = {Split::Hex, Split::Wedges, Split::Pyramids, Split::Tets};
  return kCycle[hex % 4];
}

constexpr int cellsOf(Split s) {
  switch (s) {
    case Split::Hex:
      return 1;
    case Split::Wedges:
      return 2;
    case Split::Pyramids:
      return 6;
    case Split::Tets:
      return 6;
  }
  return 0;
}

double cellsPerHex(AirflowCellType type) {
  switch (type) {
    case AirflowCellType::Hex:
      return 1;
    case AirflowCellType::Tet:
      return 6;
    case AirflowCellType::Mixed:
      break;
  }
  return (cellsOf(Split::Hex) + cellsOf(Split::Wedges) + cellsOf(Split::Pyramids) + cellsOf(Split::Tets)) /
         4.0;
}

// Decompositions in VTK hexahedron node numbering (0-3 bottom counter-clockwise seen from above, 4-7
// above them). Freudenthal split: the tetrahedra (000, e_a, e_a + e_b, 111) for the six axis orders
// (a, b, c), nodes 1 and 2 exchanged for the odd orders so that each has (0,1,2) facing node 3. It
// is translation invariant, so neighbouring split hexahedra share their face diagonals.
constexpr std::array<std::array<uint8_t, 4>, 6> kTets{{
    {0, 1, 2, 6},  // x y z
    {0, 5, 1, 6},  // x z y (odd)
    {0, 2, 3, 6},  // y x z (odd)
    {0, 3, 7, 6},  // y z x
    {0, 4, 5, 6},  // z x y
    {0, 7, 4, 6},  // z y x (odd)
}};
// Two wedges split along the diagonal plane 0-2-6-4, extruded along z. VTK orders a wedge with its
// base (0,1,2) facing away from (3,4,5), hence the bottom triangles clockwise seen from above.
constexpr std::array<std::array<uint8_t, 6>, 2> kWedges{{{0, 2, 1, 4, 6, 5}, {0, 3, 2, 4, 7, 6}}};
// Six pyramids, one per face, around an extra node at the centre; each base faces the apex (inward).
constexpr std::array<std::array<uint8_t, 4>, 6> kPyramidBases{
    {{0, 3, 7, 4}, {1, 5, 6, 2}, {0, 4, 5, 1}, {3, 2, 6, 7}, {0, 1, 2, 3}, {4, 7, 6, 5}}};

// ---- Parameters -------------------------------------------------------------------------------------

const char* cellTypeOption(AirflowCellType t) {
  switch (t) {
    case AirflowCellType::Hex:
      return "hex";
    case AirflowCellType::Tet:
      return "tet";
    case AirflowCellType::Mixed:
      return "mixed";
  }
  return "?";
}

// The layout for valid parameters; InputError (keyed by the parameter) otherwise.
Layout layoutFor(const AirflowParams& params) {
  const FileLoc where{"airflow", -1, -1, ""};
  auto keyed = [&](const char* key) {
    FileLoc l = where;
    l.key = key;
    return l;
  };
  if (params.refine != 2 && params.refine != 3)
    throw InputError(keyed("refine"), "expected 2 (8x) or 3 (27x), found " + std::to_string(params.refine));
  constexpr int kMaxParts = 1 << 24;  // the partition field of a GlobalCellId
  if (params.parts < 1 || params.parts >= kMaxParts)
    throw InputError(keyed("parts"), "expected 1 to " + std::to_string(kMaxParts - 1) +
                                         " partitions, found " + std::to_string(params.parts));
  const double per_hex = cellsPerHex(params.cell_type);
  const uint64_t target = std::max<uint64_t>(1, uint64_t(std::llround(double(params.cells) / per_hex)));
  const Layout smallest = makeLayout(kMinNi, kMinNjk, kMinNjk, params.refine);
  // Every partition needs one hexahedron, and with mixed cells one run of four (all types present).
  const uint64_t per_part = params.cell_type == AirflowCellType::Mixed ? 4 : 1;
  const uint64_t min_hexes = std::max(smallest.hexes(), per_part * uint64_t(params.parts));
  if (target < min_hexes) {
    const uint64_t min_cells = uint64_t(std::ceil(double(min_hexes) * per_hex));
    throw InputError(keyed("cells"),
                     std::to_string(params.cells) + " cells is too few for the airflow mesh with " +
                         cellTypeOption(params.cell_type) + " cells, refine " +
                         std::to_string(params.refine) + " and " + std::to_string(params.parts) +
                         " partitions: expected at least " + std::to_string(min_cells));
  }
  return chooseLayout(target, params.refine);
}

// ---- Partition generation ---------------------------------------------------------------------------

// Local node ids of one face's lattice ((nj l + 1) x (nk l + 1) at the face's level l), created on
// first use, so that a partition holds only the nodes its cells use.
struct FaceNodes {
  int level = 1;
  int nk_nodes = 0;
  std::vector<uint32_t> ids;
};

constexpr uint32_t kNoNode = std::numeric_limits<uint32_t>::max();

// Geometry of partition `part` (no fields).
Partition buildGeometry(const Layout& layout, const AirflowParams& params, int part) {
  const uint64_t total = layout.hexes();
  const uint64_t h_begin = total * uint64_t(part) / uint64_t(params.parts);
  const uint64_t h_end = total * uint64_t(part + 1) / uint64_t(params.parts);
  const int64_t s_first = layout.slabOf(h_begin), s_last = layout.slabOf(h_end - 1);

  Partition out;
  out.index = uint32_t(part);
  out.source = "airflow partition " + std::to_string(part) + " (generated)";

  std::vector<FaceNodes> faces;
  size_t max_points = 0;
  for (int64_t g = s_first; g <= s_last + 1; ++g) {
    FaceNodes f;
    f.level = layout.faceLevel(g);
    f.nk_nodes = layout.nk * f.level + 1;
    f.ids.assign(size_t(layout.nj * f.level + 1) * size_t(f.nk_nodes), kNoNode);
    max_points += f.ids.size();
    faces.push_back(std::move(f));
  }
  // Reserve exactly what the cells need (growth by doubling would double the peak memory).
  uint64_t cells = 0, nodes = 0;
  for (uint64_t h = h_begin; h < h_end; ++h) {
    const Split s = splitOf(params.cell_type, h);
    cells += uint64_t(cellsOf(s));
    nodes += s == Split::Hex ? 8 : s == Split::Wedges ? 12 : s == Split::Pyramids ? 30 : 24;
    if (s == Split::Pyramids) ++max_points;
  }
  out.types.reserve(cells);
  out.offsets.reserve(cells + 1);
  out.connectivity.reserve(nodes);
  out.points.reserve(max_points);

  auto node = [&](int64_t g, int64_t jj, int64_t kk) -> uint32_t {
    FaceNodes& f = faces[size_t(g - s_first)];
    uint32_t& id = f.ids[size_t(jj) * size_t(f.nk_nodes) + size_t(kk)];
    if (id == kNoNode) {
      TESSERA_CHECK_LT(out.points.size(), size_t(kNoNode));
      id = uint32_t(out.points.size());
      const double x = kLength * double(layout.faceX(g)) / double(layout.r * layout.ni);
      const double z = kDepth * double(kk) / double(layout.nk * f.level);
      const double eta = double(jj) / double(layout.nj * f.level);
      const double lo = wallLo(x, z);
      out.points.push_back({x, lo + channelHeight(x, z) * stretch(eta), z});
    }
    return id;
  };

  std::array<uint32_t, 8> hex{};
  std::array<uint32_t, 6> wedge{};
  std::array<uint32_t, 5> pyramid{};
  std::array<uint32_t, 4> tet{};
  for (uint64_t h = h_begin; h < h_end; ++h) {
    const int64_t s = layout.slabOf(h);
    const int lv = layout.level(s);
    const uint64_t q = h - layout.firstHex(s);
    const int64_t nk_cells = int64_t(layout.nk) * lv;
    const int64_t j = int64_t(q) / nk_cells, k = int64_t(q) % nk_cells;
    // VTK hexahedron corners: (dx, dy, dz) = 000 100 110 010 001 101 111 011.
    constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    for (int c = 0; c < 8; ++c) {
      const int64_t g = s + kCorner[c][0];
      const int64_t scale = layout.faceLevel(g) / lv;  // a coarse cell's nodes on a fine face
      hex[c] = node(g, (j + kCorner[c][1]) * scale, (k + kCorner[c][2]) * scale);
    }
    switch (splitOf(params.cell_type, h)) {
      case Split::Hex:
        out.addCell(CellType::Hexahedron, hex);
        break;
      case Split::Wedges:
        for (const auto& w : kWedges) {
          for (int i = 0; i < 6; ++i) wedge[i] = hex[w[i]];
          out.addCell(CellType::Wedge, wedge);
        }
        break;
      case Split::Pyramids: {
        glm::dvec3 centre{0, 0, 0};
        for (uint32_t id : hex) centre += out.points[id];
        out.points.push_back(centre / 8.0);
        pyramid[4] = uint32_t(out.points.size() - 1);
        for (const auto& b : kPyramidBases) {
          for (int i = 0; i < 4; ++i) pyramid[i] = hex[b[i]];
          out.addCell(CellType::Pyramid, pyramid);
        }
        break;
      }
      case Split::Tets:
        for (const auto& t : kTets) {
          for (int i = 0; i < 4; ++i) tet[i] = hex[t[i]];
          out.addCell(CellType::Tetra, tet);
        }
        break;
    }
  }
  return out;
}

std::string pieceName(int part, int parts) {
  const int width = std::max<int>(2, int(std::to_string(parts - 1).size()));
  std::string digits = std::to_string(part);
  return "airflow_" + std::string(size_t(std::max<int>(0, width - int(digits.size()))), '0') + digits +
         ".vtu";
}

}  // namespace

Partition makeAirflowPartition(const AirflowParams& params, int part, const std::string& field) {
  const Layout layout = layoutFor(params);
  if (part < 0 || part >= params.parts)
    throw InputError(FileLoc{"airflow", -1, -1, "part"}, "expected a partition index 0 to " +
                                                             std::to_string(params.parts - 1) + ", found " +
                                                             std::to_string(part));
  if (!field.empty() && field != "pressure" && field != "velocity")
    throw InputError(FileLoc{"airflow", -1, -1, "field"},
                     "unknown field '" + field + "'; the airflow dataset has \"pressure\" and \"velocity\"");
  Partition p = buildGeometry(layout, params, part);
  if (!field.empty()) {
    p.scalars.resize(p.points.size());
    for (size_t i = 0; i < p.points.size(); ++i) {
      const FlowSample f = evaluateFlow(p.points[i]);
      p.scalars[i] = float(field == "pressure" ? f.pressure : glm::length(f.velocity));
    }
  }
  return p;
}

std::map<CellType, uint64_t> airflowCellCounts(const AirflowParams& params) {
  const uint64_t hexes = layoutFor(params).hexes();
  switch (params.cell_type) {
    case AirflowCellType::Hex:
      return {{CellType::Hexahedron, hexes}};
    case AirflowCellType::Tet:
      return {{CellType::Tetra, 6 * hexes}};
    case AirflowCellType::Mixed:
      break;
  }
  // Hexahedra with index % 4 == c, for the cycle hex, wedges, pyramids, tets.
  auto with = [&](uint64_t c) { return hexes > c ? (hexes - c + 3) / 4 : 0; };
  return {{CellType::Hexahedron, with(0)},
          {CellType::Wedge, 2 * with(1)},
          {CellType::Pyramid, 6 * with(2)},
          {CellType::Tetra, 6 * with(3)}};
}

std::string writeAirflow(const AirflowParams& params, const std::string& out_dir) {
  const Layout layout = layoutFor(params);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw RuntimeError("cannot create directory " + out_dir + ": " + ec.message());

  // zlib level 1: on this data level 6 takes about 4x as long for files only ~8% smaller. The .pvtu
  // is written last, so an interrupted run leaves no index pointing at missing pieces.
  VtuWriteOptions options;
  options.compression_level = 1;
  const std::vector<VtuFieldDecl> decls{{"pressure", 1}, {"velocity", 3}};
  std::vector<std::string> pieces;
  std::vector<float> pressure, velocity;
  for (int part = 0; part < params.parts; ++part) {
    const Partition p = buildGeometry(layout, params, part);
    pressure.resize(p.points.size());
    velocity.resize(3 * p.points.size());
    for (size_t i = 0; i < p.points.size(); ++i) {
      const FlowSample f = evaluateFlow(p.points[i]);
      pressure[i] = float(f.pressure);
      for (int c = 0; c < 3; ++c) velocity[3 * i + c] = float(f.velocity[c]);
    }
    const VtuPointField fields[] = {{"pressure", 1, pressure}, {"velocity", 3, velocity}};
    pieces.push_back(pieceName(part, params.parts));
    writeVtu((std::filesystem::path(out_dir) / pieces.back()).string(), VtuMesh::of(p), fields, options);
  }
  const std::string pvtu = (std::filesystem::path(out_dir) / "airflow.pvtu").string();
  writePvtu(pvtu, pieces, decls);
  return pvtu;
}

}  // namespace tessera
