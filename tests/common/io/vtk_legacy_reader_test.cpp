#include "common/io/vtk_legacy_reader.h"

#include "support/catch.h"

#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "tests/support/vtk_test_files.h"

using namespace tessera;
using tessera::test::contains;
using tessera::test::lineOfText;

namespace {

struct LegacyOptions {
  bool binary = false;
  bool vtk51 = false;  // OFFSETS/CONNECTIVITY cell layout, with METADATA blocks
  bool points_double = false;
  // FIELD and id arrays of every non-numeric type VTK writes (string, utf8_string, bit, variant),
  // and of vtkIdType and signed_char, which no reader must take for data.
  bool every_array_type = false;
};

// Writes values as VTK legacy data: text, or big-endian bytes followed by a newline.
template <typename T>
void putValues(std::string& out, const std::vector<T>& v, bool binary, size_t per_line = 12) {
  if (binary) {
    for (T x : v) test::appendBytes<T>(out, x, /*big_endian=*/true);
    out += "\n";
    return;
  }
  char buf[64];
  for (size_t i = 0; i < v.size(); ++i) {
    if constexpr (std::is_same_v<T, float>)
      std::snprintf(buf, sizeof buf, "%.9g", double(v[i]));
    else if constexpr (std::is_same_v<T, double>)
      std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    else
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v[i]));
    out += buf;
    out += (i + 1) % per_line == 0 || i + 1 == v.size() ? "\n" : " ";
  }
}

