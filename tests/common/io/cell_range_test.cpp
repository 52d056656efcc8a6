// Cell-range reads (ReadOptions::first_cell / cell_count): a file read in k ranges gives exactly the
// cells, node coordinates, field values and cell ids of the whole read, in every format; and a range
// of a large compressed .vtu needs memory for the range, not the file.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/catch.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/base/error.h"
#include "common/datasets/airflow.h"
#include "common/io/dataset.h"
#include "tests/support/test_paths.h"
#include "tests/support/vtk_test_files.h"

using namespace tessera;

namespace {

// A lattice of 5 x 4 x 3 cubes whose cells cycle through every supported VTK type (a voxel too), with
// a point scalar, a point vector and a cell scalar. Cells need not tile space for a reader test.
struct MixedGrid {
  std::vector<double> points;  // xyz
  std::vector<int> types;
  std::vector<std::vector<int64_t>> cells;
  std::vector<float> temperature, velocity, pressure;
};

MixedGrid mixedGrid() {
  constexpr int nx = 6, ny = 5, nz = 4;
  MixedGrid g;
  auto id = [&](int i, int j, int k) { return int64_t(i + nx * (j + ny * k)); };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const size_t n = g.temperature.size();
        g.points.insert(g.points.end(), {0.1 * i, 0.3 * j + 0.01 * i, 0.7 * k - 1.0});
        g.temperature.push_back(1.5f * float(n) - 2.0f);
        g.velocity.insert(g.velocity.end(), {float(n), 2.0f, -2.0f * float(n % 3)});
      }
  const int vtk_types[] = {10, 11, 12, 13, 14};
  int c = 0;
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i, ++c) {
        const int64_t v[8] = {
            id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        const int t = vtk_types[c % 5];
        g.types.push_back(t);
        switch (t) {
          case 10:
            g.cells.push_back({v[0], v[1], v[3], v[4]});
            break;
          case 11:
            g.cells.push_back({v[0], v[1], v[3], v[2], v[4], v[5], v[7], v[6]});
            break;
          case 12:
            g.cells.push_back({v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]});
            break;
          case 13:
            g.cells.push_back({v[0], v[1], v[3], v[4], v[5], v[7]});
            break;
          default:
            g.cells.push_back({v[0], v[1], v[2], v[3], v[4]});
            break;
        }
        g.pressure.push_back(10.0f * float(c) + 0.125f);
      }
  return g;
}

template <typename T>
void put(std::string& out, const std::vector<T>& v, bool binary) {
  if (binary) {
    for (T x : v) test::appendBytes<T>(out, x, /*big_endian=*/true);
    out += "\n";
    return;
  }
  char buf[64];
  for (size_t i = 0; i < v.size(); ++i) {
    if constexpr (std::is_floating_point_v<T>)
      std::snprintf(buf, sizeof buf, "%.17g", double(v[i]));
    else
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v[i]));
    out += buf;
    out += (i + 1) % 9 == 0 || i + 1 == v.size() ? "\n" : " ";
  }
}

std::string legacyFile(const MixedGrid& g, bool binary, bool vtk51) {
  const size_t np = g.temperature.size(), nc = g.types.size();
  std::string s = vtk51 ? "# vtk DataFile Version 5.1\nmixed\n" : "# vtk DataFile Version 3.0\nmixed\n";
  s += binary ? "BINARY\n" : "ASCII\n";
  s += "DATASET UNSTRUCTURED_GRID\nPOINTS " + std::to_string(np) + " double\n";
  put(s, g.points, binary);
  if (vtk51) {
    std::vector<int64_t> offsets{0}, conn;
    for (const auto& c : g.cells) {
      conn.insert(conn.end(), c.begin(), c.end());
      offsets.push_back(int64_t(conn.size()));
    }
    s += "CELLS " + std::to_string(offsets.size()) + " " + std::to_string(conn.size()) + "\n";
    s += "OFFSETS vtktypeint64\n";
    put(s, offsets, binary);
    s += "CONNECTIVITY vtktypeint64\n";
    put(s, conn, binary);
  } else {
    std::vector<int32_t> values;
    for (const auto& c : g.cells) {
      values.push_back(int32_t(c.size()));
      values.insert(values.end(), c.begin(), c.end());
    }
    s += "CELLS " + std::to_string(nc) + " " + std::to_string(values.size()) + "\n";
    put(s, values, binary);
  }
  s += "CELL_TYPES " + std::to_string(nc) + "\n";
  put(s, std::vector<int32_t>(g.types.begin(), g.types.end()), binary);
  s += "CELL_DATA " + std::to_string(nc) + "\nFIELD FieldData 1\npressure 1 " + std::to_string(nc) +
       " float\n";
  put(s, g.pressure, binary);
  s += "POINT_DATA " + std::to_string(np) + "\nSCALARS temperature float 1\nLOOKUP_TABLE default\n";
  put(s, g.temperature, binary);
  s += "VECTORS velocity float\n";
  put(s, g.velocity, binary);
  return s;
}

