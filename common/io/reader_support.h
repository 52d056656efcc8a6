// Pieces the VTK readers (legacy .vtk, XML .vtu) share: a read-only memory map of the input file,
// the number types, VTK cell-type conversion, and turning the requested array into the point field.
// Array values are decoded by detail/array_cursor.h.
// Internal to the readers; the rest of the code uses common/dataset.h.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "common/model/mesh.h"

namespace tessera::reader {

// The whole input file, mapped read-only: binary arrays are decoded straight from the mapping, without
// per-character stream reads or a second copy of the file.
class MappedFile {
 public:
  // InputError if it cannot be opened or is not a regular file. `prefault`: map all pages up front
  // (one bulk operation instead of a page fault per 4 KiB) when most of the file will be read.
  explicit MappedFile(const std::string& path, bool prefault = false);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const char* data() const { return data_; }
  size_t size() const { return size_; }
  const char* end() const { return data_ + size_; }
  std::string_view view() const { return {data_, size_}; }
  const std::string& path() const { return path_; }
  // Hands the pages of [begin, end) back to the kernel: a cell-range read that streams through a
  // large array calls this behind itself so its resident memory does not grow with the file.
  // Later reads of those bytes fault them in again; the contents stay the same.
  void dropPages(const char* begin, const char* end) const;

 private:
  std::string path_;
  const char* data_ = nullptr;
  size_t size_ = 0;
  void* mapping_ = nullptr;
};

// A location naming only the file.
inline FileLoc fileLoc(const std::string& path) {
  FileLoc loc;
  loc.file = path;
  return loc;
}

// 1-based line number of text[offset] (counted only when an error is reported).
int64_t lineOf(std::string_view text, size_t offset);

// Number types a VTK array can hold.
enum class ValueType : uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };
size_t valueSize(ValueType t);
bool isFloat(ValueType t);
const char* valueTypeName(ValueType t);  // XML spelling, e.g. "Float32"

// VTK cell type numbers we accept. Voxels (11) become hexahedra with their nodes reordered.
inline constexpr int64_t kVtkVoxel = 11;
std::optional<CellType> cellTypeFromVtk(int64_t vtk_type);
// "cell 17 has VTK cell type 42 (polyhedron), which is not supported; supported types: ..."
std::string unsupportedCellTypeMessage(uint64_t cell, int64_t vtk_type);
// "cell 17 (hexahedron) has 7 nodes, expected 8"
std::string nodeCountMessage(uint64_t cell, int64_t vtk_type, uint64_t nodes);
// Voxel node order (x fastest, then y, then z) to hexahedron order (counter-clockwise faces).
void voxelToHexahedron(uint32_t* nodes);
// Adds a cell type to a describe count (voxels counted as hexahedra).
void countCellType(PartitionInfo& info, CellType t);

// Collects the requested field while a reader walks the arrays of a file: point data wins over cell
// data; components are reduced to one scalar per tuple (a vector's magnitude).
class FieldSelector {
 public:
  explicit FieldSelector(const ReadOptions& options) : options_(options) {}
  const std::string& name() const { return options_.field; }
  bool allowNonfinite() const { return options_.allow_nonfinite; }
  // Whether an array met in the file is the one to load. Records every array for the message that
  // lists the fields when the requested one is missing.
  bool wants(const FieldInfo& field);
  // An array that can never become a scalar field (strings, bits, variants) is skipped; asking for it
  // by name is an InputError at loc. Not listed among the fields.
  void skipUnrenderable(const std::string& name, const std::string& type_name, const FileLoc& loc) const;
  // Throws unless the array can become a scalar (1 component or a 3-component vector).
  void checkComponents(const FieldInfo& field, const FileLoc& loc) const;
  // Hands over the values (one per tuple after reduction) of the array wants() accepted.
  void store(const FieldInfo& field, std::vector<float> values);
  // Produces part.scalars: the point values, or the cell values averaged onto the nodes. Throws the
  // "no field X; fields are ..." error when the file did not have it. No-op when no field was asked.
  void finish(Partition& part, const std::string& path);
  const std::vector<FieldInfo>& seen() const { return seen_; }

 private:
  ReadOptions options_;
  std::vector<FieldInfo> seen_;
  std::optional<std::vector<float>> point_values_, cell_values_;
};

// Reduces interleaved tuples in place to one float per tuple: the value, or the vector magnitude.
void reduceToScalars(std::vector<float>& values, int components);

// Point values as the average of the values of the cells that use each node (nodes in no cell: 0).
std::vector<float> cellToPointAverage(const Partition& part, std::span<const float> cell_values);

// "p (point data, 1 component), U (point data, 3 components), T (cell data, 1 component)" or "none".
std::string fieldListText(const std::vector<FieldInfo>& fields);

// A token as it may appear in a message: at most 40 characters, bytes outside printable ASCII as \xNN.
std::string printable(std::string_view tok);

// Lowercase copy, for case-insensitive keywords and file extensions.
std::string lowercase(std::string_view s);

}  // namespace tessera::reader
