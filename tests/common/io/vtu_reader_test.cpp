#include "common/io/vtu_reader.h"

#include "support/catch.h"

#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "tests/support/vtk_test_files.h"

using namespace tessera;
using tessera::test::contains;
using tessera::test::lineOfText;

namespace {

enum class Encoding { Ascii, Base64Inline, AppendedRaw, AppendedBase64 };

struct VtuOptions {
  Encoding encoding = Encoding::Ascii;
  bool header64 = false;
  bool big_endian = false;
  bool compressed = false;
  bool points_double = false;
  bool connectivity32 = false;
  // Uncompressed bytes per zlib block: 40 keeps every value inside one block; 44 makes 8-byte values
  // straddle two blocks.
  size_t block_bytes = 40;
};

// One DataArray's values in memory order, plus how to print them as text.
struct Values {
  std::string type;
  std::string bytes;  // in the file's byte order
  std::string text;
};

template <typename T>
Values values(const std::string& type, const std::vector<T>& v, bool big_endian) {
  Values out{type, {}, {}};
  char buf[64];
  for (T x : v) {
    test::appendBytes<T>(out.bytes, x, big_endian);
    if constexpr (std::is_floating_point_v<T>)
      std::snprintf(buf, sizeof buf, "%.17g ", double(x));
    else
      std::snprintf(buf, sizeof buf, "%lld ", static_cast<long long>(x));
    out.text += buf;
  }
  return out;
}

class VtuWriter {
 public:
  explicit VtuWriter(VtuOptions o) : o_(o) {}

  // `before` and `after`: child elements written before or after the values (VTK 9 writes its
  // <InformationKey> elements after them).
  std::string dataArray(const std::string& name, int components, const Values& v,
                        const std::string& before = "", const std::string& after = "") {
    std::string tag = "<DataArray type=\"" + v.type + "\" Name=\"" + name + "\" NumberOfComponents=\"" +
                      std::to_string(components) + "\"";
    switch (o_.encoding) {
      case Encoding::Ascii:
        return tag + " format=\"ascii\">" + before + "\n" + v.text + "\n" + after + "</DataArray>\n";
      case Encoding::Base64Inline:
        return tag + " format=\"binary\">" + before + "\n" + encodedBlock(v, true) + "\n" + after +
               "</DataArray>\n";
      case Encoding::AppendedRaw:
      case Encoding::AppendedBase64: {
        tag += " format=\"appended\" offset=\"" + std::to_string(appended_.size()) + "\"";
        tag += before.empty() && after.empty() ? "/>\n" : ">" + before + after + "</DataArray>\n";
        appended_ += encodedBlock(v, o_.encoding == Encoding::AppendedBase64);
        return tag;
      }
    }
    return {};
  }

  std::string finish(const std::string& body) const {
    std::string s = "<?xml version=\"1.0\"?>\n<!-- written by the reader test -->\n";
    s += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"";
    s += o_.big_endian ? "BigEndian" : "LittleEndian";
    s += std::string("\" header_type=\"") + (o_.header64 ? "UInt64" : "UInt32") + "\"";
    if (o_.compressed) s += " compressor=\"vtkZLibDataCompressor\"";
    s += ">\n<UnstructuredGrid>\n" + body + "</UnstructuredGrid>\n";
    if (o_.encoding == Encoding::AppendedRaw || o_.encoding == Encoding::AppendedBase64)
      s += std::string("<AppendedData encoding=\"") +
           (o_.encoding == Encoding::AppendedRaw ? "raw" : "base64") + "\">\n   _" + appended_ +
           "\n</AppendedData>\n";
    return s + "</VTKFile>\n";
  }

 private:
  // Header and data as VTK writes them: each base64-encoded on its own (with its own padding).
  std::string encodedBlock(const Values& v, bool base64) {
    std::string header, data;
    if (o_.compressed) {
      // Small blocks so there are several, with a partial last one.
      const auto z = test::zlibBlocks(v.bytes, o_.block_bytes, o_.header64, o_.big_endian);
      header = z.header;
      data = z.blocks;
    } else {
      if (o_.header64)
        test::appendBytes<uint64_t>(header, v.bytes.size(), o_.big_endian);
      else
        test::appendBytes<uint32_t>(header, uint32_t(v.bytes.size()), o_.big_endian);
      data = v.bytes;
    }
    return base64 ? test::base64(header) + test::base64(data) : header + data;
  }

