// Files written by VTK itself: tests/data/vtk_written/ holds what VTK 9.1's own writers (Debian's
// python3-vtk9, through regenerate.py there) make of the grid below in every variant they offer. Each
// must read to exactly the cells, points and field of the same grid in the project's own format, and
// render to the same image, bit for bit; every cell range must equal the project file's.
//
// This test writes that grid in the project's own format to build/test-output/vtk_written/source/,
// which is what regenerate.py converts: change the grid, run this test, run the script, commit.
#include "support/catch.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "common/io/vtu_writer.h"
#include "common/model/camera.h"
#include "display/local_renderer.h"
#include "tests/support/image_checks.h"
#include "tests/support/test_paths.h"
#include "tests/support/vtk_test_files.h"

using namespace tessera;
namespace fs = std::filesystem;

namespace {

// 2 x 2 x 1 cubes on a sheared lattice, cube c split as c % 4 says: a hexahedron, 2 wedges, 6
// pyramids around its centre, or 6 tetrahedra (the airflow dataset's decompositions). Coordinates
// are multiples of 1/128 and field values of 1/16, below 100: short binary fractions that every
// writer stores exactly, the legacy ASCII one too (it prints floats with 6 significant digits and
// doubles with 11), so the comparisons below can be exact.
constexpr int kNx = 2, kNy = 2, kNz = 1;
constexpr int kCubes = kNx * kNy * kNz;

struct SourceGrid {
  std::vector<glm::dvec3> points;
  std::vector<float> pressure;  // per point
  std::vector<float> velocity;  // 3 per point
  std::vector<CellType> types;
  std::vector<std::vector<uint32_t>> cells;
  std::vector<int> cube_of_cell;
};

SourceGrid sourceGrid() {
  SourceGrid g;
  auto node = [](int i, int j, int k) { return uint32_t(i + (kNx + 1) * (j + (kNy + 1) * k)); };
  auto addPoint = [&](glm::dvec3 p) {
    const int n = int(g.points.size());
    g.points.push_back(p);
    g.pressure.push_back(float((n * 37) % 200) / 16.0f - 3.0f);
    g.velocity.insert(g.velocity.end(), {float(n % 7) / 2.0f, -1.25f, float((n * 3) % 11) / 4.0f});
  };
  for (int k = 0; k <= kNz; ++k)
    for (int j = 0; j <= kNy; ++j)
      for (int i = 0; i <= kNx; ++i)
        addPoint({0.5 * i + j / 16.0, 0.75 * j - i / 32.0 + k / 64.0, 0.625 * k + (i * j) / 128.0});
  constexpr std::array<std::array<uint8_t, 4>, 6> kTets{
      {{0, 1, 2, 6}, {0, 5, 1, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 7, 4, 6}}};
  constexpr std::array<std::array<uint8_t, 6>, 2> kWedges{{{0, 2, 1, 4, 6, 5}, {0, 3, 2, 4, 7, 6}}};
  constexpr std::array<std::array<uint8_t, 4>, 6> kPyramidBases{
      {{0, 3, 7, 4}, {1, 5, 6, 2}, {0, 4, 5, 1}, {3, 2, 6, 7}, {0, 1, 2, 3}, {4, 7, 6, 5}}};
  int cube = 0;
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i, ++cube) {
        const uint32_t v[8] = {
            node(i, j, k),     node(i + 1, j, k),     node(i + 1, j + 1, k),     node(i, j + 1, k),
            node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)};
        auto add = [&](CellType t, std::vector<uint32_t> nodes) {
          g.types.push_back(t);
          g.cells.push_back(std::move(nodes));
          g.cube_of_cell.push_back(cube);
        };
        switch (cube % 4) {
          case 0:
            add(CellType::Hexahedron, {v, v + 8});
            break;
          case 1:
            for (const auto& w : kWedges)
              add(CellType::Wedge, {v[w[0]], v[w[1]], v[w[2]], v[w[3]], v[w[4]], v[w[5]]});
            break;
          case 2: {
            glm::dvec3 c(0.0);
            for (uint32_t n : v) c += g.points[n] / 8.0;
            const uint32_t apex = uint32_t(g.points.size());
            addPoint(c);
            for (const auto& b : kPyramidBases)
              add(CellType::Pyramid, {v[b[0]], v[b[1]], v[b[2]], v[b[3]], apex});
            break;
          }
          default:
            for (const auto& t : kTets) add(CellType::Tetra, {v[t[0]], v[t[1]], v[t[2]], v[t[3]]});
            break;
        }
      }
  return g;
}

