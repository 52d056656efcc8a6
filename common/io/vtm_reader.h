// The partition files of a VTK XML multiblock file (.vtm, vtkMultiBlockDataSet), as ParaView and
// vtkXMLMultiBlockDataWriter write them for multi-block and partitioned data: every leaf is one file.
#pragma once

#include <string>
#include <vector>

namespace tessera {

// The leaves' files (<DataSet file="..."/>) in document order, nested <Block> and <Piece> elements
// flattened, relative paths resolved against the .vtm's directory. Leaves without a file (empty
// blocks) are skipped. InputError (file and line) for a file that is not a vtkMultiBlockDataSet, a
// leaf that is not a .vtu (its type named: PolyData, ImageData, ...), or no leaf at all.
std::vector<std::string> vtmLeaves(const std::string& path);

}  // namespace tessera