  VtuOptions o_;
  std::string appended_;
};

std::string vtuFile(const test::SampleGrid& g, VtuOptions o, const std::string& points_text_override = "") {
  VtuWriter w(o);
  std::vector<int64_t> conn, offsets;
  for (const auto& c : g.cells) {
    conn.insert(conn.end(), c.begin(), c.end());
    offsets.push_back(int64_t(conn.size()));
  }
  std::string body = "<FieldData>\n" +
                     w.dataArray("TimeValue", 1, values<double>("Float64", {0.5}, o.big_endian)) +
                     "</FieldData>\n<Piece NumberOfPoints=\"12\" NumberOfCells=\"5\">\n<PointData "
                     "Scalars=\"temperature\">\n";
  body += w.dataArray("temperature", 1, values<float>("Float32", g.point_scalar, o.big_endian));
  std::vector<float> vel;
  for (const auto& v : g.point_vector) vel.insert(vel.end(), v.begin(), v.end());
  // VTK 9 writes InformationKey elements (with text of their own) inside a DataArray: after the values
  // of the Points, and in any position a reader must not take their text for data.
  const std::string info =
      "\n<InformationKey name=\"L2_NORM_RANGE\" location=\"vtkDataArray\" length=\"2\">\n"
      "<Value index=\"0\">\n0\n</Value>\n<Value index=\"1\">\n2\n</Value>\n</InformationKey>\n";
  body += w.dataArray("velocity", 3, values<float>("Float32", vel, o.big_endian), info);
  body += "</PointData>\n<CellData>\n";
  body +=
      w.dataArray("pressure", 1,
                  values<double>("Float64", std::vector<double>(g.cell_scalar.begin(), g.cell_scalar.end()),
                                 o.big_endian));
  body += "</CellData>\n<Points>\n";
  std::vector<double> pd;
  for (const auto& p : g.points) pd.insert(pd.end(), p.begin(), p.end());
  if (o.points_double) {
    body += w.dataArray("Points", 3, values<double>("Float64", pd, o.big_endian), "", info);
  } else {
    Values v = values<float>("Float32", std::vector<float>(pd.begin(), pd.end()), o.big_endian);
    if (!points_text_override.empty()) v.text = points_text_override;
    body += w.dataArray("Points", 3, v, "", info);
  }
  body += "</Points>\n<Cells>\n";
  if (o.connectivity32)
    body +=
        w.dataArray("connectivity", 1,
                    values<int32_t>("Int32", std::vector<int32_t>(conn.begin(), conn.end()), o.big_endian));
  else
    body += w.dataArray("connectivity", 1, values<int64_t>("Int64", conn, o.big_endian));
  body += w.dataArray("offsets", 1, values<int64_t>("Int64", offsets, o.big_endian));
  body += w.dataArray(
      "types", 1,
      values<uint8_t>("UInt8", std::vector<uint8_t>(g.types.begin(), g.types.end()), o.big_endian));
  body += "</Cells>\n</Piece>\n";
  return w.finish(body);
}

Partition readWith(const std::string& path, const std::string& field, bool allow_nonfinite = false) {
  ReadOptions o;
  o.field = field;
  o.allow_nonfinite = allow_nonfinite;
  return readVtu(path, o);
}

std::string readError(const std::string& path, const std::string& field = "temperature") {
  try {
    readWith(path, field);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("reading " << path << " did not throw an InputError");
  return {};
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  if (at == std::string::npos) throw std::runtime_error("test bug: '" + from + "' not found");
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("every .vtu encoding reads to the same points, cells and scalars") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  const Partition reference = readWith(dir.write("ascii.vtu", vtuFile(g, {})), "temperature");
  REQUIRE(reference.points.size() == 12);
  for (size_t i = 0; i < 12; ++i)
    for (int c = 0; c < 3; ++c) REQUIRE(reference.points[i][c] == double(float(g.points[i][size_t(c)])));
  REQUIRE(reference.types == std::vector<CellType>{CellType::Tetra, CellType::Hexahedron,
                                                   CellType::Hexahedron, CellType::Wedge, CellType::Pyramid});
  REQUIRE(reference.offsets == std::vector<uint64_t>{0, 4, 12, 20, 26, 31});
  REQUIRE(reference.connectivity == test::sampleConnectivity());
  REQUIRE(reference.scalars == g.point_scalar);

  int variants = 0;
  for (Encoding e : {Encoding::Base64Inline, Encoding::AppendedRaw, Encoding::AppendedBase64})
    for (bool header64 : {false, true})
      for (bool big : {false, true})
        for (int compressed : {0, 40, 44})
          for (bool conn32 : {false, true}) {
            INFO("encoding " << int(e) << " header64 " << header64 << " big-endian " << big << " zlib blocks "
                             << compressed << " Int32 connectivity " << conn32);
            const size_t block = compressed ? size_t(compressed) : 40;
            const auto path =
                dir.write("v.vtu", vtuFile(g, {e, header64, big, compressed != 0, false, conn32, block}));
            const Partition p = readWith(path, "temperature");
            REQUIRE(p.points == reference.points);
            REQUIRE(p.types == reference.types);
            REQUIRE(p.offsets == reference.offsets);
            REQUIRE(p.connectivity == reference.connectivity);
            REQUIRE(p.scalars == reference.scalars);
            ++variants;
          }
  CHECK(variants == 72);
}

TEST_CASE("Float64 points in a .vtu keep their double precision") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  for (Encoding e : {Encoding::Ascii, Encoding::AppendedRaw}) {
    const auto p = readWith(dir.write("d.vtu", vtuFile(g, {e, false, false, false, true, false})), "");
    REQUIRE(p.points.size() == 12);
    for (size_t i = 0; i < 12; ++i)
      CHECK(p.points[i] == glm::dvec3(g.points[i][0], g.points[i][1], g.points[i][2]));
    CHECK(p.scalars.empty());
  }
}

TEST_CASE("a .vtu vector field is read as its magnitude and cell data is averaged onto the nodes") {
  test::ScratchDir dir;
  const auto path =
      dir.write("f.vtu", vtuFile(test::sampleGrid(), {Encoding::AppendedBase64, true, false, true}));
  const auto vel = readWith(path, "velocity");
  REQUIRE(vel.scalars.size() == 12);
  for (size_t i = 0; i < 12; ++i) {
    const double x = double(i), z = -2.0 * double(i % 2);
    CHECK(vel.scalars[i] == Approx(std::sqrt(x * x + 4.0 + z * z)).epsilon(1e-6));
  }
  const auto pr = readWith(path, "pressure");
  const double third = 1.0 / 3.0;
  const std::vector<double> expected{70 * third, 70 * third,  70 * third, 70 * third, 30, 30,
                                     25,         100 * third, 40,         40,         40, 40};
  REQUIRE(pr.scalars.size() == 12);
  for (size_t i = 0; i < 12; ++i) CHECK(pr.scalars[i] == Approx(expected[i]).epsilon(1e-6));
}

TEST_CASE("describing a .vtu counts cells by type and lists its point and cell fields") {
  test::ScratchDir dir;
  const auto info = describeVtu(dir.write("d.vtu", vtuFile(test::sampleGrid(), {Encoding::AppendedRaw})));
  CHECK(info.points == 12);
  CHECK(info.cells == 5);
  CHECK(info.cells_by_type.at(CellType::Hexahedron) == 2);
  CHECK(info.cells_by_type.at(CellType::Pyramid) == 1);
  REQUIRE(info.fields.size() == 3);
  CHECK(
      (info.fields[0].name == "temperature" && info.fields[0].point_data && info.fields[0].components == 1));
  CHECK((info.fields[1].name == "velocity" && info.fields[1].components == 3));
  CHECK((info.fields[2].name == "pressure" && !info.fields[2].point_data));
}

TEST_CASE("a .pvtu lists its pieces relative to its own directory") {
  test::ScratchDir dir;
  const std::string pvtu =
      dir.write("run/flow.pvtu",
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\">\n"
                "<PUnstructuredGrid GhostLevel=\"0\">\n<PPointData><PDataArray type=\"Float32\" "
                "Name=\"p\"/></PPointData>\n"
                "<PPoints><PDataArray type=\"Float32\" NumberOfComponents=\"3\"/></PPoints>\n"
                "<Piece Source=\"pieces/flow_0.vtu\"/>\n<Piece Source=\"pieces/flow_1.vtu\"/>\n"
                "</PUnstructuredGrid>\n</VTKFile>\n");
  const auto pieces = pvtuPieces(pvtu);
  REQUIRE(pieces.size() == 2);
  CHECK(pieces[0] == dir.path() + "/run/pieces/flow_0.vtu");
  CHECK(pieces[1] == dir.path() + "/run/pieces/flow_1.vtu");

  const auto bad = dir.write("bad.pvtu", "<VTKFile type=\"UnstructuredGrid\">\n</VTKFile>\n");
  try {
    pvtuPieces(bad);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), bad + ":1: unsupported parallel dataset type 'UnstructuredGrid'"));
  }
}

