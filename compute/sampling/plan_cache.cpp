#include "compute/sampling/plan_cache.h"

#include <algorithm>

namespace tessera {

void CellCache::clear() {
  cells_ = 0;
  sizes_.clear();
  bounds_.clear();
  knots_.clear();
  values_.clear();
  slots_.clear();
}

void CellCache::prepare(std::span<const Partition> parts, const OpticalDepthTable& tau) {
  bool same = sizes_.size() == parts.size() &&
              std::equal(knots_.begin(), knots_.end(), tau.knots().begin(), tau.knots().end()) &&
              std::equal(values_.begin(), values_.end(), tau.values().begin(), tau.values().end());
  for (size_t p = 0; same && p < parts.size(); ++p) same = sizes_[p] == parts[p].cellCount();
  if (same) return;
  clear();
  knots_.assign(tau.knots().begin(), tau.knots().end());
  values_.assign(tau.values().begin(), tau.values().end());
  size_t left = budget_ / sizeof(CellSummary);
  for (const Partition& part : parts) {
    sizes_.push_back(part.cellCount());
    bounds_.push_back(part.bounds());
    const size_t n = std::min(left, part.cellCount());
    slots_.emplace_back(n);
    left -= n;
    cells_ += n;
  }
}

void FramePlan::reset(std::span<const Partition> parts, uint32_t first_repetition, uint32_t repetitions) {
  first_repetition_ = first_repetition;
  repetitions_ = repetitions;
  cells_.resize(parts.size());
  for (size_t p = 0; p < parts.size(); ++p) cells_[p].assign(parts[p].cellCount(), Packed{0, 0, 0, 0, 0});
  planned_ = false;
}

size_t FramePlan::bytes() const {
  size_t n = 0;
  for (const auto& c : cells_) n += c.size() * sizeof(Packed);
  return n;
}

}  // namespace tessera
