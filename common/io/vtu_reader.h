// Reader for VTK XML UnstructuredGrid files (.vtu) and the piece list of parallel .pvtu files.
// DataArrays may be ascii, inline base64 ("binary") or in <AppendedData> (raw or base64), with
// UInt32/UInt64 block headers, either byte order, and no compressor or vtkZLibDataCompressor,
// vtkLZ4DataCompressor or vtkLZMADataCompressor blocks; child elements of a DataArray (VTK 9's
// <InformationKey>) are not data. Only the requested field is decoded; other arrays (string and bit
// arrays too) are skipped without being read.
#pragma once

#include <string>
#include <vector>

#include "common/io/dataset.h"
#include "common/model/mesh.h"

namespace tessera {

// Reads the grid and the field options.field (if not empty). InputError names the file and the line
// (XML structure, ascii values) or byte offset (binary data) of the problem.
Partition readVtu(const std::string& path, const ReadOptions& options);

// Counts, cells by type and the list of fields, without decoding points, connectivity or field values.
PartitionInfo describeVtu(const std::string& path);

// The piece files a .pvtu lists (<Piece Source="..."/>), relative paths resolved against the .pvtu's
// directory, in the listed order.
std::vector<std::string> pvtuPieces(const std::string& path);

// NumberOfCells of the file's piece (from the XML structure; no array is read).
uint64_t countVtuCells(const std::string& path);

}  // namespace tessera