enum class Encoding { Ascii, Base64Inline, AppendedRaw, AppendedBase64 };

// A .vtu of the grid; compressed arrays use 40-byte zlib blocks, so values straddle blocks.
std::string vtuFile(const MixedGrid& g, Encoding e, bool compressed) {
  std::string appended;
  auto array = [&](const std::string& name, const std::string& type, int comps, const std::string& bytes,
                   const std::string& text) {
    std::string tag = "<DataArray type=\"" + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" +
                      std::to_string(comps) + "\"";
    std::string block;
    if (e != Encoding::Ascii) {
      std::string header, data = bytes;
      if (compressed) {
        const auto z = test::zlibBlocks(bytes, 40, false, false);
        header = z.header;
        data = z.blocks;
      } else {
        test::appendBytes<uint32_t>(header, uint32_t(bytes.size()), false);
      }
      block = e == Encoding::AppendedRaw ? header + data : test::base64(header) + test::base64(data);
    }
    switch (e) {
      case Encoding::Ascii:
        return tag + " format=\"ascii\">\n" + text + "\n</DataArray>\n";
      case Encoding::Base64Inline:
        return tag + " format=\"binary\">\n" + block + "\n</DataArray>\n";
      default:
        tag += " format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
        appended += block;
        return tag;
    }
  };
  auto encode = [&](const std::string& name, const std::string& type, int comps, const auto& v) {
    std::string bytes, text;
    char buf[64];
    for (auto x : v) {
      test::appendBytes(bytes, x, false);
      if constexpr (std::is_floating_point_v<decltype(x)>)
        std::snprintf(buf, sizeof buf, "%.17g ", double(x));
      else
        std::snprintf(buf, sizeof buf, "%lld ", static_cast<long long>(x));
      text += buf;
    }
    return array(name, type, comps, bytes, text);
  };
  std::vector<int64_t> conn, offsets;
  for (const auto& c : g.cells) {
    conn.insert(conn.end(), c.begin(), c.end());
    offsets.push_back(int64_t(conn.size()));
  }
  std::string body = "<Piece NumberOfPoints=\"" + std::to_string(g.temperature.size()) +
                     "\" NumberOfCells=\"" + std::to_string(g.types.size()) + "\">\n<PointData>\n";
  body += encode("temperature", "Float32", 1, g.temperature);
  body += encode("velocity", "Float32", 3, g.velocity);
  body += "</PointData>\n<CellData>\n" + encode("pressure", "Float32", 1, g.pressure);
  body += "</CellData>\n<Points>\n" + encode("Points", "Float64", 3, g.points) + "</Points>\n<Cells>\n";
  body += encode("connectivity", "Int64", 1, conn) +
          encode("offsets", "Int32", 1, std::vector<int32_t>(offsets.begin(), offsets.end()));
  body += encode("types", "UInt8", 1, std::vector<uint8_t>(g.types.begin(), g.types.end()));
  body += "</Cells>\n</Piece>\n";
  std::string s =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
      "byte_order=\"LittleEndian\" header_type=\"UInt32\"";
  if (compressed) s += " compressor=\"vtkZLibDataCompressor\"";
  s += ">\n<UnstructuredGrid>\n" + body + "</UnstructuredGrid>\n";
  if (e == Encoding::AppendedRaw || e == Encoding::AppendedBase64)
    s += std::string("<AppendedData encoding=\"") + (e == Encoding::AppendedRaw ? "raw" : "base64") +
         "\">\n_" + appended + "\n</AppendedData>\n";
  return s + "</VTKFile>\n";
}

Partition readRange(const std::string& path, const std::string& field, uint64_t first, uint64_t count) {
  ReadOptions o;
  o.field = field;
  o.first_cell = first;
  o.cell_count = count;
  return readPartition(PartitionSource{path, 7}, o);
}

