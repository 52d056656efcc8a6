// Helpers for the reader tests: a scratch directory, files written from strings, a small grid with one
// cell of every supported type, and the byte-level encodings VTK writers use (big/little endian,
// base64, zlib blocks with their header). Written independently of the readers so they can check them.
#pragma once

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tessera::test {

// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "tessera-readers-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::string& path() const { return path_; }
  // Writes `content` to path()/name (creating sub-directories) and returns the full path.
  std::string write(const std::string& name, std::string_view content) const {
    const auto p = std::filesystem::path(path_) / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out.write(content.data(), std::streamsize(content.size()));
    return p.string();
  }

 private:
  std::string path_;
};

// Appends v's bytes in the given byte order.
template <typename T>
void appendBytes(std::string& out, T v, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  const bool host_big = std::endian::native == std::endian::big;
  if (big_endian != host_big)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

inline std::string base64(std::string_view in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v =
        uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8;
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// A vtkZLibDataCompressor stream: header [nblocks][block size][last block size][compressed sizes]
// followed by the zlib blocks. Returned separately so tests can encode them as VTK does.
struct ZlibStream {
  std::string header, blocks;
};
inline ZlibStream zlibBlocks(std::string_view data, size_t block_size, bool header64, bool big_endian) {
  ZlibStream z;
  std::vector<uint64_t> sizes;
  for (size_t off = 0; off < data.size(); off += block_size) {
    const size_t n = std::min(block_size, data.size() - off);
    uLongf len = compressBound(uLong(n));
    std::string buf(len, '\0');
    if (compress(reinterpret_cast<Bytef*>(buf.data()), &len,
                 reinterpret_cast<const Bytef*>(data.data() + off), uLong(n)) != Z_OK)
      throw std::runtime_error("compress failed");
    buf.resize(len);
    z.blocks += buf;
    sizes.push_back(len);
  }
  const uint64_t last = data.size() % block_size;
  auto word = [&](uint64_t v) {
    if (header64)
      appendBytes<uint64_t>(z.header, v, big_endian);
    else
      appendBytes<uint32_t>(z.header, uint32_t(v), big_endian);
  };
  word(sizes.size());
  word(block_size);
  word(last);
  for (uint64_t s : sizes) word(s);
  return z;
}

// One cell of every supported type (and a voxel) over 12 points, with a point and a cell field.
struct SampleGrid {
  std::vector<std::array<double, 3>> points;
  std::vector<int> types;                          // VTK numbers
  std::vector<std::vector<int>> cells;             // VTK node order
  std::vector<float> point_scalar;                 // "temperature"
  std::vector<std::array<float, 3>> point_vector;  // "velocity"
  std::vector<float> cell_scalar;                  // "pressure"
};

inline SampleGrid sampleGrid() {
  SampleGrid g;
  for (int i = 0; i < 12; ++i) {
    // 0.1-steps are not exactly representable, so float/double handling shows up in comparisons.
    g.points.push_back({0.1 * i, 0.3 * (i % 3), 0.7 * (i / 4) - 1.0});
    g.point_scalar.push_back(1.5f * float(i) - 2.0f);
    g.point_vector.push_back({float(i), 2.0f, -2.0f * float(i % 2)});
  }
  g.types = {10, 11, 12, 13, 14};
  g.cells = {{0, 1, 2, 3},
             {0, 1, 2, 3, 4, 5, 6, 7},
             {4, 5, 6, 7, 8, 9, 10, 11},
             {0, 1, 2, 3, 4, 5},
             {7, 8, 9, 10, 11}};
  g.cell_scalar = {10.0f, 20.0f, 30.0f, 40.0f, 50.0f};
  return g;
}

// The sample grid's connectivity as the readers must return it: voxel 0..7 in hexahedron order.
inline std::vector<uint32_t> sampleConnectivity() {
  return {0, 1, 2, 3, 0, 1, 3, 2, 4, 5, 7, 6, 4, 5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11};
}

// 1-based line of the first occurrence of `needle` in `text` (where a test expects an error).
inline int64_t lineOfText(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  if (at == std::string::npos) throw std::runtime_error("test bug: '" + needle + "' not in the file");
  return 1 + std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n');
}

// The little-endian UInt32 at text[at] (a VTK XML block header word), and overwriting it.
inline uint32_t le32(const std::string& text, size_t at) {
  uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = v << 8 | uint8_t(text.at(at + size_t(k)));
  return v;
}
inline void putLe32(std::string& text, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) text.at(at + size_t(k)) = char((v >> (8 * k)) & 0xFF);
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace tessera::test
