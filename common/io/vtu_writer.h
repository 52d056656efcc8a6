// Writing unstructured grids as VTK XML: .vtu pieces with binary appended raw data (64-bit headers,
// optionally zlib-compressed in blocks as vtkZLibDataCompressor does) and the .pvtu index over them.
//
// The writer streams: every array is converted to its file type and compressed block by block, so the
// memory it needs beyond the caller's arrays is a few blocks, whatever the mesh size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"

namespace tessera {

// Views of the mesh to write: a Partition's arrays, or the caller's own arrays of the same layout.
struct VtuMesh {
  std::span<const glm::dvec3> points;
  std::span<const CellType> types;
  std::span<const uint64_t> offsets;  // types.size() + 1 entries, offsets[0] == 0 (as in Partition)
  std::span<const uint32_t> connectivity;

  static VtuMesh of(const Partition& p);
};

// A named Float32 point field: `components` is 1 (scalar) or 3 (vector); values holds
// points.size() * components numbers, point by point.
struct VtuPointField {
  std::string name;
  int components = 1;
  std::span<const float> values;
};

struct VtuWriteOptions {
  bool compressed = true;     // compressor="vtkZLibDataCompressor"; false writes the raw bytes
  int compression_level = 6;  // zlib level: 1 (fastest) .. 9 (smallest)
  // Uncompressed bytes per compressed block (VTK's default is 32768). At least 32768 and a multiple
  // of 8, so that no value of any array straddles two blocks.
  size_t block_bytes = 32768;
};

// Writes one .vtu file: Float64 points, Int64 connectivity and offsets, UInt8 types, the fields as
// Float32 point data, all in <AppendedData encoding="raw">, header_type="UInt64", little endian.
// Throws RuntimeError naming the path when the file cannot be written.
void writeVtu(const std::string& path, const VtuMesh& mesh, std::span<const VtuPointField> fields,
              const VtuWriteOptions& options = {});

// The name, components and file type of a point field in a .pvtu (PPointData).
struct VtuFieldDecl {
  std::string name;
  int components = 1;
};

// Writes a .pvtu index: PPointData with the field declarations, PPoints (Float64), and one Piece per
// source. The sources are written as given; they should be relative to the .pvtu's directory.
// Throws RuntimeError naming the path when the file cannot be written.
void writePvtu(const std::string& path, std::span<const std::string> piece_sources,
               std::span<const VtuFieldDecl> fields);

}  // namespace tessera