// Checks that `parts` (consecutive ranges) together are exactly `whole`, cell by cell.
void requireSameCells(const Partition& whole, const std::vector<Partition>& parts) {
  uint64_t next = 0;
  for (const auto& p : parts) {
    REQUIRE(p.first_local == std::min<uint64_t>(next, whole.cellCount()));
    REQUIRE(p.scalars.size() == (whole.scalars.empty() ? 0 : p.points.size()));
    // The kept nodes are a subsequence of the whole read's nodes, in the same order.
    size_t w = 0;
    for (const auto& pt : p.points) {
      while (w < whole.points.size() && whole.points[w] != pt) ++w;
      REQUIRE(w < whole.points.size());
      ++w;
    }
    for (size_t c = 0; c < p.cellCount(); ++c) {
      const size_t wc = size_t(p.first_local + c);
      REQUIRE(wc < whole.cellCount());
      REQUIRE(p.cellId(c) == whole.cellId(wc));
      REQUIRE(p.types[c] == whole.types[wc]);
      const auto a = p.cellNodes(c);
      const auto b = whole.cellNodes(wc);
      REQUIRE(a.size() == b.size());
      for (size_t k = 0; k < a.size(); ++k) {
        REQUIRE(p.points[a[k]] == whole.points[b[k]]);
        if (!whole.scalars.empty()) REQUIRE(p.scalars[a[k]] == whole.scalars[b[k]]);
      }
    }
    next += p.cellCount();
  }
  REQUIRE(next == whole.cellCount());
}

// Whole read vs. k-range reads for k = 1, 2, 3, 7, ranges of one cell, and an empty range past the end.
void requireSplitReadsEqualWhole(const std::string& path, const std::string& field) {
  ReadOptions o;
  o.field = field;
  const Partition whole = readPartition(PartitionSource{path, 7}, o);
  const uint64_t n = whole.cellCount();
  REQUIRE(countCells(PartitionSource{path, 7}) == n);
  for (uint64_t k : {uint64_t(1), uint64_t(2), uint64_t(3), uint64_t(7), n}) {
    INFO(path << " field '" << field << "' in " << k << " ranges");
    std::vector<Partition> parts;
    for (uint64_t r = 0; r < k; ++r) {
      const uint64_t a = n * r / k, b = n * (r + 1) / k;
      parts.push_back(readRange(path, field, a, b - a));
    }
    requireSameCells(whole, parts);
  }
  const Partition past = readRange(path, field, n + 5, 10);
  CHECK(past.cellCount() == 0);
  CHECK(past.points.empty());
  CHECK(past.scalars.empty());
  CHECK(past.first_local == n);
}

}  // namespace

TEST_CASE("legacy files read in cell ranges give exactly the whole read's cells and fields") {
  const MixedGrid g = mixedGrid();
  test::ScratchDir dir;
  for (bool binary : {false, true})
    for (bool vtk51 : {false, true}) {
      const std::string path =
          dir.write(std::string("mixed_") + (binary ? "bin" : "ascii") + (vtk51 ? "51" : "") + ".vtk",
                    legacyFile(g, binary, vtk51));
      for (const char* field : {"temperature", "velocity", "pressure", ""})
        requireSplitReadsEqualWhole(path, field);
    }
}

TEST_CASE("vtu files read in cell ranges give exactly the whole read's cells and fields in every encoding") {
  const MixedGrid g = mixedGrid();
  test::ScratchDir dir;
  int i = 0;
  for (Encoding e :
       {Encoding::Ascii, Encoding::Base64Inline, Encoding::AppendedRaw, Encoding::AppendedBase64})
    for (bool compressed : {false, true}) {
      if (e == Encoding::Ascii && compressed) continue;
      const std::string path = dir.write("mixed" + std::to_string(i++) + ".vtu", vtuFile(g, e, compressed));
      for (const char* field : {"temperature", "velocity", "pressure", ""})
        requireSplitReadsEqualWhole(path, field);
    }
}

TEST_CASE("a cell field converted to points has the whole read's node values in a split read") {
  const MixedGrid g = mixedGrid();
  test::ScratchDir dir;
  const std::string path = dir.write("mixed.vtu", vtuFile(g, Encoding::AppendedRaw, true));
  // File node 1 is used by cells 0 and 1 (and no other): in range [0, 1) it is kept node 1, in range
  // [1, 2) kept node 0. Its value must be the average over both cells in each read.
  const Partition first = readRange(path, "pressure", 0, 1);
  const Partition second = readRange(path, "pressure", 1, 1);
  REQUIRE(first.points.size() == 4);
  REQUIRE(first.points[1] == second.points[0]);
  CHECK(first.scalars[1] == second.scalars[0]);
  CHECK(first.scalars[1] == float((double(g.pressure[0]) + double(g.pressure[1])) / 2.0));
}

