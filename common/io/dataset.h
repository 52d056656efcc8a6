// Finding and reading the partitions of a dataset: single files, .pvtu files and their pieces, .vtm
// multiblock files and their leaves, directories of partition files, or several files. Formats: VTK
// legacy UNSTRUCTURED_GRID (4.2 and 5.1, ASCII and BINARY), VTK XML .vtu (ascii, inline base64,
// appended raw or base64; no compressor, zlib, LZ4 or LZMA), .pvtu, .vtm. docs/FORMATS.md has the
// details, and what is refused with which message.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/model/mesh.h"

namespace tessera {

// One partition file. `index` is the partition index of the global cell ids (its position in the
// dataset's ordered list of pieces), independent of which rank later reads it.
struct PartitionSource {
  std::string path;
  uint32_t index = 0;
};

// Expands --data arguments into the ordered list of partition files. A .pvtu contributes its pieces,
// a .vtm its leaves (in document order, nested blocks flattened). A directory contributes its
// .vtk/.vtu files in natural order (processor2 before processor10), unless it holds one .pvtu or
// .vtm, which then wins.
// Throws InputError for missing paths, empty directories and unknown extensions.
std::vector<PartitionSource> resolveDataset(const std::vector<std::string>& args);

struct ReadOptions {
  // The point field to load. A vector field is loaded as its magnitude. A field that exists only as
  // cell data is converted to point data (average of the cells around each node). Empty: geometry only.
  std::string field;
  // Reject NaN/Inf field values with an InputError (default), or keep them (the particle model then
  // skips and counts the cells touching them).
  bool allow_nonfinite = false;
  // The cells to read: [first_cell, first_cell + cell_count) clamped to the file's cell count (all by
  // default). A range read returns those cells with Partition::first_local = first_cell, only the
  // nodes they use (renumbered compactly in increasing file order) and those nodes' field values,
  // which equal the whole read's (a cell field is averaged over all cells of the file). Binary
  // arrays are streamed, so memory grows with the range, not the file. A range past the end gives an
  // empty partition.
  uint64_t first_cell = 0;
  uint64_t cell_count = UINT64_MAX;
  bool wholeFile() const { return first_cell == 0 && cell_count == UINT64_MAX; }
};

// Reads one partition with only the requested field in memory. Errors are InputErrors naming the file
// and the line (ASCII) or byte offset (binary).
Partition readPartition(const PartitionSource& source, const ReadOptions& options);

struct FieldInfo {
  std::string name;
  int components = 1;
  bool point_data = true;  // false: cell data
};

struct PartitionInfo {
  std::string path;
  uint64_t points = 0;
  uint64_t cells = 0;
  std::map<CellType, uint64_t> cells_by_type;
  std::vector<FieldInfo> fields;
};

// Describes a partition file (reads its headers and connectivity, not the field values).
PartitionInfo describePartition(const PartitionSource& source);

// The number of cells of a partition file, from its header (legacy: the CELLS line; .vtu: the
// NumberOfCells attribute), for splitting a file into cell ranges. Reads no arrays (an ASCII legacy
// file's POINTS text is scanned to find the CELLS line).
uint64_t countCells(const PartitionSource& source);

}  // namespace tessera