// n strings as vtkDataWriter writes them after an array's header line: one %-encoded string per line
// (ASCII), or each behind its length in 1, 2, 4 or 8 big-endian bytes whose top two bits say which.
std::string legacyStrings(const std::vector<std::string>& v, bool binary) {
  std::string out;
  for (const auto& x : v) {
    if (!binary) {
      for (char c : x) {
        if (c == ' ' || c == '\n' || c == '%') {
          char buf[4];
          std::snprintf(buf, sizeof buf, "%%%02X", unsigned(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
      }
      out += "\n";
      continue;
    }
    if (x.size() < 64) {
      out += char(0xC0 | x.size());
    } else if (x.size() < (1u << 14)) {
      test::appendBytes<uint16_t>(out, uint16_t(0x8000 | x.size()), true);
    } else {
      test::appendBytes<uint32_t>(out, uint32_t(0x40000000u | x.size()), true);
    }
    out += x;
  }
  return out + "\n";
}

// Dataset-level FIELD arrays of every type vtkDataWriter writes (an Exodus file's QA records are
// string arrays), ahead of the grid.
std::string everyTypeFieldData(bool binary) {
  std::string s = "FIELD FieldData 7\n";
  const std::vector<std::string> qa{"CONVERT 1.0", "", "line one\nline two", std::string(70, 'q'),
                                    "100% sure"};
  s += "QA%20Records 1 5 string\n" + legacyStrings(qa, binary);
  s += "Info 1 2 utf8_string\n" + legacyStrings({"caf\xc3\xa9", "x"}, binary);
  s += "Mask 1 11 bit\n";
  if (binary)
    s += std::string("\x55\x40", 2) + "\n";
  else
    s += "0 1 0 1 0 1 0 1\n0 1 0\n";
  s += "Ids 1 3 vtkIdType\n";
  putValues(s, std::vector<int32_t>{7, 8, 9}, binary);
  s += "Small 2 2 signed_char\n";
  putValues(s, std::vector<int8_t>{-1, 2, -3, 4}, binary);
  // Variants are text, written as (VTK type, value) pairs even in BINARY files.
  s += "Mixed 1 2 variant\n13 hello%20there\n6 42\n";
  s += "Time 1 1 double\n";
  putValues(s, std::vector<double>{0.25}, binary);
  return s;
}

std::string legacyFile(const test::SampleGrid& g, LegacyOptions o) {
  std::string s = o.vtk51 ? "# vtk DataFile Version 5.1\n" : "# vtk DataFile Version 3.0\n";
  s += "sample grid\n";
  s += o.binary ? "BINARY\n" : "ASCII\n";
  s += "DATASET UNSTRUCTURED_GRID\n";
  s += "FIELD FieldData 1\nTimeValue 1 1 double\n";
  putValues(s, std::vector<double>{0.25}, o.binary);
  if (o.every_array_type) s += everyTypeFieldData(o.binary);
  s += std::string("POINTS 12 ") + (o.points_double ? "double\n" : "float\n");
  if (o.points_double) {
    std::vector<double> p;
    for (const auto& x : g.points) p.insert(p.end(), x.begin(), x.end());
    putValues(s, p, o.binary, 3);
  } else {
    std::vector<float> p;
    for (const auto& x : g.points) p.insert(p.end(), {float(x[0]), float(x[1]), float(x[2])});
    putValues(s, p, o.binary, 3);
  }
  if (o.vtk51) s += "METADATA\nINFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 1.9\n\n";
  if (o.vtk51) {
    std::vector<int64_t> offsets{0}, conn;
    for (const auto& c : g.cells) {
      conn.insert(conn.end(), c.begin(), c.end());
      offsets.push_back(int64_t(conn.size()));
    }
    s += "CELLS " + std::to_string(offsets.size()) + " " + std::to_string(conn.size()) + "\n";
    s += "OFFSETS vtktypeint64\n";
    putValues(s, offsets, o.binary);
    s += "CONNECTIVITY vtktypeint64\n";
    putValues(s, conn, o.binary);
  } else {
    size_t size = 0;
    for (const auto& c : g.cells) size += 1 + c.size();
    s += "CELLS " + std::to_string(g.cells.size()) + " " + std::to_string(size) + "\n";
    for (const auto& c : g.cells) {
      std::vector<int32_t> row{int32_t(c.size())};
      row.insert(row.end(), c.begin(), c.end());
      if (o.binary) {
        for (int32_t x : row) test::appendBytes<int32_t>(s, x, true);
      } else {
        putValues(s, row, false, 100);
      }
    }
    if (o.binary) s += "\n";
  }
  s += "CELL_TYPES " + std::to_string(g.types.size()) + "\n";
  putValues(s, std::vector<int32_t>(g.types.begin(), g.types.end()), o.binary, 1);
  s += "CELL_DATA 5\nSCALARS pressure float 1\nLOOKUP_TABLE default\n";
  putValues(s, g.cell_scalar, o.binary);
  if (o.every_array_type) {
    s += "PEDIGREE_IDS cell_names string\n" + legacyStrings({"a", "b b", "", "d", "e"}, o.binary);
    s += "SCALARS active bit\nLOOKUP_TABLE default\n";
    s += o.binary ? std::string("\xA8", 1) + "\n" : "1 0 1 0 1\n";
  }
  s += "POINT_DATA 12\nSCALARS temperature float\nLOOKUP_TABLE default\n";
  putValues(s, g.point_scalar, o.binary);
  if (o.every_array_type) {
    s += "FIELD FieldData 3\nnode_name 1 12 string\n";
    std::vector<std::string> names;
    for (int i = 0; i < 12; ++i) names.push_back(i % 4 == 1 ? "" : "node " + std::to_string(i));
    s += legacyStrings(names, o.binary);
    s += "node_mask 1 12 bit\n";
    s += o.binary ? std::string("\xF0\x0F", 2) + "\n" : "1 1 1 1 0 0 0 0 0 0 0 0\n";
    s += "node_id 1 12 vtkIdType\n";
    std::vector<int32_t> ids;
    for (int i = 0; i < 12; ++i) ids.push_back(100 + i);
    putValues(s, ids, o.binary);
    s += "TENSORS6 strain float\n";
    putValues(s, std::vector<float>(72, 0.5f), o.binary, 6);
  }
  if (o.vtk51) s += "METADATA\nINFORMATION 0\n\n";
  s += "VECTORS velocity float\n";
  std::vector<float> vel;
  for (const auto& v : g.point_vector) vel.insert(vel.end(), v.begin(), v.end());
  putValues(s, vel, o.binary, 3);
  s += "FIELD FieldData 2\nflags 2 12 int\n";
  std::vector<int32_t> flags;
  for (int i = 0; i < 24; ++i) flags.push_back(i % 5);
  putValues(s, flags, o.binary);
  s += "density 1 12 double\n";
  std::vector<double> density;
  for (int i = 0; i < 12; ++i) density.push_back(1.0 + 0.01 * i);
  putValues(s, density, o.binary);
  return s;
}

Partition readWith(const std::string& path, const std::string& field, bool allow_nonfinite = false) {
  ReadOptions o;
  o.field = field;
  o.allow_nonfinite = allow_nonfinite;
  return readVtkLegacy(path, o);
}

// The message of the InputError reading `path` throws (fails the test if it does not throw one).
std::string readError(const std::string& path, const std::string& field = "temperature",
                      bool allow_nonfinite = false) {
  try {
    readWith(path, field, allow_nonfinite);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("reading " << path << " did not throw an InputError");
  return {};
}

void requireSamePartition(const Partition& a, const Partition& b) {
  REQUIRE(a.points == b.points);
  REQUIRE(a.types == b.types);
  REQUIRE(a.offsets == b.offsets);
  REQUIRE(a.connectivity == b.connectivity);
  REQUIRE(a.scalars == b.scalars);
}

}  // namespace

TEST_CASE("an ASCII legacy file with one cell of every type reads its points, cells and scalars") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  const std::string path = dir.write("all_types.vtk", legacyFile(g, {}));
  const Partition p = readWith(path, "temperature");
  CHECK(p.source == path);
  REQUIRE(p.points.size() == 12);
  for (size_t i = 0; i < 12; ++i)
    for (int c = 0; c < 3; ++c) CHECK(p.points[i][c] == double(float(g.points[i][size_t(c)])));
  CHECK(p.types == std::vector<CellType>{CellType::Tetra, CellType::Hexahedron, CellType::Hexahedron,
                                         CellType::Wedge, CellType::Pyramid});
  CHECK(p.offsets == std::vector<uint64_t>{0, 4, 12, 20, 26, 31});
  CHECK(p.connectivity == test::sampleConnectivity());
  CHECK(p.scalars == g.point_scalar);
}

TEST_CASE("a BINARY legacy file reads to the same partition as its ASCII twin") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  for (bool vtk51 : {false, true}) {
    for (bool points_double : {false, true}) {
      INFO("vtk51 " << vtk51 << ", double points " << points_double);
      const auto ascii = dir.write("a.vtk", legacyFile(g, {false, vtk51, points_double}));
      const auto binary = dir.write("b.vtk", legacyFile(g, {true, vtk51, points_double}));
      const Partition pa = readWith(ascii, "temperature");
      const Partition pb = readWith(binary, "temperature");
      requireSamePartition(pa, pb);
      REQUIRE(pb.connectivity == test::sampleConnectivity());
      REQUIRE(pb.scalars == g.point_scalar);
      if (points_double) REQUIRE(pb.points[7] == glm::dvec3(g.points[7][0], g.points[7][1], g.points[7][2]));
    }
  }
}

TEST_CASE("the VTK 5.1 OFFSETS and CONNECTIVITY layout with METADATA reads like the classic layout") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  const auto classic = readWith(dir.write("c.vtk", legacyFile(g, {})), "velocity");
  const auto modern = readWith(dir.write("m.vtk", legacyFile(g, {false, true, false})), "velocity");
  requireSamePartition(classic, modern);
}

