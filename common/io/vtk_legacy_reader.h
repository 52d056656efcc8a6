// Reader for VTK legacy UNSTRUCTURED_GRID files (.vtk): ASCII and big-endian BINARY, the classic cell
// layout (`CELLS n size` with inline counts, file version 4.2 and older) and the VTK 5.1 layout
// (OFFSETS + CONNECTIVITY arrays), POINT_DATA / CELL_DATA with SCALARS, VECTORS, NORMALS and FIELD
// arrays (as OpenFOAM's foamToVTK writes them), METADATA blocks. Only the requested field is decoded;
// every other array is skipped, whatever its type (numbers, bit, string, utf8_string, variant).
#pragma once

#include <string>

#include "common/io/dataset.h"
#include "common/model/mesh.h"

namespace tessera {

// Reads the grid and the field options.field (if not empty). InputError names the file and the line
// (ASCII) or byte offset (BINARY) of the problem.
Partition readVtkLegacy(const std::string& path, const ReadOptions& options);

// Counts, cells by type and the list of fields, without decoding points, connectivity or field values.
PartitionInfo describeVtkLegacy(const std::string& path);

// The cell count of the CELLS line (POINTS values are skipped, not decoded).
uint64_t countVtkLegacyCells(const std::string& path);

}  // namespace tessera
