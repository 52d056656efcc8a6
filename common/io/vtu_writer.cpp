// VTK XML .vtu / .pvtu writer. The layout follows the VTK XML format (version 1.0, as vtkXMLWriter
// writes it):
//
//   <VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"
//            [compressor="vtkZLibDataCompressor"]>
//     <UnstructuredGrid><Piece NumberOfPoints= NumberOfCells=>
//       <PointData> DataArray format="appended" offset=... </PointData>
//       <Points> ... </Points> <Cells> connectivity, offsets, types </Cells>
//     </Piece></UnstructuredGrid>
//     <AppendedData encoding="raw">
//       _<array><array>...
//     </AppendedData>
//   </VTKFile>
//
// `offset` counts bytes from the first byte after the '_'. Each array starts with a header of UInt64:
// uncompressed, [byte count]; compressed, [number of blocks, block size, size of the last block if it
// is partial (else 0), compressed size of each block], then the blocks, each one a separate zlib
// stream (what compress2() produces).
//
// Streaming: the header of a compressed array holds the compressed block sizes, known only after
// compressing, so it is written as a placeholder and patched by seeking back. Likewise the XML header
// holds the offsets: it is written first with room reserved for the largest possible offsets and
// rewritten at the end; the difference is filled with spaces before <AppendedData> (whitespace between
// elements, which XML ignores).
#include "common/io/vtu_writer.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "common/base/error.h"

namespace tessera {

static_assert(std::endian::native == std::endian::little, "the writer emits LittleEndian files natively");
static_assert(sizeof(glm::dvec3) == 3 * sizeof(double), "points are written as a flat Float64 array");

VtuMesh VtuMesh::of(const Partition& p) {
  return VtuMesh{p.points, p.types, p.offsets, p.connectivity};
}

namespace {

std::string xmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A FILE* that turns every failed call into a RuntimeError naming the path.
class OutputFile {
 public:
  explicit OutputFile(std::string path) : path_(std::move(path)) {
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_) fail("cannot create");
  }
  ~OutputFile() {
    if (file_) std::fclose(file_);
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(const void* data, size_t n) {
    if (n != 0 && std::fwrite(data, 1, n, file_) != n) fail("cannot write");
  }
  void write(const std::string& s) { write(s.data(), s.size()); }
  uint64_t tell() {
    const off_t pos = ftello(file_);
    if (pos < 0) fail("cannot tell position in");
    return uint64_t(pos);
  }
  void seek(uint64_t pos) {
    if (fseeko(file_, off_t(pos), SEEK_SET) != 0) fail("cannot seek in");
  }
  void close() {
    FILE* f = file_;
    file_ = nullptr;
    if (std::fclose(f) != 0) fail("cannot write");
  }

 private:
  [[noreturn]] void fail(const char* what) {
    const int err = errno;
    throw RuntimeError(std::string(what) + " " + path_ + ": " + (err ? std::strerror(err) : "I/O error"));
  }

  std::string path_;
  FILE* file_ = nullptr;
};

// One deflate state reused for every block (deflateReset is much cheaper than compress2's
// init/end per block and yields the same zlib streams).
class BlockCompressor {
 public:
  explicit BlockCompressor(int level) {
    std::memset(&stream_, 0, sizeof(stream_));
    if (deflateInit(&stream_, level) != Z_OK)
      throw RuntimeError("zlib: deflateInit failed for level " + std::to_string(level));
  }
  ~BlockCompressor() { deflateEnd(&stream_); }
  BlockCompressor(const BlockCompressor&) = delete;
  BlockCompressor& operator=(const BlockCompressor&) = delete;

  // Compresses `in` as one complete zlib stream into `out` (resized to the compressed size).
  void compress(std::span<const unsigned char> in, std::vector<unsigned char>& out) {
    out.resize(deflateBound(&stream_, uLong(in.size())));
    if (deflateReset(&stream_) != Z_OK) throw RuntimeError("zlib: deflateReset failed");
    stream_.next_in = const_cast<Bytef*>(in.data());
    stream_.avail_in = uInt(in.size());
    stream_.next_out = out.data();
    stream_.avail_out = uInt(out.size());
    const int rc = deflate(&stream_, Z_FINISH);
    if (rc != Z_STREAM_END) throw RuntimeError("zlib: deflate failed (" + std::to_string(rc) + ")");
    out.resize(out.size() - stream_.avail_out);
  }

 private:
  z_stream stream_;
};

// Writes arrays into the appended section, converting and compressing them block by block.
class AppendedWriter {
 public:
  AppendedWriter(OutputFile& file, uint64_t start, const VtuWriteOptions& options)
      : file_(file), start_(start), options_(options), block_(options.block_bytes) {
    if (options_.compressed) compressor_.emplace(options_.compression_level);
  }