TEST_CASE("the spx and squareBend files split in 3 ranges equal their whole reads") {
  struct Case {
    std::string file, field;
  };
  for (const auto& c : std::vector<Case>{{"spx.vtk", "scalars"},
                                         {"squareBend/processor0_156.vtk", "p"},
                                         {"squareBend/processor1_156.vtk", "U"},
                                         {"squareBend/processor3_156.vtk", "T"}}) {
    const std::string path = test::testData(c.file);
    ReadOptions o;
    o.field = c.field;
    const Partition whole = readPartition(PartitionSource{path, 2}, o);
    const uint64_t n = whole.cellCount();
    REQUIRE(countCells(PartitionSource{path, 2}) == n);
    std::vector<Partition> parts;
    for (uint64_t r = 0; r < 3; ++r)
      parts.push_back(readRange(path, c.field, n * r / 3, n * (r + 1) / 3 - n * r / 3));
    INFO(c.file << " field " << c.field);
    for (auto& p : parts) p.index = 2;
    requireSameCells(whole, parts);
  }
}

TEST_CASE("range read errors still name the file and the byte offset") {
  const MixedGrid g = mixedGrid();
  test::ScratchDir dir;
  std::string text = legacyFile(g, true, false);
  // Corrupt the node count of cell 3 in the classic CELLS data (counts are big-endian int32).
  const size_t cells = text.find("CELLS ");
  size_t at = text.find('\n', cells) + 1;
  for (int c = 0; c < 3; ++c) at += 4 * (1 + g.cells[size_t(c)].size());
  text[at] = char(0x7f);
  const std::string path = dir.write("bad.vtk", text);
  try {
    readRange(path, "temperature", 5, 3);
    FAIL("no InputError");
  } catch (const InputError& e) {
    const std::string m = e.what();
    CHECK(test::contains(m, path));
    CHECK(test::contains(m, std::to_string(at)));
    CHECK(test::contains(m, "cell 3: invalid node count"));
  }
}

namespace {

// Peak resident-memory growth (KiB) of reading `options` from `path`, measured in a child process so
// earlier allocations of the test process do not hide it. Returns -1 if the child failed.
long peakGrowthKiB(const std::string& path, const ReadOptions& options) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    rusage before{}, after{};
    getrusage(RUSAGE_SELF, &before);
    long growth = -1;
    try {
      const Partition p = readPartition(PartitionSource{path, 0}, options);
      getrusage(RUSAGE_SELF, &after);
      growth = after.ru_maxrss - before.ru_maxrss;
      if (p.cellCount() == 0) growth = -1;
    } catch (...) {
    }
    (void)!write(fds[1], &growth, sizeof growth);
    _exit(0);
  }
  close(fds[1]);
  long growth = -1;
  if (read(fds[0], &growth, sizeof growth) != sizeof growth) growth = -1;
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return growth;
}

}  // namespace

TEST_CASE("an eighth of a 2-million-cell compressed vtu is read in a fraction of the whole read's memory") {
  test::ScratchDir dir;
  AirflowParams params;
  params.cells = 2100000;  // the generator comes close to the target, not exactly to it
  params.parts = 1;
  const auto pieces = resolveDataset({writeAirflow(params, dir.path())});
  REQUIRE(pieces.size() == 1);
  const std::string path = pieces[0].path;
  const uint64_t n = countCells(PartitionSource{path, 0});
  REQUIRE(n >= 2000000);
  ReadOptions whole;
  whole.field = "pressure";
  ReadOptions eighth = whole;
  eighth.first_cell = 3 * n / 8;
  eighth.cell_count = n / 8;
  const long whole_kib = peakGrowthKiB(path, whole);
  const long eighth_kib = peakGrowthKiB(path, eighth);
  WARN("cells " << n << ": whole read peak RSS growth " << whole_kib / 1024 << " MiB, 1/8 range "
                << eighth_kib / 1024 << " MiB");
  REQUIRE(whole_kib > 0);
  REQUIRE(eighth_kib > 0);
#ifdef TESSERA_SANITIZED
  WARN("the ratio is not checked under ASan: its shadow memory and quarantine dominate the growth");
#else
  // The range's own arrays are 1/8 of the whole read's; allow for the decoding buffers and the bitmap.
  CHECK(double(eighth_kib) < 0.25 * double(whole_kib));
#endif
}
