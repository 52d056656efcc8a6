#include "common/model/mesh.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace tessera {

const char* cellTypeName(CellType t) {
  switch (t) {
    case CellType::Tetra:
      return "tetrahedron";
    case CellType::Hexahedron:
      return "hexahedron";
    case CellType::Wedge:
      return "wedge";
    case CellType::Pyramid:
      return "pyramid";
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

Partition extractCells(const Partition& p, uint64_t first, uint64_t count) {
  Partition out;
  out.source = p.source;
  out.index = p.index;
  const uint64_t begin = std::min<uint64_t>(first, p.cellCount());
  const uint64_t end = begin + std::min<uint64_t>(count, p.cellCount() - begin);
  out.first_local = p.first_local + begin;
  std::vector<uint32_t> remap(p.points.size(), UINT32_MAX);
  for (uint64_t c = begin; c < end; ++c)
    for (uint32_t n : p.cellNodes(c)) remap[n] = 0;
  uint32_t next = 0;
  for (size_t n = 0; n < remap.size(); ++n)
    if (remap[n] == 0) {
      remap[n] = next++;
      out.points.push_back(p.points[n]);
      if (!p.scalars.empty()) out.scalars.push_back(p.scalars[n]);
    }
  std::vector<uint32_t> nodes;
  for (uint64_t c = begin; c < end; ++c) {
    nodes.clear();
    for (uint32_t n : p.cellNodes(c)) nodes.push_back(remap[n]);
    out.addCell(p.types[c], nodes);
  }
  return out;
}

}  // namespace tessera
