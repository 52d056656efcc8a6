// The in-memory data model: one partition of an unstructured grid with one scalar point field.
//
// Each partition keeps its own node array (interface nodes duplicated across partitions are normal).
// Cells get a stable global id (partition index, local index) that does not depend on how partitions
// are later assigned to ranks; the random numbers of the particle model are keyed by it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace tessera {

// VTK cell type numbers for the cells we render. Voxels (11) are converted to hexahedra on read.
enum class CellType : uint8_t {
  Tetra = 10,
  Hexahedron = 12,
  Wedge = 13,
  Pyramid = 14,
};

// Number of nodes of a cell type.
constexpr int nodeCount(CellType t) {
  switch (t) {
    case CellType::Tetra:
      return 4;
    case CellType::Hexahedron:
      return 8;
    case CellType::Wedge:
      return 6;
    case CellType::Pyramid:
      return 5;
  }
  return 0;
}
const char* cellTypeName(CellType t);

// Stable global cell id: partition index in the high 24 bits, local index in the low 40 bits.
struct GlobalCellId {
  uint64_t value = 0;
  static constexpr GlobalCellId make(uint32_t partition, uint64_t local) {
    return GlobalCellId{(uint64_t(partition) << 40) | (local & ((uint64_t(1) << 40) - 1))};
  }
  constexpr uint32_t partition() const { return uint32_t(value >> 40); }
  constexpr uint64_t local() const { return value & ((uint64_t(1) << 40) - 1); }
  friend constexpr bool operator==(GlobalCellId, GlobalCellId) = default;
};

struct Bounds {
  glm::dvec3 lo{1e300, 1e300, 1e300};
  glm::dvec3 hi{-1e300, -1e300, -1e300};
  void extend(const glm::dvec3& p);
  void extend(const Bounds& b);
  bool empty() const { return lo.x > hi.x; }
  glm::dvec3 center() const { return (lo + hi) * 0.5; }
  double diagonal() const;
};

// One partition (one piece file, or one cell range of a large file).
struct Partition {
  std::string source;        // file it came from, for messages
  uint32_t index = 0;        // partition index in the dataset: first half of the global cell id
  uint64_t first_local = 0;  // local index of cells[0] (non-zero when a file is split by cell range)

  std::vector<glm::dvec3> points;
  std::vector<float> scalars;          // the requested point field (magnitude for vectors), per point
  std::vector<CellType> types;         // per cell
  std::vector<uint64_t> offsets{0};    // per cell + 1: node list of cell c is [offsets[c], offsets[c+1])
  std::vector<uint32_t> connectivity;  // node indices into points

  size_t cellCount() const { return types.size(); }
  std::span<const uint32_t> cellNodes(size_t c) const {
    return {connectivity.data() + offsets[c], connectivity.data() + offsets[c + 1]};
  }
  GlobalCellId cellId(size_t c) const { return GlobalCellId::make(index, first_local + c); }
  void addCell(CellType t, std::span<const uint32_t> nodes);
  Bounds bounds() const;
  // Bytes held by the arrays (for memory reports).
  size_t memoryBytes() const;
};

// Cells [first, first + count) of `p` (clamped to its cells) with only the nodes they use, renumbered in
// increasing original order, and first_local advanced so that global cell ids are unchanged.
Partition extractCells(const Partition& p, uint64_t first, uint64_t count);

}  // namespace tessera