// The cells of cubes [cube_begin, cube_end) with the nodes they use (in increasing grid order) and
// those nodes' field values: one partition as a partitioned writer would cut it.
struct Piece {
  Partition mesh;
  std::vector<float> pressure, velocity;
};

Piece pieceOf(const SourceGrid& g, int cube_begin, int cube_end) {
  std::vector<uint32_t> used;
  for (size_t c = 0; c < g.cells.size(); ++c)
    if (g.cube_of_cell[c] >= cube_begin && g.cube_of_cell[c] < cube_end)
      used.insert(used.end(), g.cells[c].begin(), g.cells[c].end());
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  Piece p;
  for (uint32_t n : used) {
    p.mesh.points.push_back(g.points[n]);
    p.pressure.push_back(g.pressure[n]);
    p.velocity.insert(p.velocity.end(), &g.velocity[3 * n], &g.velocity[3 * n] + 3);
  }
  for (size_t c = 0; c < g.cells.size(); ++c) {
    if (g.cube_of_cell[c] < cube_begin || g.cube_of_cell[c] >= cube_end) continue;
    std::vector<uint32_t> nodes;
    for (uint32_t n : g.cells[c])
      nodes.push_back(uint32_t(std::lower_bound(used.begin(), used.end(), n) - used.begin()));
    p.mesh.addCell(g.types[c], nodes);
  }
  return p;
}

void writePiece(const std::string& path, const Piece& p) {
  const VtuPointField fields[] = {{"pressure", 1, p.pressure}, {"velocity", 3, p.velocity}};
  writeVtu(path, VtuMesh::of(p.mesh), fields);
}

// The grid in the project's own format: grid.vtu (one piece) and pieces/grid.pvtu over two pieces.
std::string writeSource() {
  const std::string dir = test::binaryPath("test-output/vtk_written/source");
  fs::create_directories(dir + "/pieces");
  const SourceGrid g = sourceGrid();
  writePiece(dir + "/grid.vtu", pieceOf(g, 0, kCubes));
  writePiece(dir + "/pieces/grid_0.vtu", pieceOf(g, 0, kCubes / 2));
  writePiece(dir + "/pieces/grid_1.vtu", pieceOf(g, kCubes / 2, kCubes));
  const std::string sources[] = {"grid_0.vtu", "grid_1.vtu"};
  const VtuFieldDecl decls[] = {{"pressure", 1}, {"velocity", 3}};
  writePvtu(dir + "/pieces/grid.pvtu", sources, decls);
  return dir;
}

std::string dataDir() {
  return test::sourcePath("tests/data/vtk_written");
}

std::vector<Partition> readAll(const std::string& path, const std::string& field, uint64_t first_cell = 0,
                               uint64_t cell_count = UINT64_MAX) {
  ReadOptions o;
  o.field = field;
  o.first_cell = first_cell;
  o.cell_count = cell_count;
  std::vector<Partition> parts;
  for (const auto& src : resolveDataset({path})) parts.push_back(readPartition(src, o));
  return parts;
}

void requireSame(const std::vector<Partition>& got, const std::vector<Partition>& want) {
  REQUIRE(got.size() == want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    INFO("partition " << i);
    REQUIRE(got[i].index == want[i].index);
    REQUIRE(got[i].first_local == want[i].first_local);
    REQUIRE(got[i].points == want[i].points);
    REQUIRE(got[i].types == want[i].types);
    REQUIRE(got[i].offsets == want[i].offsets);
    REQUIRE(got[i].connectivity == want[i].connectivity);
    REQUIRE(got[i].scalars == want[i].scalars);
  }
}

std::pair<float, float> fieldRange(const std::vector<Partition>& parts) {
  float lo = INFINITY, hi = -INFINITY;
  for (const auto& p : parts)
    for (float v : p.scalars) lo = std::min(lo, v), hi = std::max(hi, v);
  return {lo, hi};
}

uint64_t cellCount(const std::vector<Partition>& parts) {
  uint64_t n = 0;
  for (const auto& p : parts) n += p.cellCount();
  return n;
}

Image render(const std::vector<Partition>& parts, std::pair<float, float> range) {
  Bounds bounds;
  for (const auto& p : parts) bounds.extend(p.bounds());
  TransferFunction tf = TransferFunction::preset("spike");
  tf.resolveRange(range.first, range.second);
  const View view(Camera::framing(bounds, 1.5, 30, 20), 96, 64, bounds);
  PbvrOptions o;
  o.level = 2;
  o.repetitions = 2;
  o.seed = 11;
  o.threads = 2;
  o.dt = bounds.diagonal() / 20;
  return renderPbvr(parts, tf, view, {0.1, 0.1, 0.2}, o).image;
}

