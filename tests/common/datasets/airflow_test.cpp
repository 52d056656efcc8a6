// The synthetic airflow dataset: determinism, cell counts, partition balance, refinement in the gap,
// positive cell volumes for every cell type, plausible fields, and agreement between the generated
// partitions and the files written.
#include "common/datasets/airflow.h"

#include "support/catch.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <span>

#include <glm/geometric.hpp>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "compute/model/cell_geometry.h"
#include "tests/support/test_paths.h"

using namespace tessera;
namespace fs = std::filesystem;

namespace {

std::string scratchDir(const std::string& name) {
  const fs::path dir = fs::path(test::binaryPath("test_output/airflow")) / name;
  fs::remove_all(dir);
  return dir.string();
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

AirflowParams params(uint64_t cells, int parts, AirflowCellType type, int refine = 2) {
  AirflowParams p;
  p.cells = cells;
  p.parts = parts;
  p.cell_type = type;
  p.refine = refine;
  return p;
}

uint64_t total(const std::map<CellType, uint64_t>& counts) {
  uint64_t n = 0;
  for (const auto& [t, c] : counts) n += c;
  return n;
}

// Boundary faces of each type in VTK node order, each counter-clockwise seen from outside the cell
// (VTK's conventions: tetra (0,1,2) faces node 3, wedge (0,1,2) faces away from (3,4,5), pyramid
// base faces the apex, hexahedron 0-1-2-3 faces 4-5-6-7).
std::vector<std::vector<int>> outwardFaces(CellType t) {
  switch (t) {
    case CellType::Tetra:
      return {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
    case CellType::Hexahedron:
      return {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}};
    case CellType::Wedge:
      return {{0, 1, 2}, {3, 5, 4}, {0, 3, 4, 1}, {1, 4, 5, 2}, {0, 2, 5, 3}};
    case CellType::Pyramid:
      return {{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  }
  return {};
}

// Splits the cell into tetrahedra joining its centroid to every boundary triangle (quadrilaterals
// split into four around their centres). Returns the smallest and the total signed volume: all
// pieces are positive only if every face is oriented outward as VTK expects.
std::pair<double, double> tetSplitVolume(const Partition& p, size_t c) {
  const auto nodes = p.cellNodes(c);
  glm::dvec3 centre{0, 0, 0};
  for (uint32_t n : nodes) centre += p.points[n];
  centre /= double(nodes.size());
  double smallest = std::numeric_limits<double>::infinity(), sum = 0;
  auto tet = [&](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& d) {
    const double v = glm::dot(a - centre, glm::cross(b - centre, d - centre)) / 6;
    smallest = std::min(smallest, v);
    sum += v;
  };
  for (const auto& f : outwardFaces(p.types[c])) {
    if (f.size() == 3) {
      tet(p.points[nodes[f[0]]], p.points[nodes[f[1]]], p.points[nodes[f[2]]]);
      continue;
    }
    glm::dvec3 fc{0, 0, 0};
    for (int i : f) fc += p.points[nodes[i]];
    fc /= 4.0;
    for (int i = 0; i < 4; ++i) tet(p.points[nodes[f[i]]], p.points[nodes[f[(i + 1) % 4]]], fc);
  }
  return {smallest, sum};
}

std::vector<glm::dvec3> cellPoints(const Partition& p, size_t c) {
  std::vector<glm::dvec3> out;
  for (uint32_t n : p.cellNodes(c)) out.push_back(p.points[n]);
  return out;
}

}  // namespace

TEST_CASE("generating the airflow dataset twice gives byte-identical files") {
  const auto type = GENERATE(AirflowCellType::Hex, AirflowCellType::Mixed);
  const AirflowParams p = params(20000, 3, type);
  const std::string a = writeAirflow(p, scratchDir("twice_a"));
  const std::string b = writeAirflow(p, scratchDir("twice_b"));
  CHECK(fs::path(a).filename() == "airflow.pvtu");
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(a).parent_path())) {
    const fs::path other = fs::path(b).parent_path() / entry.path().filename();
    REQUIRE(fs::exists(other));
    CHECK(slurp(entry.path()) == slurp(other));
    ++files;
  }
  CHECK(files == 4);  // the .pvtu and three pieces
  const Partition x = makeAirflowPartition(p, 1, "velocity"), y = makeAirflowPartition(p, 1, "velocity");
  CHECK(x.points == y.points);
  CHECK(x.connectivity == y.connectivity);
  CHECK(x.scalars == y.scalars);
}

TEST_CASE("the airflow cell count is within 3% of the target") {
  const auto type = GENERATE(AirflowCellType::Hex, AirflowCellType::Tet, AirflowCellType::Mixed);
  const int refine = GENERATE(2, 3);
  for (uint64_t target : {5000ull, 48000ull, 333333ull, 1000000ull, 10000000ull, 100000000ull}) {
    const AirflowParams p = params(target, 16, type, refine);
    const auto counts = airflowCellCounts(p);
    INFO("target " << target << " refine " << refine);
    CHECK(std::abs(double(total(counts)) - double(target)) <= 0.03 * double(target));
    if (target > 50000) continue;
    // The partitions really hold these counts.
    std::map<CellType, uint64_t> generated;
    for (int part = 0; part < p.parts; ++part) {
      const Partition q = makeAirflowPartition(p, part, "");
      for (CellType t : q.types) ++generated[t];
    }
    CHECK(generated == counts);
  }
}

TEST_CASE("every airflow partition is non-empty and the partitions are balanced") {
  const auto type = GENERATE(AirflowCellType::Hex, AirflowCellType::Tet, AirflowCellType::Mixed);
  const int parts = GENERATE(1, 7, 16);
  const AirflowParams p = params(60000, parts, type);
  size_t smallest = SIZE_MAX, largest = 0;
  for (int part = 0; part < parts; ++part) {
    const Partition q = makeAirflowPartition(p, part, "pressure");
    CHECK(q.index == uint32_t(part));
    CHECK(q.first_local == 0);
    CHECK(q.scalars.size() == q.points.size());
    CHECK(q.cellCount() > 0);
    // Every node is used by a cell and every node index is in range.
    std::vector<bool> used(q.points.size(), false);
    for (uint32_t n : q.connectivity) {
      REQUIRE(n < q.points.size());
      used[n] = true;
    }
    CHECK(std::count(used.begin(), used.end(), false) == 0);
    smallest = std::min(smallest, q.cellCount());
    largest = std::max(largest, q.cellCount());
  }
  // Partitions hold equal numbers of hexahedra (+-1) before splitting. A tet partition is then +-6
  // cells; a mixed one also depends on where its run starts in the cycle of 1, 2, 6, 6 cells per
  // hexahedron (up to 5 more for the last partial cycle), so +-12 bounds it.
  const size_t slack = type == AirflowCellType::Hex ? 1 : type == AirflowCellType::Tet ? 6 : 12;
  CHECK(largest - smallest <= slack);
}

TEST_CASE("the airflow cells in the narrow gap are refined") {
  const int refine = GENERATE(2, 3);
  const AirflowParams p = params(100000, 4, AirflowCellType::Hex, refine);
  // Extent along x of the cells whose centre lies in the gap (x in [1.4, 1.6]) and upstream
  // (x in [0.2, 0.8]): the mesh is uniform in x apart from the refinement.
  double gap_max = 0, upstream_min = 1e300;
  for (int part = 0; part < p.parts; ++part) {
    const Partition q = makeAirflowPartition(p, part, "");
    for (size_t c = 0; c < q.cellCount(); ++c) {
      double lo = 1e300, hi = -1e300;
      for (const auto& x : cellPoints(q, c)) {
        lo = std::min(lo, x.x);
        hi = std::max(hi, x.x);
      }
      const double mid = 0.5 * (lo + hi);
      if (mid > 1.4 && mid < 1.6) gap_max = std::max(gap_max, hi - lo);
      if (mid > 0.2 && mid < 0.8) upstream_min = std::min(upstream_min, hi - lo);
    }
  }
  REQUIRE(gap_max > 0);
  CHECK(gap_max == Approx(upstream_min / refine).epsilon(1e-9));
}

TEST_CASE("every airflow cell of every type has positive volume and the cells fill the channel") {
  const auto type = GENERATE(AirflowCellType::Hex, AirflowCellType::Tet, AirflowCellType::Mixed);
  const int refine = GENERATE(2, 3);
  const AirflowParams p = params(40000, 5, type, refine);
  double volume = 0;
  std::map<CellType, size_t> checked;
  for (int part = 0; part < p.parts; ++part) {
    const Partition q = makeAirflowPartition(p, part, "");
    for (size_t c = 0; c < q.cellCount(); ++c) {
      const auto [smallest, sum] = tetSplitVolume(q, c);
      INFO("partition " << part << " cell " << c << " " << cellTypeName(q.types[c]));
      REQUIRE(smallest > 0);
      const auto nodes = cellPoints(q, c);
      REQUIRE(geom::isValid(q.types[c], nodes));
      REQUIRE(geom::volume(q.types[c], nodes) == Approx(sum).epsilon(0.02));
      volume += sum;
      ++checked[q.types[c]];
    }
  }
  // The channel's volume from the geometry: length 4 x height 1 x depth 1, less the two teeth, each
  // of height 0.44 (its spanwise waviness averages out) and a half-Gaussian profile of widths 0.25
  // and 0.45: tooth area = 0.44 sqrt(pi) / 2 (0.25 + 0.45).
  const double channel = 4.0 - 2 * 0.44 * std::sqrt(std::numbers::pi) / 2 * (0.25 + 0.45);
  CHECK(volume == Approx(channel).epsilon(0.002));
  CHECK(checked.size() == (type == AirflowCellType::Mixed ? 4u : 1u));
}

TEST_CASE("a mixed airflow has all four cell types in every partition") {
  const AirflowParams p = params(30000, 16, AirflowCellType::Mixed, 3);
  std::map<CellType, uint64_t> all;
  for (int part = 0; part < p.parts; ++part) {
    std::map<CellType, uint64_t> here;
    for (CellType t : makeAirflowPartition(p, part, "").types) ++here[t];
    CHECK(here.size() == 4);
    for (const auto& [t, n] : here) {
      CHECK(n > 0);
      all[t] += n;
    }
  }
  CHECK(all == airflowCellCounts(p));
}

TEST_CASE("the airflow pressure peaks on the upstream tooth faces and the speed in the gap") {
  const AirflowParams p = params(200000, 8, AirflowCellType::Hex, 2);
  struct Extreme {
    double value;
    glm::dvec3 at;
    int part;
  };
  Extreme p_max{-1e300, {}, 0}, p_min{1e300, {}, 0}, speed_max{-1e300, {}, 0};
  double upstream_sum = 0, downstream_sum = 0;
  size_t upstream_n = 0, downstream_n = 0;
  for (int part = 0; part < p.parts; ++part) {
    const Partition pressure = makeAirflowPartition(p, part, "pressure");
    const Partition speed = makeAirflowPartition(p, part, "velocity");
    REQUIRE(speed.points == pressure.points);
    for (size_t i = 0; i < pressure.points.size(); ++i) {
      const glm::dvec3& x = pressure.points[i];
      const double v = pressure.scalars[i], s = speed.scalars[i];
      REQUIRE(std::isfinite(v));
      REQUIRE(std::isfinite(s));
      REQUIRE(s >= 0);
      if (v > p_max.value) p_max = {v, x, part};
      if (v < p_min.value) p_min = {v, x, part};
      if (s > speed_max.value) speed_max = {s, x, part};
      if (x.x < 0.5) upstream_sum += v, ++upstream_n;
      if (x.x > 3.5) downstream_sum += v, ++downstream_n;
    }
  }
  // The walls at the maximum's (x, z): the lowest and highest node of its mesh column.
  const Partition column = makeAirflowPartition(p, p_max.part, "");
  double wall_lo = 1e300, wall_hi = -1e300;
  for (const auto& x : column.points) {
    if (x.x != p_max.at.x || x.z != p_max.at.z) continue;
    wall_lo = std::min(wall_lo, x.y);
    wall_hi = std::max(wall_hi, x.y);
  }
  INFO("pressure max " << p_max.value << " at " << p_max.at.x << " " << p_max.at.y << " " << p_max.at.z);
  CHECK(p_max.at.x > 1.0);
  CHECK(p_max.at.x < 1.5);  // on the upstream faces of the teeth (crest at x = 1.5)
  CHECK(std::min(p_max.at.y - wall_lo, wall_hi - p_max.at.y) < 0.02);
  INFO("pressure min " << p_min.value << " at " << p_min.at.x << " " << p_min.at.y);
  CHECK(p_min.at.x > 1.3);  // in the gap, the jet or a vortex core behind the teeth
  CHECK(p_min.at.x < 3.6);
  CHECK(upstream_sum / double(upstream_n) > downstream_sum / double(downstream_n));
  INFO("speed max " << speed_max.value << " at " << speed_max.at.x << " " << speed_max.at.y);
  CHECK(speed_max.at.x > 1.4);
  CHECK(speed_max.at.x < 1.6);
  CHECK(std::abs(speed_max.at.y - 0.5) < 0.05);
  // Mass conservation: the peak speed in the 12%-high gap is several times the inlet's bulk speed 1.
  CHECK(speed_max.value > 6);
  CHECK(speed_max.value < 15);
}

TEST_CASE("the airflow files read back as the partitions makeAirflowPartition generates") {
  const AirflowParams p = params(15000, 3, AirflowCellType::Mixed, 2);
  const std::string pvtu = writeAirflow(p, scratchDir("readback"));
  const auto sources = resolveDataset({pvtu});
  REQUIRE(sources.size() == 3);
  for (int part = 0; part < p.parts; ++part) {
    CHECK(fs::path(sources[size_t(part)].path).filename() == "airflow_0" + std::to_string(part) + ".vtu");
    ReadOptions options;
    options.field = "pressure";
    const Partition file = readPartition(sources[size_t(part)], options);
    const Partition made = makeAirflowPartition(p, part, "pressure");
    CHECK(file.index == made.index);
    CHECK(file.points == made.points);
    CHECK(file.types == made.types);
    CHECK(file.offsets == made.offsets);
    CHECK(file.connectivity == made.connectivity);
    CHECK(file.scalars == made.scalars);
    options.field = "velocity";
    const Partition file_speed = readPartition(sources[size_t(part)], options);
    const Partition made_speed = makeAirflowPartition(p, part, "velocity");
    REQUIRE(file_speed.scalars.size() == made_speed.scalars.size());
    // The file stores float components, the generator the magnitude of the double vector.
    for (size_t i = 0; i < made_speed.scalars.size(); ++i)
      REQUIRE(file_speed.scalars[i] == Approx(made_speed.scalars[i]).epsilon(1e-6).margin(1e-6));
  }
}

TEST_CASE("bad airflow parameters are input errors naming the parameter") {
  AirflowParams p = params(10000, 4, AirflowCellType::Hex);
  auto failsWith = [](const AirflowParams& q, int part, const std::string& field, const std::string& text) {
    try {
      makeAirflowPartition(q, part, field);
      FAIL("no error for " << text);
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(text) != std::string::npos);
    }
  };
  AirflowParams bad = p;
  bad.refine = 4;
  failsWith(bad, 0, "", "key 'refine'");
  bad = p;
  bad.parts = 0;
  failsWith(bad, 0, "", "key 'parts'");
  bad = p;
  bad.cells = 10;
  failsWith(bad, 0, "", "key 'cells'");
  failsWith(p, 4, "", "key 'part'");
  failsWith(p, 0, "temperature", "'temperature'");
  bad = p;
  bad.cells = 1000;
  bad.parts = 1000;  // one hexahedron each: still possible
  CHECK(total(airflowCellCounts(bad)) >= 1000);
  bad.parts = 2000;  // fewer hexahedra than partitions
  CHECK_THROWS_AS(airflowCellCounts(bad), InputError);
  bad.cell_type = AirflowCellType::Mixed;
  bad.cells = 4000;
  bad.parts = 500;  // 1067 hexahedra: fewer than a cycle of all four types per partition
  CHECK_THROWS_AS(airflowCellCounts(bad), InputError);
}
