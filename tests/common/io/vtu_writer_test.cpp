// The .vtu/.pvtu writer: the XML header, the appended-data layout (byte counts, zlib block headers)
// decoded here independently of the project's reader, and a round trip through readPartition.
#include "common/io/vtu_writer.h"

#include <zlib.h>

#include "support/catch.h"

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <sstream>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "tests/support/test_paths.h"

using namespace tessera;
namespace fs = std::filesystem;

namespace {

std::string scratchDir(const std::string& name) {
  const fs::path dir = fs::path(test::binaryPath("test_output/vtu_writer")) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// One cell of each type, with nodes shared between some of them.
Partition sampleMesh() {
  Partition p;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) p.points.push_back({double(i), double(j) + 0.25 * i, double(k)});
  p.points.push_back({0.5, 0.5, 2.0});
  auto id = [](int i, int j, int k) { return uint32_t(i + 3 * j + 6 * k); };
  const uint32_t hex[] = {id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0),
                          id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)};
  const uint32_t tet[] = {id(1, 0, 0), id(2, 0, 0), id(2, 1, 0), id(2, 0, 1)};
  const uint32_t wedge[] = {id(1, 0, 0), id(2, 1, 0), id(1, 1, 0), id(1, 0, 1), id(2, 1, 1), id(1, 1, 1)};
  const uint32_t pyramid[] = {id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1), 12};
  p.addCell(CellType::Hexahedron, hex);
  p.addCell(CellType::Tetra, tet);
  p.addCell(CellType::Wedge, wedge);
  p.addCell(CellType::Pyramid, pyramid);
  return p;
}

struct Fields {
  std::vector<float> pressure, velocity;
};

Fields sampleFields(const Partition& p) {
  Fields f;
  for (const auto& x : p.points) {
    f.pressure.push_back(float(x.x * 2 - x.y + 0.5 * x.z));
    f.velocity.insert(f.velocity.end(), {float(x.y), float(-x.x), float(0.25 + x.z)});
  }
  return f;
}

// The attributes of each <DataArray .../> in the file, keyed by Name.
std::map<std::string, std::map<std::string, std::string>> dataArrays(const std::string& xml) {
  std::map<std::string, std::map<std::string, std::string>> out;
  const std::regex element("<DataArray ([^>]*)/>"), attribute("([A-Za-z_]+)=\"([^\"]*)\"");
  for (std::sregex_iterator e(xml.begin(), xml.end(), element), end; e != end; ++e) {
    std::map<std::string, std::string> attrs;
    const std::string body = (*e)[1];
    for (std::sregex_iterator a(body.begin(), body.end(), attribute); a != end; ++a) attrs[(*a)[1]] = (*a)[2];
    out[attrs["Name"]] = attrs;
  }
  return out;
}

uint64_t u64At(const std::string& file, size_t pos) {
  REQUIRE(pos + 8 <= file.size());
  uint64_t v;
  std::memcpy(&v, file.data() + pos, 8);
  return v;
}

struct DecodedArray {
  std::string bytes;
  uint64_t blocks = 0, block_size = 0, last_block = 0;  // compressed arrays only
  uint64_t end = 0;                                     // offset just past the array in the appended section
};

// Decodes one appended array following the VTK layout (UInt64 headers), checking the block header.
DecodedArray decodeArray(const std::string& file, size_t appended_start, uint64_t offset, bool compressed) {
  DecodedArray out;
  size_t pos = appended_start + offset;
  if (!compressed) {
    const uint64_t n = u64At(file, pos);
    REQUIRE(pos + 8 + n <= file.size());
    out.bytes = file.substr(pos + 8, n);
    out.end = pos + 8 + n - appended_start;
    return out;
  }
  out.blocks = u64At(file, pos);
  out.block_size = u64At(file, pos + 8);
  out.last_block = u64At(file, pos + 16);
  std::vector<uint64_t> sizes;
  for (uint64_t b = 0; b < out.blocks; ++b) sizes.push_back(u64At(file, pos + 24 + 8 * b));
  pos += 24 + 8 * out.blocks;
  for (uint64_t b = 0; b < out.blocks; ++b) {
    const bool partial_last = b + 1 == out.blocks && out.last_block != 0;
    std::string block(partial_last ? out.last_block : out.block_size, '\0');
    uLongf len = uLongf(block.size());
    REQUIRE(pos + sizes[b] <= file.size());
    REQUIRE(uncompress(reinterpret_cast<Bytef*>(block.data()), &len,
                       reinterpret_cast<const Bytef*>(file.data() + pos), uLong(sizes[b])) == Z_OK);
    REQUIRE(len == block.size());
    out.bytes += block;
    pos += sizes[b];
  }
  out.end = pos - appended_start;
  return out;
}

