// Point location in unstructured grids: which cell contains a point, and where in its parametric
// domain. A uniform grid of cell bounding boxes per partition narrows the candidates; the inverse
// map of cell_geometry.h decides.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"

namespace tessera {

struct CellHit {
  uint32_t part = 0;  // position of the partition in the span given to SceneLocator
  uint64_t cell = 0;  // local cell index in that partition
  glm::dvec3 p{0};    // parametric coordinates of the point in the cell
};

// The index of one partition. Keeps a reference to the partition: it must outlive the locator.
// Invalid cells (inverted, degenerate, tangled: geom::isValid, the particle model's test) are left
// out, so that the reference and PBVR draw the same cells; they are counted.
class PointLocator {
 public:
  explicit PointLocator(const Partition& part);

  // Finds a cell containing x (the first one found where cells share a face). False if none does:
  // outside the partition, in a hole, or only in cells whose inverse map fails (degenerate cells).
  bool locate(const glm::dvec3& x, uint64_t& cell, glm::dvec3& p) const;
  // Tests one cell: bounding box first, then the inverse map.
  bool inCell(uint64_t cell, const glm::dvec3& x, glm::dvec3& p) const;
  // Union of the cells' bounding boxes (exact, not padded).
  const Bounds& bounds() const { return bounds_; }
  const Partition& partition() const { return part_; }
  // Cells left out because they are not valid.
  uint64_t invalidCells() const { return invalid_cells_; }

 private:
  const Partition& part_;
  Bounds bounds_;                              // union of the cells' bounding boxes
  Bounds grid_;                                // the same, padded like the cell boxes
  std::vector<glm::dvec3> cell_lo_, cell_hi_;  // per cell, slightly padded
  glm::ivec3 dims_{1, 1, 1};                   // grid bins per axis
  glm::dvec3 bin_size_{1, 1, 1};
  std::vector<uint32_t>
      bin_start_;  // per bin + 1: cells of bin b are bin_cells_[bin_start_[b] .. bin_start_[b+1])
  std::vector<uint32_t> bin_cells_;
  uint64_t invalid_cells_ = 0;
};

// Location over several partitions, with a one-cell cache for the coherent queries of a ray.
class SceneLocator {
 public:
  explicit SceneLocator(std::span<const Partition> parts);

  // As PointLocator::locate over all partitions; `hint` (the previous hit, if valid) is tried first.
  bool locate(const glm::dvec3& x, CellHit& hit, const CellHit* hint = nullptr) const;
  // The scalar field at a located point (shape-function interpolation of the node values).
  double scalarAt(const CellHit& hit) const;
  const Bounds& bounds() const { return bounds_; }
  const PointLocator& partLocator(size_t i) const { return locators_[i]; }
  uint64_t invalidCells() const;

 private:
  std::span<const Partition> parts_;
  std::vector<PointLocator> locators_;
  Bounds bounds_;
};

}  // namespace tessera