  // Appends `count` values of type T; fill(first, n, dst) writes values [first, first + n) to dst.
  // Returns the array's offset in the appended section.
  template <typename T, typename Fill>
  uint64_t add(uint64_t count, Fill fill) {
    const uint64_t offset = file_.tell() - start_;
    const uint64_t bytes = count * sizeof(T);
    const size_t per_block = block_.size() / sizeof(T);
    if (!options_.compressed) {
      file_.write(&bytes, sizeof(bytes));
      for (uint64_t first = 0; first < count; first += per_block) {
        const size_t n = size_t(std::min<uint64_t>(per_block, count - first));
        fill(first, n, reinterpret_cast<T*>(block_.data()));
        file_.write(block_.data(), n * sizeof(T));
      }
      return offset;
    }
    const uint64_t nblocks = (bytes + block_.size() - 1) / block_.size();
    std::vector<uint64_t> header(3 + nblocks, 0);
    header[0] = nblocks;
    header[1] = block_.size();
    header[2] = bytes % block_.size();  // 0 when the last block is full (or there is none)
    const uint64_t header_pos = file_.tell();
    file_.write(header.data(), header.size() * sizeof(uint64_t));  // placeholder, patched below
    for (uint64_t b = 0, first = 0; b < nblocks; ++b, first += per_block) {
      const size_t n = size_t(std::min<uint64_t>(per_block, count - first));
      fill(first, n, reinterpret_cast<T*>(block_.data()));
      compressor_->compress({block_.data(), n * sizeof(T)}, packed_);
      file_.write(packed_.data(), packed_.size());
      header[3 + b] = packed_.size();
    }
    const uint64_t end = file_.tell();
    file_.seek(header_pos);
    file_.write(header.data(), header.size() * sizeof(uint64_t));
    file_.seek(end);
    return offset;
  }

 private:
  OutputFile& file_;
  uint64_t start_;
  VtuWriteOptions options_;
  std::vector<unsigned char> block_;
  std::vector<unsigned char> packed_;
  std::optional<BlockCompressor> compressor_;
};

// Offsets of the appended arrays in XML order: fields, points, connectivity, offsets, types.
struct ArrayOffsets {
  std::vector<uint64_t> fields;
  uint64_t points = 0, connectivity = 0, offsets = 0, types = 0;
};

std::string dataArrayTail(uint64_t offset) {
  return "format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
}

// Everything before <AppendedData>.
std::string vtuHeader(const VtuMesh& mesh, std::span<const VtuPointField> fields, const ArrayOffsets& at,
                      bool compressed) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\""
     << (compressed ? " compressor=\"vtkZLibDataCompressor\"" : "") << ">\n"
     << "  <UnstructuredGrid>\n"
     << "    <Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfCells=\"" << mesh.types.size()
     << "\">\n";
  // The first scalar and the first vector become the active ones (what ParaView colours by).
  os << "      <PointData";
  for (int want : {1, 3}) {
    for (const auto& f : fields) {
      if (f.components != want) continue;
      os << (want == 1 ? " Scalars=\"" : " Vectors=\"") << xmlEscape(f.name) << "\"";
      break;
    }
  }
  os << ">\n";
  for (size_t i = 0; i < fields.size(); ++i) {
    os << "        <DataArray type=\"Float32\" Name=\"" << xmlEscape(fields[i].name) << "\" ";
    if (fields[i].components != 1) os << "NumberOfComponents=\"" << fields[i].components << "\" ";
    os << dataArrayTail(at.fields[i]);
  }
  os << "      </PointData>\n"
     << "      <CellData>\n      </CellData>\n"
     << "      <Points>\n"
     << "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
     << dataArrayTail(at.points) << "      </Points>\n"
     << "      <Cells>\n"
     << "        <DataArray type=\"Int64\" Name=\"connectivity\" " << dataArrayTail(at.connectivity)
     << "        <DataArray type=\"Int64\" Name=\"offsets\" " << dataArrayTail(at.offsets)
     << "        <DataArray type=\"UInt8\" Name=\"types\" " << dataArrayTail(at.types) << "      </Cells>\n"
     << "    </Piece>\n"
     << "  </UnstructuredGrid>\n";
  return os.str();
}

const char kAppendedOpen[] = "  <AppendedData encoding=\"raw\">\n   _";
const char kAppendedClose[] = "\n  </AppendedData>\n</VTKFile>\n";

void checkMesh(const VtuMesh& mesh, std::span<const VtuPointField> fields, const VtuWriteOptions& options) {
  TESSERA_CHECK_EQ(mesh.offsets.size(), mesh.types.size() + 1);
  TESSERA_CHECK_EQ(mesh.offsets.front(), uint64_t(0));
  TESSERA_CHECK_EQ(mesh.offsets.back(), uint64_t(mesh.connectivity.size()));
  for (const auto& f : fields) {
    TESSERA_CHECK(f.components == 1 || f.components == 3);
    TESSERA_CHECK_EQ(f.values.size(), mesh.points.size() * size_t(f.components));
  }
  TESSERA_CHECK(options.block_bytes >= 32768 && options.block_bytes % 8 == 0);
  TESSERA_CHECK(options.compression_level >= 1 && options.compression_level <= 9);
}

}  // namespace