template <typename T>
std::vector<T> as(const std::string& bytes) {
  REQUIRE(bytes.size() % sizeof(T) == 0);
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), bytes.size());
  return v;
}

size_t appendedStart(const std::string& file) {
  const std::string open = "<AppendedData encoding=\"raw\">";
  const size_t at = file.find(open);
  REQUIRE(at != std::string::npos);
  size_t pos = at + open.size();
  while (pos < file.size() && std::isspace(static_cast<unsigned char>(file[pos]))) ++pos;
  REQUIRE(file[pos] == '_');
  return pos + 1;
}

}  // namespace

TEST_CASE("a vtu file has the VTK XML header and its appended arrays decode to the mesh and fields") {
  const bool compressed = GENERATE(true, false);
  const Partition mesh = sampleMesh();
  const Fields f = sampleFields(mesh);
  const VtuPointField fields[] = {{"pressure", 1, f.pressure}, {"velocity", 3, f.velocity}};
  VtuWriteOptions options;
  options.compressed = compressed;
  const std::string path = scratchDir(compressed ? "header_zlib" : "header_raw") + "/mesh.vtu";
  writeVtu(path, VtuMesh::of(mesh), fields, options);

  const std::string file = slurp(path);
  const size_t start = appendedStart(file);
  const std::string xml = file.substr(0, start);
  CHECK(xml.rfind("<?xml version=\"1.0\"?>\n", 0) == 0);
  CHECK(xml.find("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                 "header_type=\"UInt64\"") != std::string::npos);
  CHECK((xml.find("compressor=\"vtkZLibDataCompressor\"") != std::string::npos) == compressed);
  CHECK(xml.find("<Piece NumberOfPoints=\"13\" NumberOfCells=\"4\">") != std::string::npos);
  CHECK(xml.find("<PointData Scalars=\"pressure\" Vectors=\"velocity\">") != std::string::npos);
  const std::string closing = "\n  </AppendedData>\n</VTKFile>\n";
  REQUIRE(file.size() > closing.size());
  CHECK(file.substr(file.size() - closing.size()) == closing);

  auto arrays = dataArrays(xml);
  REQUIRE(arrays.size() == 6);
  CHECK(arrays["pressure"]["type"] == "Float32");
  CHECK(arrays["pressure"].count("NumberOfComponents") == 0);
  CHECK(arrays["velocity"]["type"] == "Float32");
  CHECK(arrays["velocity"]["NumberOfComponents"] == "3");
  CHECK(arrays["Points"]["type"] == "Float64");
  CHECK(arrays["Points"]["NumberOfComponents"] == "3");
  CHECK(arrays["connectivity"]["type"] == "Int64");
  CHECK(arrays["offsets"]["type"] == "Int64");
  CHECK(arrays["types"]["type"] == "UInt8");
  for (auto& [name, attrs] : arrays) CHECK(attrs["format"] == "appended");

  auto decode = [&](const std::string& name) {
    return decodeArray(file, start, std::stoull(arrays[name]["offset"]), compressed).bytes;
  };
  CHECK(as<float>(decode("pressure")) == f.pressure);
  CHECK(as<float>(decode("velocity")) == f.velocity);
  const auto xyz = as<double>(decode("Points"));
  REQUIRE(xyz.size() == 3 * mesh.points.size());
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    CHECK(xyz[3 * i] == mesh.points[i].x);
    CHECK(xyz[3 * i + 1] == mesh.points[i].y);
    CHECK(xyz[3 * i + 2] == mesh.points[i].z);
  }
  const auto conn = as<int64_t>(decode("connectivity"));
  CHECK(conn == std::vector<int64_t>(mesh.connectivity.begin(), mesh.connectivity.end()));
  // VTK's offsets are the end of each cell's node list: no leading zero.
  CHECK(as<int64_t>(decode("offsets")) == std::vector<int64_t>{8, 12, 18, 23});
  CHECK(as<uint8_t>(decode("types")) == std::vector<uint8_t>{12, 10, 13, 14});
}

