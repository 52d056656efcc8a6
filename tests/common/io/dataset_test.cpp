#include "common/io/dataset.h"

#include "support/catch.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "common/base/error.h"
#include "tests/support/test_paths.h"
#include "tests/support/vtk_test_files.h"

using namespace tessera;
using tessera::test::contains;

namespace {

// A minimal valid legacy file: one tetrahedron with a point field "s" = base + node index.
std::string tetFile(int base) {
  std::string s = "# vtk DataFile Version 3.0\ntet\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n";
  s +=
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\nSCALARS s float 1\n";
  s += "LOOKUP_TABLE default\n";
  for (int i = 0; i < 4; ++i) s += std::to_string(base + i) + "\n";
  return s;
}

std::string resolveError(const std::vector<std::string>& args) {
  try {
    resolveDataset(args);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("resolveDataset did not throw an InputError");
  return {};
}

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Decodes a FIELD array of big-endian floats straight from an OpenFOAM legacy file, independently of
// the reader: the header line `name comps tuples float` after the section keyword, then the bytes.
std::vector<float> rawFieldArray(const std::string& bytes, const std::string& section,
                                 const std::string& header, size_t values) {
  const size_t sec = bytes.find(section);
  REQUIRE(sec != std::string::npos);
  const size_t at = bytes.find("\n" + header + "\n", sec);
  REQUIRE(at != std::string::npos);
  const size_t data = at + header.size() + 2;
  REQUIRE(data + 4 * values <= bytes.size());
  std::vector<float> out(values);
  for (size_t i = 0; i < values; ++i) {
    uint32_t u = 0;
    for (int b = 0; b < 4; ++b) u = (u << 8) | uint8_t(bytes[data + 4 * i + size_t(b)]);
    std::memcpy(&out[i], &u, 4);
  }
  return out;
}

}  // namespace

TEST_CASE("a single file resolves to one partition with index 0") {
  test::ScratchDir dir;
  const auto path = dir.write("one.vtk", tetFile(0));
  const auto sources = resolveDataset({path});
  REQUIRE(sources.size() == 1);
  CHECK(sources[0].path == path);
  CHECK(sources[0].index == 0);
}

TEST_CASE("a directory of partition files resolves in natural order, ignoring other files") {
  test::ScratchDir dir;
  for (int i : {10, 2, 1}) dir.write("case/processor" + std::to_string(i) + ".vtk", tetFile(i));
  dir.write("case/notes.txt", "not data");
  const auto sources = resolveDataset({dir.path() + "/case"});
  REQUIRE(sources.size() == 3);
  CHECK(sources[0].path == dir.path() + "/case/processor1.vtk");
  CHECK(sources[1].path == dir.path() + "/case/processor2.vtk");
  CHECK(sources[2].path == dir.path() + "/case/processor10.vtk");
  for (uint32_t i = 0; i < 3; ++i) CHECK(sources[i].index == i);
}

TEST_CASE("a directory with one .pvtu resolves to the pieces it lists, in its order") {
  test::ScratchDir dir;
  dir.write("d/p/b.vtk", tetFile(0));
  dir.write("d/p/a.vtk", tetFile(0));
  dir.write("d/p/unlisted.vtk", tetFile(0));
  dir.write("d/all.pvtu",
            "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid>\n<Piece Source=\"p/b.vtk\"/>\n"
            "<Piece Source=\"p/a.vtk\"/>\n</PUnstructuredGrid></VTKFile>\n");
  const auto sources = resolveDataset({dir.path() + "/d"});
  REQUIRE(sources.size() == 2);
  CHECK(sources[0].path == dir.path() + "/d/p/b.vtk");
  CHECK(sources[1].path == dir.path() + "/d/p/a.vtk");
  CHECK(sources[1].index == 1);
}

TEST_CASE("a .vtm resolves to its leaves in document order, nested blocks flattened, empty ones skipped") {
  test::ScratchDir dir;
  for (const char* leaf : {"a", "b", "c"}) dir.write(std::string("m/run/run_") + leaf + ".vtu", "x");
  const std::string vtm =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"vtkMultiBlockDataSet\" version=\"1.0\">\n"
      "<vtkMultiBlockDataSet>\n"
      "  <Block index=\"0\" name=\"fluid\">\n"
      "    <Block index=\"0\" name=\"inner\">\n"
      "      <DataSet index=\"0\" file=\"run/run_b.vtu\"/>\n"
      "    </Block>\n"
      "    <Piece index=\"1\"><DataSet index=\"0\" file=\"run/run_a.vtu\"/></Piece>\n"
      "    <DataSet index=\"2\"/>\n"
      "  </Block>\n"
      "  <Block index=\"1\"/>\n"
      "  <DataSet index=\"2\" name=\"last\" file=\"run/run_c.vtu\"/>\n"
      "</vtkMultiBlockDataSet>\n</VTKFile>\n";
  const auto path = dir.write("m/run.vtm", vtm);
  for (const std::string& arg : {path, dir.path() + "/m"}) {
    const auto sources = resolveDataset({arg});
    REQUIRE(sources.size() == 3);
    CHECK(sources[0].path == dir.path() + "/m/run/run_b.vtu");
    CHECK(sources[1].path == dir.path() + "/m/run/run_a.vtu");
    CHECK((sources[2].path == dir.path() + "/m/run/run_c.vtu" && sources[2].index == 2));
  }
}

TEST_CASE(".vtm errors name the file, the line, and the leaf's type") {
  test::ScratchDir dir;
  dir.write("ok.vtu", "x");
  auto vtm = [&](const std::string& name, const std::string& body) {
    return dir.write(name, "<VTKFile type=\"vtkMultiBlockDataSet\">\n<vtkMultiBlockDataSet>\n" + body +
                               "</vtkMultiBlockDataSet>\n</VTKFile>\n");
  };
  const auto surface = vtm("surface.vtm",
                           "<DataSet index=\"0\" file=\"ok.vtu\"/>\n<Block index=\"1\" "
                           "name=\"walls\">\n<DataSet index=\"0\" file=\"walls.vtp\"/>\n</Block>\n");
  CHECK(contains(resolveError({surface}),
                 surface +
                     ":5: the leaf 'walls.vtp' (in block 'walls') is a .vtp file (PolyData: points, lines "
                     "and surfaces, no volume cells); only .vtu leaves (UnstructuredGrid) can be read"));
  const auto image = vtm("image.vtm", "<DataSet index=\"0\" name=\"ct\" file=\"scan.vti\"/>\n");
  CHECK(contains(resolveError({image}),
                 image + ":3: the leaf 'scan.vti' (block 'ct') is a .vti file (ImageData)"));
  const auto empty = vtm("empty.vtm", "<Block index=\"0\"/>\n<DataSet index=\"1\"/>\n");
  CHECK(contains(resolveError({empty}), empty + ":1: the .vtm has no leaf with a file"));
  const auto missing = vtm("missing.vtm", "<DataSet index=\"0\" file=\"gone.vtu\"/>\n");
  CHECK(contains(resolveError({missing}),
                 missing + ": the leaf '" + dir.path() + "/gone.vtu' it lists does not exist"));
  const auto pvtu_as_vtm = dir.write("wrong.vtm", "<VTKFile type=\"PUnstructuredGrid\"/>\n");
  CHECK(contains(resolveError({pvtu_as_vtm}),
                 pvtu_as_vtm + ":1: unsupported multiblock type 'PUnstructuredGrid'; a .vtm must be a "
                               "vtkMultiBlockDataSet"));
  dir.write("both/a.pvtu", "<VTKFile type=\"PUnstructuredGrid\"/>");
  dir.write("both/b.vtm", "<VTKFile type=\"vtkMultiBlockDataSet\"/>");
  CHECK(contains(resolveError({dir.path() + "/both"}), "several .pvtu and .vtm files (a.pvtu, b.vtm)"));
}

TEST_CASE("several dataset arguments are concatenated and numbered in order") {
  test::ScratchDir dir;
  const auto single = dir.write("x.vtk", tetFile(0));
  dir.write("more/p1.vtk", tetFile(1));
  dir.write("more/p0.vtk", tetFile(0));
  const auto sources = resolveDataset({dir.path() + "/more", single});
  REQUIRE(sources.size() == 3);
  CHECK(sources[0].path == dir.path() + "/more/p0.vtk");
  CHECK(sources[1].path == dir.path() + "/more/p1.vtk");
  CHECK((sources[2].path == single && sources[2].index == 2));
}

TEST_CASE("dataset resolution errors name the path and the problem") {
  test::ScratchDir dir;
  const auto file = dir.write("a.vtk", tetFile(0));
  std::filesystem::create_directories(dir.path() + "/empty");
  const auto txt = dir.write("a.txt", "x");
  const auto pvtu =
      dir.write("broken.pvtu",
                "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><Piece Source=\"gone.vtu\"/>"
                "</PUnstructuredGrid></VTKFile>");
  dir.write("two/a.pvtu", "<VTKFile type=\"PUnstructuredGrid\"/>");
  dir.write("two/b.pvtu", "<VTKFile type=\"PUnstructuredGrid\"/>");

  CHECK(contains(resolveError({dir.path() + "/nope.vtk"}),
                 dir.path() + "/nope.vtk: no such file or directory"));
  CHECK(contains(resolveError({dir.path() + "/empty"}),
                 dir.path() + "/empty: the directory holds no .pvtu, .vtm, .vtu or .vtk files"));
  CHECK(contains(resolveError({txt}), txt + ": unknown extension '.txt'; expected .vtk, .vtu, .pvtu"));
  CHECK(contains(resolveError({pvtu}),
                 pvtu + ": the piece '" + dir.path() + "/gone.vtu' it lists does not exist"));
  CHECK(contains(resolveError({dir.path() + "/two"}), "several .pvtu files (a.pvtu, b.pvtu)"));
  CHECK(contains(resolveError({file, file}), file + ": this partition file is listed twice"));
  CHECK(contains(resolveError({}), "no dataset given"));
}

// Found by fuzz_pvtu and fuzz_vtm (docs/ROBUSTNESS.md): the message named only the piece.
TEST_CASE("a piece listed twice names the index files that list it") {
  test::ScratchDir dir;
  const auto piece = dir.write("p.vtu", "x");
  const auto twice =
      dir.write("twice.pvtu",
                "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><Piece Source=\"p.vtu\"/>"
                "<Piece Source=\"p.vtu\"/></PUnstructuredGrid></VTKFile>");
  const auto once =
      dir.write("once.pvtu",
                "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><Piece Source=\"p.vtu\"/>"
                "</PUnstructuredGrid></VTKFile>");
  CHECK(contains(resolveError({twice}), piece + ": this partition file is listed twice (by " + twice + ")"));
  CHECK(contains(resolveError({once, piece}),
                 piece + ": this partition file is listed twice (by " + once + " and by " + piece + ")"));
}

TEST_CASE("reading a partition sets its index and dispatches on the extension") {
  test::ScratchDir dir;
  const auto path = dir.write("t.vtk", tetFile(5));
  ReadOptions o;
  o.field = "s";
  const auto p = readPartition(PartitionSource{path, 7}, o);
  CHECK(p.index == 7);
  CHECK(p.cellId(0) == GlobalCellId::make(7, 0));
  CHECK(p.scalars == std::vector<float>{5, 6, 7, 8});
  const auto info = describePartition(PartitionSource{path, 7});
  CHECK(info.cells_by_type.at(CellType::Tetra) == 1);
  REQUIRE(info.fields.size() == 1);
  CHECK(info.fields[0].name == "s");
}

TEST_CASE("the spx dataset reads as 12936 tetrahedra over 2896 nodes with scalars from 0 to 2.254") {
  const auto sources = resolveDataset({test::testData("spx.vtk")});
  REQUIRE(sources.size() == 1);
  ReadOptions o;
  o.field = "scalars";
  const Partition p = readPartition(sources[0], o);
  REQUIRE(p.points.size() == 2896);
  REQUIRE(p.cellCount() == 12936);
  CHECK(std::all_of(p.types.begin(), p.types.end(), [](CellType t) { return t == CellType::Tetra; }));
  // First point, first cells and first scalars as written in the file (lines 7, 2905-2906, 28783-28784).
  CHECK(p.points[0] == glm::dvec3(double(-0.94204497f), double(-1.67744994f), double(-3.26706004f)));
  CHECK(std::vector<uint32_t>(p.cellNodes(0).begin(), p.cellNodes(0).end()) ==
        std::vector<uint32_t>{68, 69, 26, 17});
  CHECK(std::vector<uint32_t>(p.cellNodes(1).begin(), p.cellNodes(1).end()) ==
        std::vector<uint32_t>{68, 24, 69, 17});
  CHECK(p.scalars[0] == 0.04449900f);
  CHECK(p.scalars[1] == 0.03773600f);
  const auto [lo, hi] = std::minmax_element(p.scalars.begin(), p.scalars.end());
  CHECK(*lo == 0.0f);
  CHECK(*hi == Approx(2.254).epsilon(1e-4));
  const auto info = describePartition(sources[0]);
  CHECK(info.cells_by_type.at(CellType::Tetra) == 12936);
}

TEST_CASE("the squareBend partitions read as 4 x 28000 hexahedra with p, |U| and cell T") {
  const auto sources = resolveDataset({test::testData("squareBend")});
  REQUIRE(sources.size() == 4);
  for (uint32_t i = 0; i < 4; ++i) {
    INFO(sources[i].path);
    CHECK(contains(sources[i].path, "processor" + std::to_string(i) + "_156.vtk"));
    CHECK(sources[i].index == i);
  }
  test::ScratchDir dir;
  for (const auto& src : sources) {
    INFO(src.path);
    const std::string bytes = fileBytes(src.path);
    ReadOptions o;
    o.field = "p";
    const Partition p = readPartition(src, o);
    const size_t np = p.points.size();
    REQUIRE(p.cellCount() == 28000);
    CHECK(std::all_of(p.types.begin(), p.types.end(), [](CellType t) { return t == CellType::Hexahedron; }));
    CHECK(np == (contains(src.path, "processor2") ? 31752u : 31311u));
    CHECK(p.scalars == rawFieldArray(bytes, "POINT_DATA", "p 1 " + std::to_string(np) + " float", np));

    o.field = "U";
    const Partition u = readPartition(src, o);
    const auto raw_u = rawFieldArray(bytes, "POINT_DATA", "U 3 " + std::to_string(np) + " float", 3 * np);
    REQUIRE(u.scalars.size() == np);
    for (size_t k = 0; k < np; k += 97) {
      const double x = raw_u[3 * k], y = raw_u[3 * k + 1], z = raw_u[3 * k + 2];
      REQUIRE(u.scalars[k] == Approx(std::sqrt(x * x + y * y + z * z)).epsilon(1e-6));
    }

    // T as cell data only: the same file cut before POINT_DATA.
    const auto cut = dir.write("cell_only.vtk", bytes.substr(0, bytes.find("POINT_DATA")));
    o.field = "T";
    const Partition t = readPartition(PartitionSource{cut, 0}, o);
    const auto cell_t = rawFieldArray(bytes, "CELL_DATA", "T 1 28000 float", 28000);
    std::vector<double> sum(np, 0.0);
    std::vector<int> count(np, 0);
    for (size_t c = 0; c < 28000; ++c)
      for (uint32_t n : t.cellNodes(c)) {
        sum[n] += cell_t[c];
        ++count[n];
      }
    REQUIRE(t.scalars.size() == np);
    const Partition point_t = readPartition(src, o);  // OpenFOAM's own interpolation to the points
    double worst = 0.0;
    for (size_t k = 0; k < np; ++k) {
      REQUIRE(count[k] > 0);
      REQUIRE(t.scalars[k] == Approx(sum[k] / count[k]).epsilon(1e-6));
      worst = std::max(worst, std::abs(double(t.scalars[k]) - point_t.scalars[k]) / point_t.scalars[k]);
    }
    // Averaging differs from OpenFOAM's weighted interpolation, but only slightly for a smooth field.
    CHECK(worst < 0.05);

    const auto info = describePartition(src);
    CHECK(info.cells_by_type.at(CellType::Hexahedron) == 28000);
    CHECK(info.fields.size() == 8);
  }
}