// The variants regenerate.py writes: single .vtu and .vtk files, and partitioned datasets (an index
// file in a directory of its own).
const std::vector<std::string> kSingleFiles = {
    "vtu_ascii.vtu",
    "vtu_binary.vtu",
    "vtu_binary_zlib.vtu",
    "vtu_binary_lz4_header64.vtu",
    "vtu_binary_lzma.vtu",
    "vtu_appended_raw.vtu",
    "vtu_appended_raw_zlib_int32.vtu",
    "vtu_appended_raw_lz4.vtu",
    "vtu_appended_raw_lzma_header64.vtu",
    "vtu_appended_base64.vtu",
    "vtu_appended_base64_zlib_bigendian.vtu",
    "legacy_42_ascii.vtk",
    "legacy_42_binary.vtk",
    "legacy_51_ascii.vtk",
    "legacy_51_binary.vtk",
};
const std::vector<std::string> kPartitioned = {
    "pvtu/grid.pvtu",
    "vtm/grid.vtm",
};

}  // namespace

TEST_CASE("the committed VTK-written files are exactly the variants this test checks") {
  writeSource();
  std::set<std::string> expected(kSingleFiles.begin(), kSingleFiles.end());
  for (const auto& p : kPartitioned) expected.insert(p);
  std::set<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dataDir())) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dataDir()).string();
    const std::string ext = e.path().extension().string();
    // Pieces and leaves are read through their index files.
    if (rel.find('/') != std::string::npos && ext == ".vtu") continue;
    if (ext == ".vtu" || ext == ".vtk" || ext == ".pvtu" || ext == ".vtm") found.insert(rel);
  }
  CHECK(found == expected);
}

TEST_CASE("every file VTK writes reads to the project file's cells and field and renders the same bits") {
  const std::string source = writeSource();
  const auto reference = readAll(source + "/grid.vtu", "pressure");
  const auto reference_pieces = readAll(source + "/pieces/grid.pvtu", "pressure");
  const auto ref_range = fieldRange(reference);
  REQUIRE(cellCount(reference) == 1 + 2 + 6 + 6);
  REQUIRE(ref_range.first < ref_range.second);
  const Image ref_image = render(reference, ref_range);
  const Image ref_pieces_image = render(reference_pieces, ref_range);
  // The image shows the data (not only background), so equal images mean something.
  Image blank(ref_image.width, ref_image.height);
  for (size_t i = 0; i < blank.rgb.size(); i += 3)
    blank.rgb[i] = 26, blank.rgb[i + 1] = 26, blank.rgb[i + 2] = 51;
  REQUIRE(test::differingPixels(ref_image, blank) > size_t(ref_image.width * ref_image.height / 20));
  const auto ref_velocity = readAll(source + "/grid.vtu", "velocity");

  auto check = [&](const std::string& name, const std::vector<Partition>& want, const Image& want_image) {
    INFO(name);
    const std::string path = dataDir() + "/" + name;
    const auto got = readAll(path, "pressure");
    CHECK(cellCount(got) == cellCount(want));
    CHECK(fieldRange(got) == fieldRange(want));
    requireSame(got, want);
    const Image image = render(got, ref_range);
    const size_t differing = test::differingPixels(image, want_image);
    if (differing != 0)
      test::saveImagesForInspection("vtk_written-" + fs::path(name).stem().string(), image, want_image);
    CHECK(differing == 0);
  };
  for (const auto& name : kSingleFiles) {
    check(name, reference, ref_image);
    INFO(name);
    const std::string path = dataDir() + "/" + name;
    // The vector field, read as its magnitude.
    requireSame(readAll(path, "velocity"), ref_velocity);
    // Three cell ranges, each equal to the same range of the project file.
    for (const auto& [first, count] : std::vector<std::pair<uint64_t, uint64_t>>{{0, 5}, {5, 5}, {10, 100}})
      requireSame(readAll(path, "pressure", first, count),
                  readAll(source + "/grid.vtu", "pressure", first, count));
    // Described: the same cells by type; the numeric point fields, none of the string or bit arrays.
    const PartitionInfo info = describePartition(resolveDataset({path})[0]);
    const PartitionInfo ref_info = describePartition(resolveDataset({source + "/grid.vtu"})[0]);
    CHECK(info.cells_by_type == ref_info.cells_by_type);
    std::set<std::string> point_fields;
    for (const auto& f : info.fields)
      if (f.point_data) point_fields.insert(f.name);
    CHECK(point_fields.count("pressure") == 1);
    CHECK(point_fields.count("velocity") == 1);
    CHECK(point_fields.count("node_name") == 0);
    CHECK(point_fields.count("node_flag") == 0);
  }
  for (const auto& name : kPartitioned) check(name, reference_pieces, ref_pieces_image);
}