TEST_CASE("a vector field is read as its magnitude") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  for (bool binary : {false, true}) {
    const auto p = readWith(dir.write("v.vtk", legacyFile(g, {binary, false, false})), "velocity");
    REQUIRE(p.scalars.size() == 12);
    for (size_t i = 0; i < 12; ++i) {
      const double x = double(i), z = -2.0 * double(i % 2);
      CHECK(p.scalars[i] == Approx(std::sqrt(x * x + 4.0 + z * z)).epsilon(1e-6));
    }
  }
}

TEST_CASE("a field that exists only as cell data is averaged onto the nodes of its cells") {
  test::ScratchDir dir;
  const auto p = readWith(dir.write("c.vtk", legacyFile(test::sampleGrid(), {})), "pressure");
  // Cells: tet{0-3}=10, voxel{0-7}=20, hex{4-11}=30, wedge{0-5}=40, pyramid{7-11}=50.
  const double third = 1.0 / 3.0;
  const std::vector<double> expected{70 * third, 70 * third,  70 * third, 70 * third, 30, 30,
                                     25,         100 * third, 40,         40,         40, 40};
  REQUIRE(p.scalars.size() == 12);
  for (size_t i = 0; i < 12; ++i) CHECK(p.scalars[i] == Approx(expected[i]).epsilon(1e-6));
}

