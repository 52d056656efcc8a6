// Uniform-grid point location (see point_locator.h).
#include "compute/reference/point_locator.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/common.hpp>

#include "common/base/error.h"
#include "compute/model/cell_geometry.h"

namespace tessera {
namespace {

// About this many cells per bin on average: few candidates per query, modest memory.
constexpr double kCellsPerBin = 2.0;
constexpr int kMaxBinsPerAxis = 512;

// Nodes of one cell, copied for the geometry functions.
struct CellNodes {
  std::array<glm::dvec3, geom::kMaxNodes> x;
  int count = 0;
  CellNodes(const Partition& part, uint64_t cell) {
    const auto ids = part.cellNodes(cell);
    count = int(ids.size());
    for (int i = 0; i < count; ++i) x[i] = part.points[ids[i]];
  }
  std::span<const glm::dvec3> span() const { return {x.data(), size_t(count)}; }
};

}  // namespace

PointLocator::PointLocator(const Partition& part) : part_(part) {
  const size_t n = part.cellCount();
  TESSERA_CHECK(n < (size_t(1) << 32));
  cell_lo_.resize(n);
  cell_hi_.resize(n);
  std::vector<bool> valid(n);
  for (size_t c = 0; c < n; ++c) {
    valid[c] = geom::isValid(part.types[c], CellNodes(part, c).span());
    invalid_cells_ += !valid[c];
    Bounds b;
    for (uint32_t id : part.cellNodes(c)) b.extend(part.points[id]);
    // Pad by a little more than the inverse map's tolerance so points on a face are not rejected
    // by the box test before the cell can accept them.
    const glm::dvec3 pad = (b.hi - b.lo) * 1e-7 + glm::dvec3(1e-300);
    cell_lo_[c] = b.lo - pad;
    cell_hi_[c] = b.hi + pad;
    bounds_.extend(b);
    grid_.extend(cell_lo_[c]);
    grid_.extend(cell_hi_[c]);
  }
  if (n == 0) return;

  // Bins proportional to the extent, about kCellsPerBin cells each.
  const glm::dvec3 extent = glm::max(grid_.hi - grid_.lo, glm::dvec3(1e-300));
  const double bins = std::max(1.0, double(n) / kCellsPerBin);
  const double unit = std::cbrt(extent.x * extent.y * extent.z / bins);
  for (int a = 0; a < 3; ++a) {
    const double want = unit > 0 ? std::ceil(extent[a] / unit) : 1.0;
    dims_[a] = int(std::clamp(want, 1.0, double(kMaxBinsPerAxis)));
    bin_size_[a] = extent[a] / dims_[a];
  }

  auto binRange = [&](size_t c, glm::ivec3& lo, glm::ivec3& hi) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::clamp(int(std::floor((cell_lo_[c][a] - grid_.lo[a]) / bin_size_[a])), 0, dims_[a] - 1);
      hi[a] = std::clamp(int(std::floor((cell_hi_[c][a] - grid_.lo[a]) / bin_size_[a])), 0, dims_[a] - 1);
    }
  };
  const size_t bin_count = size_t(dims_.x) * size_t(dims_.y) * size_t(dims_.z);
  auto binIndex = [&](int i, int j, int k) {
    return (size_t(k) * size_t(dims_.y) + size_t(j)) * size_t(dims_.x) + size_t(i);
  };
  // Two passes (count, then fill) into one compressed array.
  bin_start_.assign(bin_count + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (size_t b = 0; b < bin_count; ++b) bin_start_[b + 1] += bin_start_[b];
      bin_cells_.resize(bin_start_[bin_count]);
      fill.assign(bin_start_.begin(), bin_start_.end() - 1);
    }
    for (size_t c = 0; c < n; ++c) {
      if (!valid[c]) continue;
      glm::ivec3 lo, hi;
      binRange(c, lo, hi);
      for (int k = lo.z; k <= hi.z; ++k)
        for (int j = lo.y; j <= hi.y; ++j)
          for (int i = lo.x; i <= hi.x; ++i) {
            const size_t b = binIndex(i, j, k);
            if (pass == 0)
              ++bin_start_[b + 1];
            else
              bin_cells_[fill[b]++] = uint32_t(c);
          }
    }
  }
}

bool PointLocator::inCell(uint64_t cell, const glm::dvec3& x, glm::dvec3& p) const {
  const glm::dvec3& lo = cell_lo_[cell];
  const glm::dvec3& hi = cell_hi_[cell];
  if (x.x < lo.x || x.y < lo.y || x.z < lo.z || x.x > hi.x || x.y > hi.y || x.z > hi.z) return false;
  const CellNodes nodes(part_, cell);
  return geom::toParametric(part_.types[cell], nodes.span(), x, p);
}

bool PointLocator::locate(const glm::dvec3& x, uint64_t& cell, glm::dvec3& p) const {
  if (bin_cells_.empty()) return false;
  if (x.x < grid_.lo.x || x.y < grid_.lo.y || x.z < grid_.lo.z || x.x > grid_.hi.x || x.y > grid_.hi.y ||
      x.z > grid_.hi.z)
    return false;
  int idx[3];
  for (int a = 0; a < 3; ++a)
    idx[a] = std::clamp(int(std::floor((x[a] - grid_.lo[a]) / bin_size_[a])), 0, dims_[a] - 1);
  const size_t b = (size_t(idx[2]) * size_t(dims_.y) + size_t(idx[1])) * size_t(dims_.x) + size_t(idx[0]);
  for (uint32_t i = bin_start_[b]; i < bin_start_[b + 1]; ++i) {
    if (inCell(bin_cells_[i], x, p)) {
      cell = bin_cells_[i];
      return true;
    }
  }
  return false;
}

SceneLocator::SceneLocator(std::span<const Partition> parts) : parts_(parts) {
  locators_.reserve(parts.size());
  for (const Partition& part : parts) {
    locators_.emplace_back(part);
    bounds_.extend(locators_.back().bounds());
  }
}

bool SceneLocator::locate(const glm::dvec3& x, CellHit& hit, const CellHit* hint) const {
  if (hint && locators_[hint->part].inCell(hint->cell, x, hit.p)) {
    hit.part = hint->part;
    hit.cell = hint->cell;
    return true;
  }
  for (size_t i = 0; i < locators_.size(); ++i) {
    if (locators_[i].locate(x, hit.cell, hit.p)) {
      hit.part = uint32_t(i);
      return true;
    }
  }
  return false;
}

uint64_t SceneLocator::invalidCells() const {
  uint64_t n = 0;
  for (const PointLocator& l : locators_) n += l.invalidCells();
  return n;
}

double SceneLocator::scalarAt(const CellHit& hit) const {
  const Partition& part = parts_[hit.part];
  const auto ids = part.cellNodes(hit.cell);
  std::array<double, geom::kMaxNodes> values;
  for (size_t i = 0; i < ids.size(); ++i) values[i] = part.scalars[ids[i]];
  return geom::interpolate(part.types[hit.cell], std::span<const double>(values.data(), ids.size()), hit.p);
}

}  // namespace tessera