TEST_CASE("asking for a string or bit array of a VTK-written file names the file, the place and the type") {
  writeSource();
  for (const auto& name : kSingleFiles) {
    INFO(name);
    const std::string path = dataDir() + "/" + name;
    for (const std::string field : {"node_name", "node_flag"}) {
      ReadOptions o;
      o.field = field;
      try {
        readPartition(resolveDataset({path})[0], o);
        FAIL("no error");
      } catch (const InputError& e) {
        // The array's header: a byte offset in BINARY legacy files, else a line.
        const std::string msg = e.what();
        const bool binary_legacy = name.starts_with("legacy") && name.find("binary") != std::string::npos;
        REQUIRE(msg.starts_with(path + ":"));
        if (binary_legacy)
          CHECK(msg.starts_with(path + ": byte "));
        else
          CHECK(std::isdigit(static_cast<unsigned char>(msg[path.size() + 1])));
        CHECK(test::contains(msg, "field '" + field + "' is an array of type '"));
        CHECK(test::contains(msg, "', which cannot be rendered; only numeric arrays can"));
      }
    }
  }
}

namespace {

std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string readError(const std::string& path) {
  ReadOptions o;
  o.field = "pressure";
  try {
    readPartition(PartitionSource{path, 0}, o);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("reading " << path << " did not throw an InputError");
  return {};
}

// File offset of the block header of the appended DataArray named `name`.
size_t appendedBlock(const std::string& text, const std::string& name) {
  const size_t data = text.find('_', text.find("<AppendedData")) + 1;
  const size_t attr = text.find("offset=\"", text.find("Name=\"" + name + "\"")) + 8;
  return data + std::stoul(text.substr(attr, text.find('"', attr) - attr));
}

}  // namespace

TEST_CASE("damaged copies of VTK-written compressed files give errors naming the file and the byte") {
  test::ScratchDir dir;
  SECTION("an LZ4 block whose compressed size is one byte short") {
    std::string text = fileText(dataDir() + "/vtu_appended_raw_lz4.vtu");
    const size_t header = appendedBlock(text, "Points");
    // UInt32 header: 1 block of 19 * 3 doubles, then its compressed size.
    REQUIRE(test::le32(text, header) == 1);
    REQUIRE(test::le32(text, header + 8) == 19 * 3 * 8);
    test::putLe32(text, header + 12, test::le32(text, header + 12) - 1);
    const auto path = dir.write("lz4.vtu", text);
    const auto msg = readError(path);
    CHECK(test::contains(msg, path + ": byte " + std::to_string(header + 16) + ": "));
    CHECK(test::contains(
        msg, "DataArray 'Points': LZ4 block 0 of 1 does not decompress to 456 bytes (corrupt LZ4 data)"));
  }
  SECTION("an LZMA block that is not an .xz stream") {
    std::string text = fileText(dataDir() + "/vtu_appended_raw_lzma_header64.vtu");
    const size_t stream = appendedBlock(text, "Points") + 4 * 8;  // UInt64 header of 4 words
    REQUIRE(text.compare(stream, 6,
                         "\xFD"
                         "7zXZ\0",
                         6) == 0);
    text[stream + 1] = 'X';
    const auto path = dir.write("lzma.vtu", text);
    const auto msg = readError(path);
    CHECK(test::contains(msg, path + ": byte " + std::to_string(stream) + ": "));
    CHECK(test::contains(
        msg, "DataArray 'Points': LZMA block 0 of 1 does not decompress to 456 bytes (not an .xz stream)"));
  }
  SECTION("a file cut inside a compressed block") {
    const std::string text = fileText(dataDir() + "/vtu_appended_raw_lzma_header64.vtu");
    const size_t header = appendedBlock(text, "Points");
    const auto path = dir.write("cut.vtu", text.substr(0, header + 4 * 8 + 10));
    const auto msg = readError(path);
    CHECK(test::contains(msg, path + ": byte "));
    CHECK(test::contains(msg, "truncated DataArray 'Points': expected "));
  }
  SECTION("a legacy BINARY file cut inside its QA records") {
    const std::string text = fileText(dataDir() + "/legacy_42_binary.vtk");
    const size_t record = text.find("CONVERT 1.0");
    REQUIRE(record != std::string::npos);
    const auto path = dir.write("cut.vtk", text.substr(0, record + 4));
    const auto msg = readError(path);
    CHECK(test::contains(msg, path + ": byte " + std::to_string(record - 1) + ": "));
    CHECK(test::contains(
        msg, "truncated array 'QA%20Records': string 0 of 11 bytes runs past the end of the file"));
  }
}
