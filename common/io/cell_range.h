// Reading a cell range [first, first + count) of one file, format-independently: the readers find
// where the arrays are and open cursors on them; this keeps only the range's cells, the nodes they use
// (renumbered compactly in increasing file order) and those nodes' field values. A cell-data field is
// averaged onto the nodes over all cells of the file, so the values equal those of a whole read.
// Memory is the range's arrays plus one bit per node of the file. Internal to the readers.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "common/io/detail/array_cursor.h"
#include "common/io/reader_support.h"

namespace tessera::reader {

// The cells of a file in order, as node lists.
class CellStream {
 public:
  virtual ~CellStream() = default;
  // Moves forward to cell c (c >= the next cell).
  virtual void skipTo(uint64_t c) = 0;
  // The nodes of the next cell, checked against the point count.
  virtual void next(std::vector<uint32_t>& nodes) = 0;
  // Throws an InputError located at what was read last.
  [[noreturn]] virtual void fail(const std::string& message) const = 0;
};

// Offsets and connectivity arrays. `offsets_start_with_zero`: legacy VTK 5.1 offsets (n + 1 values
// from 0); else XML offsets (n values, the end of each cell's list).
std::unique_ptr<CellStream> offsetCellStream(ArrayCursor offsets, bool offsets_start_with_zero,
                                             ArrayCursor connectivity, uint64_t points);
// Legacy `CELLS n size`: each cell as its node count followed by its nodes.
std::unique_ptr<CellStream> classicCellStream(ArrayCursor cells, uint64_t ncells, uint64_t points);

struct RangeField {
  FieldInfo info;
  std::function<ArrayCursor()> open;  // values: tuples * info.components
};

struct RangeSources {
  std::string path;
  uint64_t cells = 0, points = 0;
  std::function<std::unique_ptr<CellStream>()> open_cells;
  std::function<ArrayCursor()> open_types;            // cells values
  std::function<ArrayCursor()> open_points;           // 3 * points values
  std::optional<RangeField> point_field, cell_field;  // the first of each kind wants() accepted
};

// Fills part.types, offsets, connectivity, points and (if a field was asked) scalars for cells
// [first, first + count) clamped to the file. part.first_local is set by the caller.
void readCellRange(const RangeSources& sources, uint64_t first, uint64_t count, FieldSelector& fields,
                   Partition& part);

}  // namespace tessera::reader