TEST_CASE("a FIELD array in POINT_DATA is found by name") {
  test::ScratchDir dir;
  for (bool binary : {false, true}) {
    const auto p =
        readWith(dir.write("f.vtk", legacyFile(test::sampleGrid(), {binary, false, false})), "density");
    REQUIRE(p.scalars.size() == 12);
    for (size_t i = 0; i < 12; ++i) CHECK(p.scalars[i] == float(1.0 + 0.01 * double(i)));
  }
}

TEST_CASE(
    "string, bit, variant and id arrays of every kind VTK writes are skipped in whole and range reads") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  for (bool binary : {false, true}) {
    for (bool vtk51 : {false, true}) {
      INFO("binary " << binary << ", vtk51 " << vtk51);
      const auto plain = dir.write("plain.vtk", legacyFile(g, {binary, vtk51, false}));
      const auto every = dir.write("every.vtk", legacyFile(g, {binary, vtk51, false, true}));
      for (const char* field : {"temperature", "velocity", "pressure", "density"}) {
        INFO("field " << field);
        requireSamePartition(readWith(every, field), readWith(plain, field));
        ReadOptions range;
        range.field = field;
        range.first_cell = 2;
        range.cell_count = 2;
        const Partition a = readVtkLegacy(every, range), b = readVtkLegacy(plain, range);
        requireSamePartition(a, b);
        CHECK(a.first_local == 2);
      }
      // Only numeric point and cell arrays are fields (vtkIdType arrays are numbers).
      const auto info = describeVtkLegacy(every);
      std::vector<std::string> names;
      for (const auto& f : info.fields) names.push_back(f.name);
      CHECK(names == std::vector<std::string>{"pressure", "temperature", "node_id", "strain", "velocity",
                                              "flags", "density"});
      CHECK(info.cells == 5);
    }
  }
}

TEST_CASE("asking for a string or bit array, or a truncated string array, gives a located error") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  for (bool binary : {false, true}) {
    const std::string text = legacyFile(g, {binary, false, false, true});
    const auto path = dir.write("every.vtk", text);
    const std::string loc = binary ? path + ": byte " + std::to_string(text.find("node_name 1 12")) + ": "
                                   : path + ":" + std::to_string(lineOfText(text, "node_name 1 12")) + ": ";
    CHECK(contains(readError(path, "node_name"),
                   loc + "field 'node_name' is an array of type 'string', which cannot be rendered; only "
                         "numeric arrays can"));
    CHECK(contains(readError(path, "active"), "field 'active' is an array of type 'bit'"));
  }
  // The last QA record (9 bytes behind its length byte) cut short.
  const std::string text = legacyFile(g, {true, false, false, true});
  const size_t record = text.find("100% sure") - 1;
  const auto path = dir.write("cut.vtk", text.substr(0, record + 5));
  CHECK(contains(readError(path), path + ": byte " + std::to_string(record) +
                                      ": truncated array 'QA%20Records': string 4 of 9 bytes runs past the "
                                      "end of the file"));
  const std::string ascii = legacyFile(g, {false, false, false, true});
  const auto apath = dir.write("cut_ascii.vtk", ascii.substr(0, ascii.find("line%20two")));
  CHECK(contains(readError(apath),
                 "unexpected end of file in array 'QA%20Records': expected 5 strings, found 2"));
}