void writeVtu(const std::string& path, const VtuMesh& mesh, std::span<const VtuPointField> fields,
              const VtuWriteOptions& options) {
  checkMesh(mesh, fields, options);

  // Reserve room for the header with the widest possible offsets.
  ArrayOffsets widest;
  widest.fields.assign(fields.size(), std::numeric_limits<uint64_t>::max());
  widest.points = widest.connectivity = widest.offsets = widest.types = std::numeric_limits<uint64_t>::max();
  const size_t reserved = vtuHeader(mesh, fields, widest, options.compressed).size();

  OutputFile file(path);
  file.write(std::string(reserved, ' '));
  file.write(kAppendedOpen, sizeof(kAppendedOpen) - 1);
  AppendedWriter appended(file, file.tell(), options);

  ArrayOffsets at;
  for (const auto& f : fields) {
    const float* v = f.values.data();
    at.fields.push_back(appended.add<float>(f.values.size(), [v](uint64_t first, size_t n, float* dst) {
      std::memcpy(dst, v + first, n * sizeof(float));
    }));
  }
  const double* xyz = mesh.points.empty() ? nullptr : &mesh.points[0].x;
  at.points = appended.add<double>(mesh.points.size() * 3, [xyz](uint64_t first, size_t n, double* dst) {
    std::memcpy(dst, xyz + first, n * sizeof(double));
  });
  const uint32_t* conn = mesh.connectivity.data();
  at.connectivity =
      appended.add<int64_t>(mesh.connectivity.size(), [conn](uint64_t first, size_t n, int64_t* dst) {
        for (size_t i = 0; i < n; ++i) dst[i] = int64_t(conn[first + i]);
      });
  // VTK's offsets are the end of each cell's node list: Partition::offsets without its leading 0.
  const uint64_t* ends = mesh.offsets.data() + 1;
  at.offsets = appended.add<int64_t>(mesh.types.size(), [ends](uint64_t first, size_t n, int64_t* dst) {
    for (size_t i = 0; i < n; ++i) dst[i] = int64_t(ends[first + i]);
  });
  const CellType* types = mesh.types.data();
  at.types = appended.add<uint8_t>(mesh.types.size(), [types](uint64_t first, size_t n, uint8_t* dst) {
    for (size_t i = 0; i < n; ++i) dst[i] = uint8_t(types[first + i]);
  });
  file.write(kAppendedClose, sizeof(kAppendedClose) - 1);

  std::string header = vtuHeader(mesh, fields, at, options.compressed);
  TESSERA_CHECK_LE(header.size(), reserved);
  header.append(reserved - header.size(), ' ');
  file.seek(0);
  file.write(header);
  file.close();
}

void writePvtu(const std::string& path, std::span<const std::string> piece_sources,
               std::span<const VtuFieldDecl> fields) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n"
     << "  <PUnstructuredGrid GhostLevel=\"0\">\n"
     << "    <PPointData";
  for (int want : {1, 3}) {
    for (const auto& f : fields) {
      if (f.components != want) continue;
      os << (want == 1 ? " Scalars=\"" : " Vectors=\"") << xmlEscape(f.name) << "\"";
      break;
    }
  }
  os << ">\n";
  for (const auto& f : fields) {
    TESSERA_CHECK(f.components == 1 || f.components == 3);
    os << "      <PDataArray type=\"Float32\" Name=\"" << xmlEscape(f.name) << "\"";
    if (f.components != 1) os << " NumberOfComponents=\"" << f.components << "\"";
    os << "/>\n";
  }
  os << "    </PPointData>\n"
     << "    <PPoints>\n"
     << "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
     << "    </PPoints>\n";
  for (const auto& s : piece_sources) os << "    <Piece Source=\"" << xmlEscape(s) << "\"/>\n";
  os << "  </PUnstructuredGrid>\n"
     << "</VTKFile>\n";
  OutputFile file(path);
  file.write(os.str());
  file.close();
}

}  // namespace tessera
