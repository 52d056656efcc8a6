#include "common/mesh.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace tessera {

const char* cellTypeName(CellType t) {
  switch (t) {
    case CellType::Tetra: return "tetrahedron";
    case CellType::Hexahedron: return "hexahedron";
    case CellType::Wedge: return "wedge";
    case CellType::Pyramid: return "pyramid";
  }
  return "unknown";
}

void Bounds::extend(const glm::dvec3& p) {
  lo = glm::min(lo, p);
  hi = glm::max(hi, p);
}

void Bounds::extend(const Bounds& b) {
  if (b.empty()) return;
  extend(b.lo);
  extend(b.hi);
}

double Bounds::diagonal() const {
  if (empty()) return 0.0;
  const glm::dvec3 d = hi - lo;
  return std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
}

void Partition::addCell(CellType t, std::span<const uint32_t> nodes) {
  types.push_back(t);
  connectivity.insert(connectivity.end(), nodes.begin(), nodes.end());
  offsets.push_back(connectivity.size());
}

Bounds Partition::bounds() const {
  Bounds b;
  for (const auto& p : points) b.extend(p);
  return b;
}

size_t Partition::memoryBytes() const {
  return points.capacity() * sizeof(glm::dvec3) + scalars.capacity() * sizeof(float) +
         types.capacity() * sizeof(CellType) + offsets.capacity() * sizeof(uint64_t) +
         connectivity.capacity() * sizeof(uint32_t);
}

}  // namespace tessera