TEST_CASE("malformed .vtu files give an InputError naming the file and the line or byte") {
  test::ScratchDir dir;
  const auto g = test::sampleGrid();
  const std::string raw = vtuFile(g, {Encoding::AppendedRaw});
  const size_t data_start = raw.find('_', raw.find("<AppendedData")) + 1;
  auto byteAt = [](const std::string& path, size_t byte) {
    return path + ": byte " + std::to_string(byte) + ": ";
  };
  auto lineAt = [](const std::string& path, int64_t line) {
    return path + ":" + std::to_string(line) + ": ";
  };

  SECTION("appended data cut short") {
    // The types block (4-byte header, 5 bytes) is the last one, before "\n</AppendedData>\n</VTKFile>\n".
    const size_t types_data = raw.size() - 28 - 5;
    const auto path = dir.write("trunc.vtu", raw.substr(0, types_data + 3));
    const auto msg = readError(path);
    CHECK(contains(msg, byteAt(path, types_data)));
    CHECK(contains(msg, "truncated DataArray 'types': expected 5 more bytes, the file ends first"));
  }
  SECTION("a data block whose byte count does not match the declared counts") {
    const auto path = dir.write("count.vtu", replaced(raw, "NumberOfPoints=\"12\"", "NumberOfPoints=\"13\""));
    const auto msg = readError(path);
    // Points are decoded first; their block follows TimeValue (4+8), temperature (4+48), velocity
    // (4+144) and pressure (4+40).
    CHECK(contains(msg, byteAt(path, data_start + 256)));
    CHECK(contains(msg, "DataArray 'Points': the data block holds 144 bytes, expected 156"));
  }
  SECTION("a huge NumberOfPoints in a tiny file") {
    const auto path = dir.write(
        "huge.vtu", replaced(vtuFile(g, {}), "NumberOfPoints=\"12\"", "NumberOfPoints=\"4000000000\""));
    const auto msg = readError(path, "");
    CHECK(contains(msg, "DataArray 'Points': expected 12000000000 values, but the element text has only"));
  }
  SECTION("a node index out of range, located exactly in raw appended data") {
    std::vector<int64_t> conn;
    for (const auto& c : g.cells) conn.insert(conn.end(), c.begin(), c.end());
    std::string bad_bytes, good_bytes;
    for (int64_t v : conn) test::appendBytes<int64_t>(good_bytes, v, false);
    const size_t conn_at = raw.find(good_bytes);
    REQUIRE(conn_at != std::string::npos);
    std::string text = raw;
    text[conn_at + 8 * 9] = char(77);  // cell 1 (voxel, nodes 4..11 of the list), its 6th node
    const auto path = dir.write("node.vtu", text);
    const auto msg = readError(path);
    CHECK(contains(msg, byteAt(path, conn_at + 8 * 9)));
    CHECK(contains(msg, "cell 1: node index 77 out of range, the piece has 12 points"));
  }
  SECTION("an unknown cell type") {
    const auto path = dir.write("t42.vtu", replaced(vtuFile(g, {}), "10 11 12 13 14", "10 11 42 13 14"));
    const auto msg = readError(path);
    CHECK(contains(msg, lineAt(path, lineOfText(vtuFile(g, {}), "10 11 12 13 14"))));
    CHECK(contains(msg, "cell 2 has VTK cell type 42 (polyhedron), which is not supported"));
  }
  SECTION("NaN in an ascii point coordinate") {
    std::string points;
    for (size_t i = 0; i < 12; ++i)
      for (size_t c = 0; c < 3; ++c)
        points += (i == 1 && c == 1 ? std::string("nan") : std::to_string(float(g.points[i][c]))) +
                  (c == 2 ? "\n" : " ");
    const auto text = vtuFile(g, {}, points);
    const auto path = dir.write("nan.vtu", text);
    const auto msg = readError(path);
    CHECK(contains(msg, lineAt(path, lineOfText(text, " nan "))));
    CHECK(contains(msg, "point 1 has a non-finite coordinate"));
  }
  SECTION("NaN in a compressed field, unless allowed") {
    auto g2 = g;
    g2.point_scalar[3] = std::nanf("");
    const auto path = dir.write("nanf.vtu", vtuFile(g2, {Encoding::AppendedRaw, false, false, true}));
    const auto msg = readError(path);
    CHECK(contains(msg, "point 3: field 'temperature' has the non-finite value"));
    CHECK(contains(msg, "(value 3 of the decoded DataArray 'temperature')"));
    CHECK(contains(msg, path + ": byte "));
    CHECK(std::isnan(readWith(path, "temperature", true).scalars[3]));
  }
  SECTION("a corrupt zlib block") {
    std::string text = vtuFile(g, {Encoding::AppendedRaw, false, false, true});
    const size_t d = text.find('_', text.find("<AppendedData")) + 1;
    const size_t attr = text.find("offset=\"", text.find("Name=\"Points\"")) + 8;
    const size_t points_block = d + std::stoul(text.substr(attr, text.find('"', attr) - attr));
    // 144 bytes in 40-byte blocks: 4 blocks, so a header of 3 + 4 words; then damage the zlib header.
    const size_t first_stream = points_block + 7 * 4;
    REQUIRE(uint8_t(text[first_stream]) == 0x78);
    text[first_stream] = char(0x00);
    const auto path = dir.write("z.vtu", text);
    const auto msg = readError(path);
    CHECK(contains(msg, byteAt(path, first_stream)));
    CHECK(
        contains(msg, "DataArray 'Points': zlib block 0 of 4 does not decompress to 40 bytes (data error)"));
  }
  SECTION("a missing field lists the fields that exist") {
    const auto path = dir.write("m.vtu", raw);
    CHECK(contains(
        readError(path, "vorticity"),
        path + ": no field named 'vorticity' in point or cell data; fields in this file: temperature "
               "(point data, 1 component), velocity (point data, 3 components), pressure (cell data, 1 "
               "component)"));
  }
  SECTION("an unsupported dataset type") {
    const auto text = replaced(raw, "type=\"UnstructuredGrid\"", "type=\"ImageData\"");
    const auto path = dir.write("img.vtu", text);
    const auto msg = readError(path);
    CHECK(contains(msg, lineAt(path, 3)));
    CHECK(contains(msg, "unsupported VTK XML dataset type 'ImageData'; only UnstructuredGrid"));
  }
  SECTION("an element that is never closed") {
    const auto text = vtuFile(g, {});
    const auto path = dir.write("open.vtu", text.substr(0, text.find("</Cells>")));
    const auto msg = readError(path);
    CHECK(contains(msg, "unexpected end of file: <Cells> is not closed"));
  }
  SECTION("mismatched tags") {
    const auto text = replaced(vtuFile(g, {}), "</CellData>", "</PointData>");
    const auto path = dir.write("tags.vtu", text);
    const auto msg = readError(path);
    CHECK(contains(msg, lineAt(path, lineOfText(vtuFile(g, {}), "</CellData>"))));
    CHECK(contains(msg, "unexpected </PointData>, expected </CellData>"));
  }
  SECTION("an unsupported compressor") {
    const auto text = replaced(vtuFile(g, {Encoding::AppendedRaw, false, false, true}),
                               "vtkZLibDataCompressor", "vtkZstdDataCompressor");
    const auto path = dir.write("zstd.vtu", text);
    CHECK(contains(readError(path),
                   path + ":3: compressor=\"vtkZstdDataCompressor\" is not supported; supported: "
                          "vtkZLibDataCompressor, vtkLZ4DataCompressor, vtkLZMADataCompressor (or no "
                          "compressor)"));
  }
  SECTION("zlib blocks declared as LZ4 or LZMA") {
    for (const std::string name : {"LZ4", "LZMA"}) {
      const std::string text =
          replaced(vtuFile(g, {Encoding::AppendedRaw, false, false, true}), "vtkZLib", "vtk" + name);
      const size_t d = text.find('_', text.find("<AppendedData")) + 1;
      const size_t attr = text.find("offset=\"", text.find("Name=\"Points\"")) + 8;
      const size_t first_stream = d + std::stoul(text.substr(attr, text.find('"', attr) - attr)) + 7 * 4;
      const auto path = dir.write("mislabelled.vtu", text);
      const auto msg = readError(path);
      CHECK(contains(msg, byteAt(path, first_stream)));
      CHECK(contains(msg, "DataArray 'Points': " + name + " block 0 of 4 does not decompress to 40 bytes ("));
    }
  }
  SECTION("values on both sides of a child element") {
    const auto path =
        dir.write("split.vtu", replaced(vtuFile(g, {}), "<InformationKey", "0.5\n<InformationKey"));
    const auto msg = readError(path);
    CHECK(contains(msg, "<DataArray> 'velocity' has data text on both sides of a child element"));
  }
}