TEST_CASE("describing a legacy file counts cells by type and lists fields without reading values") {
  test::ScratchDir dir;
  // A NaN in a field must not matter: describe does not decode field values.
  std::string text = legacyFile(test::sampleGrid(), {});
  text.replace(text.find("5.5 7 8.5"), 9, "5.5 nan 8.5");
  const auto info = describeVtkLegacy(dir.write("d.vtk", text));
  CHECK(info.points == 12);
  CHECK(info.cells == 5);
  CHECK(info.cells_by_type.at(CellType::Tetra) == 1);
  CHECK(info.cells_by_type.at(CellType::Hexahedron) == 2);
  CHECK(info.cells_by_type.at(CellType::Wedge) == 1);
  CHECK(info.cells_by_type.at(CellType::Pyramid) == 1);
  REQUIRE(info.fields.size() == 5);
  CHECK((info.fields[0].name == "pressure" && !info.fields[0].point_data && info.fields[0].components == 1));
  CHECK((info.fields[1].name == "temperature" && info.fields[1].point_data));
  CHECK((info.fields[2].name == "velocity" && info.fields[2].components == 3));
  CHECK((info.fields[3].name == "flags" && info.fields[3].components == 2));
  CHECK(info.fields[4].name == "density");
}

TEST_CASE("malformed legacy files give an InputError naming the file and the line or byte") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  const std::string good = legacyFile(g, {});
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  auto at = [](const std::string& path, int64_t line) { return path + ":" + std::to_string(line) + ": "; };

  SECTION("a file truncated inside POINTS") {
    // Keep the POINTS line and 8 of its 12 point lines.
    size_t cut = good.find("POINTS 12 float");
    for (int i = 0; i < 9; ++i) cut = good.find('\n', cut) + 1;
    const std::string text = good.substr(0, cut);
    const auto path = dir.write("trunc.vtk", text);
    const auto msg = readError(path);
    const int64_t eof_line = lineOfText(good, "POINTS") + 9;  // the empty line after the last one kept
    CHECK(contains(msg, at(path, eof_line)));
    CHECK(contains(msg, "unexpected end of file in POINTS: expected 36 values, found 24"));
  }
  SECTION("a file cut so short that the declared count cannot fit") {
    const auto path = dir.write("short.vtk", good.substr(0, good.find("POINTS 12 float") + 40));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "POINTS"))));
    // 40 bytes from "POINTS": 25 of them after "POINTS 12 float".
    CHECK(contains(msg, "POINTS declares 36 values, but only 25 bytes are left in the file"));
  }
  SECTION("a CELLS size that does not match the counts") {
    const auto path = dir.write("size.vtk", replaced("CELLS 5 36", "CELLS 5 35"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "5 7 8 9 10 11"))));
    CHECK(contains(msg, "describe 5 cells (the last one missing 1 nodes) instead of 5"));
  }
  SECTION("a CELL_TYPES count that differs from CELLS") {
    const auto path = dir.write("types.vtk", replaced("CELL_TYPES 5", "CELL_TYPES 4"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "CELL_TYPES"))));
    CHECK(contains(msg, "CELL_TYPES 4 does not match CELLS, which declares 5 cells"));
  }
  SECTION("a node index out of range") {
    const auto path = dir.write("node.vtk", replaced("4 0 1 2 3\n", "4 0 1 2 12\n"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "4 0 1 2 3\n"))));
    CHECK(contains(msg, "cell 0: node index 12 out of range, the file has 12 points"));
  }
  SECTION("an unknown cell type") {
    const auto path = dir.write("type42.vtk", replaced("12\n13\n", "42\n13\n"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "12\n13\n"))));
    CHECK(contains(msg,
                   "cell 2 has VTK cell type 42 (polyhedron), which is not supported; supported types: 10"));
  }
  SECTION("a cell whose node count does not fit its type") {
    const auto path = dir.write("count.vtk", replaced("10\n11\n", "13\n11\n"));
    CHECK(contains(readError(path), "cell 0 (wedge) has 4 nodes, expected 6"));
  }
  SECTION("NaN in the field, unless non-finite values are allowed") {
    const auto path = dir.write("nan.vtk", replaced("5.5 7 8.5", "5.5 nan 8.5"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "5.5 7 8.5"))));
    CHECK(contains(msg, "point 6: field 'temperature' has the non-finite value"));
    const auto p = readWith(path, "temperature", /*allow_nonfinite=*/true);
    CHECK(std::isnan(p.scalars[6]));
    CHECK(p.scalars[7] == 8.5f);
  }
  SECTION("NaN in the points, even when non-finite field values are allowed") {
    const auto path = dir.write("nanpt.vtk", replaced("0.400000006 0.300000012", "0.400000006 inf"));
    const auto msg = readError(path, "temperature", true);
    CHECK(contains(msg, at(path, lineOfText(good, "0.400000006 0.300000012"))));
    CHECK(contains(msg, "point 4 has a non-finite coordinate"));
  }
  SECTION("a missing field lists the fields that exist") {
    const auto path = dir.write("missing.vtk", good);
    const auto msg = readError(path, "vorticity");
    CHECK(contains(msg, path + ": no field named 'vorticity'"));
    CHECK(contains(msg,
                   "pressure (cell data, 1 component), temperature (point data, 1 component), velocity "
                   "(point data, 3 components), flags (point data, 2 components), density (point data, 1 "
                   "component)"));
  }
  SECTION("a misspelled keyword") {
    const auto path = dir.write("kw.vtk", replaced("CELL_TYPES 5", "CELL_TYPOS 5"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "CELL_TYPES"))));
    CHECK(contains(msg, "unknown keyword 'CELL_TYPOS'; expected POINTS, CELLS"));
  }
  SECTION("a huge declared count in a tiny file is refused before allocating") {
    const auto path = dir.write("huge.vtk", replaced("POINTS 12 float", "POINTS 4000000000 float"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, lineOfText(good, "POINTS"))));
    CHECK(contains(msg, "POINTS declares 12000000000 values, but only"));
  }
  SECTION("an unsupported dataset type") {
    const auto path = dir.write("sp.vtk", replaced("UNSTRUCTURED_GRID", "STRUCTURED_POINTS"));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, 4)));
    CHECK(contains(msg, "unsupported dataset type 'STRUCTURED_POINTS'; only UNSTRUCTURED_GRID is supported"));
  }
  SECTION("a file that is not VTK") {
    const auto path = dir.write("no.vtk", "hello\n");
    CHECK(contains(readError(path), at(path, 1) + "not a VTK legacy file"));
  }
}