TEST_CASE("compressed arrays are split into full blocks and a partial last block, as VTK writes them") {
  // 4096 points: 98304 bytes of points, exactly three 32 KiB blocks (last-block size 0); the
  // pressure's 16384 bytes are one partial block; 5000 connectivity entries are 40000 bytes.
  Partition mesh;
  for (int i = 0; i < 4096; ++i) mesh.points.push_back({double(i), std::sin(i * 0.1), double(i % 7)});
  for (uint32_t c = 0; c < 1250; ++c) {
    const uint32_t nodes[] = {c, c + 1, c + 2, c + 3};
    mesh.addCell(CellType::Tetra, nodes);
  }
  std::vector<float> pressure(mesh.points.size());
  for (size_t i = 0; i < pressure.size(); ++i) pressure[i] = float(i) * 0.5f;
  const VtuPointField fields[] = {{"p", 1, pressure}};

  const size_t block = GENERATE(size_t(32768), size_t(65536));
  VtuWriteOptions options;
  options.block_bytes = block;
  const std::string path = scratchDir("blocks_" + std::to_string(block)) + "/blocks.vtu";
  writeVtu(path, VtuMesh::of(mesh), fields, options);

  const std::string file = slurp(path);
  const size_t start = appendedStart(file);
  auto arrays = dataArrays(file.substr(0, start));
  auto layout = [&](const std::string& name) {
    return decodeArray(file, start, std::stoull(arrays[name]["offset"]), true);
  };
  auto expectBlocks = [&](const std::string& name, uint64_t bytes) {
    const DecodedArray a = layout(name);
    CHECK(a.block_size == block);
    CHECK(a.blocks == (bytes + block - 1) / block);
    CHECK(a.last_block == bytes % block);
    CHECK(a.bytes.size() == bytes);
  };
  expectBlocks("Points", 4096 * 24);
  expectBlocks("p", 4096 * 4);
  expectBlocks("connectivity", 5000 * 8);
  expectBlocks("offsets", 1250 * 8);
  expectBlocks("types", 1250);
  CHECK(as<float>(layout("p").bytes) == pressure);
  // The arrays follow each other in the appended section in XML order, without gaps, and the last one
  // ends where </AppendedData> begins.
  CHECK(std::stoull(arrays["p"]["offset"]) == 0);
  const char* order[] = {"p", "Points", "connectivity", "offsets", "types"};
  for (int i = 0; i + 1 < 5; ++i) CHECK(layout(order[i]).end == std::stoull(arrays[order[i + 1]]["offset"]));
  CHECK(start + layout("types").end == file.size() - std::strlen("\n  </AppendedData>\n</VTKFile>\n"));
}

TEST_CASE("an empty mesh is written with empty arrays") {
  Partition empty;
  const std::string path = scratchDir("empty") + "/empty.vtu";
  writeVtu(path, VtuMesh::of(empty), {});
  const std::string file = slurp(path);
  const size_t start = appendedStart(file);
  CHECK(file.find("NumberOfPoints=\"0\" NumberOfCells=\"0\"") != std::string::npos);
  auto arrays = dataArrays(file.substr(0, start));
  for (const char* name : {"Points", "connectivity", "offsets", "types"}) {
    const DecodedArray a = decodeArray(file, start, std::stoull(arrays[name]["offset"]), true);
    CHECK(a.blocks == 0);
    CHECK(a.bytes.empty());
  }
}

TEST_CASE("names are escaped in the XML") {
  const Partition mesh = sampleMesh();
  const Fields f = sampleFields(mesh);
  const VtuPointField fields[] = {{"a<b&\"c\"", 1, f.pressure}};
  const std::string path = scratchDir("escape") + "/escape.vtu";
  writeVtu(path, VtuMesh::of(mesh), fields);
  CHECK(slurp(path).find("Name=\"a&lt;b&amp;&quot;c&quot;\"") != std::string::npos);
}