TEST_CASE("malformed BINARY legacy files give an InputError naming the byte offset") {
  test::ScratchDir dir;
  const std::string good = legacyFile(test::sampleGrid(), {true, false, false});
  auto at = [](const std::string& path, size_t byte) {
    return path + ": byte " + std::to_string(byte) + ": ";
  };

  SECTION("a file truncated inside POINTS") {
    const size_t data = good.find("POINTS 12 float\n") + 16;
    const auto path = dir.write("trunc.vtk", good.substr(0, data + 50));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, data)));
    CHECK(contains(msg, "POINTS declares 36 values of 4 bytes, but only 50 bytes are left in the file"));
  }
  SECTION("a file truncated inside a field array") {
    const size_t data = good.find("LOOKUP_TABLE default\n", good.find("temperature")) + 21;
    const auto path = dir.write("trunc2.vtk", good.substr(0, data + 7));
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, data)));
    CHECK(contains(msg, "array 'temperature' declares 12 values of 4 bytes, but only 7 bytes"));
  }
  SECTION("a node index out of range") {
    std::string text = good;
    // Cell 1 (the voxel) starts after the tet's 5 ints; its third node is the 8th int of CELLS.
    const size_t value = good.find("CELLS 5 36\n") + 11 + 7 * 4;
    text[value + 3] = char(99);
    const auto path = dir.write("node.vtk", text);
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, value)));
    CHECK(contains(msg, "cell 1: node index 99 out of range"));
  }
  SECTION("NaN in a point coordinate") {
    std::string text = good;
    const size_t value = good.find("POINTS 12 float\n") + 16 + 4 * 4;  // point 1, y
    text.replace(value, 4, std::string("\x7f\xc0\x00\x00", 4));
    const auto path = dir.write("nan.vtk", text);
    const auto msg = readError(path);
    CHECK(contains(msg, at(path, value)));
    CHECK(contains(msg, "point 1 has a non-finite coordinate"));
  }
}