TEST_CASE("a written vtu reads back through the dataset reader unchanged") {
  const bool compressed = GENERATE(true, false);
  const Partition mesh = sampleMesh();
  const Fields f = sampleFields(mesh);
  const VtuPointField fields[] = {{"pressure", 1, f.pressure}, {"velocity", 3, f.velocity}};
  VtuWriteOptions options;
  options.compressed = compressed;
  const std::string path = scratchDir(compressed ? "roundtrip_zlib" : "roundtrip_raw") + "/mesh.vtu";
  writeVtu(path, VtuMesh::of(mesh), fields, options);

  ReadOptions read;
  read.field = "pressure";
  const Partition back = readPartition({path, 7}, read);
  CHECK(back.index == 7);
  CHECK(back.points == mesh.points);
  CHECK(back.types == mesh.types);
  CHECK(back.offsets == mesh.offsets);
  CHECK(back.connectivity == mesh.connectivity);
  CHECK(back.scalars == f.pressure);

  read.field = "velocity";  // vectors load as their magnitude
  const Partition speed = readPartition({path, 7}, read);
  REQUIRE(speed.scalars.size() == mesh.points.size());
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    const double m = std::sqrt(double(f.velocity[3 * i]) * f.velocity[3 * i] +
                               double(f.velocity[3 * i + 1]) * f.velocity[3 * i + 1] +
                               double(f.velocity[3 * i + 2]) * f.velocity[3 * i + 2]);
    CHECK(speed.scalars[i] == Approx(m).epsilon(1e-6));
  }
}

TEST_CASE("a pvtu declares the fields and lists its pieces in order") {
  const std::string dir = scratchDir("pvtu");
  const Partition mesh = sampleMesh();
  const Fields f = sampleFields(mesh);
  const VtuPointField fields[] = {{"pressure", 1, f.pressure}, {"velocity", 3, f.velocity}};
  const std::vector<std::string> pieces{"piece_0.vtu", "piece_1.vtu"};
  for (const auto& p : pieces) writeVtu(dir + "/" + p, VtuMesh::of(mesh), fields);
  const VtuFieldDecl decls[] = {{"pressure", 1}, {"velocity", 3}};
  writePvtu(dir + "/all.pvtu", pieces, decls);

  const std::string xml = slurp(dir + "/all.pvtu");
  CHECK(xml.find("<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\"") !=
        std::string::npos);
  CHECK(xml.find("<PUnstructuredGrid GhostLevel=\"0\">") != std::string::npos);
  CHECK(xml.find("<PDataArray type=\"Float32\" Name=\"pressure\"/>") != std::string::npos);
  CHECK(xml.find("<PDataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\"/>") !=
        std::string::npos);
  CHECK(
      xml.find("<PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>") !=
      std::string::npos);
  CHECK(xml.find("<Piece Source=\"piece_0.vtu\"/>\n    <Piece Source=\"piece_1.vtu\"/>") !=
        std::string::npos);

  const auto sources = resolveDataset({dir + "/all.pvtu"});
  REQUIRE(sources.size() == 2);
  CHECK(fs::path(sources[0].path).filename() == "piece_0.vtu");
  CHECK(fs::path(sources[1].path).filename() == "piece_1.vtu");
  CHECK(sources[1].index == 1);
  CHECK(readPartition(sources[1], {}).cellCount() == 4);
}

TEST_CASE("a write that cannot happen fails naming the path") {
  const Partition mesh = sampleMesh();
  const std::string bad = scratchDir("fail") + "/no_such_dir/mesh.vtu";
  try {
    writeVtu(bad, VtuMesh::of(mesh), {});
    FAIL("writeVtu did not throw");
  } catch (const RuntimeError& e) {
    CHECK(std::string(e.what()).find(bad) != std::string::npos);
  }
  const std::string bad_pvtu = scratchDir("fail") + "/no_such_dir/all.pvtu";
  CHECK_THROWS_WITH(writePvtu(bad_pvtu, {}, {}), Catch::Contains(bad_pvtu));
#ifdef __linux__
  // A full device: the failure shows up on a later write or on close, and must not be lost.
  if (fs::exists("/dev/full"))
    CHECK_THROWS_WITH(writeVtu("/dev/full", VtuMesh::of(mesh), {}), Catch::Contains("/dev/full"));
#endif
}
