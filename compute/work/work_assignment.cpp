#include "compute/work/work_assignment.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/base/error.h"

namespace tessera {

namespace {

// LPT over weighted items; returns per rank the item indices in increasing order.
std::vector<std::vector<size_t>> balance(const std::vector<uint64_t>& weights, int ranks) {
  TESSERA_CHECK(ranks >= 1);
  std::vector<size_t> order(weights.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return weights[a] > weights[b]; });
  std::vector<uint64_t> load(static_cast<size_t>(ranks), 0);
  std::vector<std::vector<size_t>> out(static_cast<size_t>(ranks));
  for (size_t item : order) {
    const size_t r = size_t(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += weights[item];
    out[r].push_back(item);
  }
  for (auto& v : out) std::sort(v.begin(), v.end());
  return out;
}

}  // namespace

std::vector<std::vector<uint32_t>> balancePartitions(const std::vector<uint64_t>& cell_counts,
                                                     int compute_ranks) {
  std::vector<std::vector<uint32_t>> out;
  for (const auto& items : balance(cell_counts, compute_ranks)) {
    out.emplace_back();
    for (size_t i : items) out.back().push_back(uint32_t(i));
  }
  return out;
}

std::vector<std::vector<WorkUnit>> assignWork(const std::vector<uint64_t>& cell_counts, int compute_ranks) {
  std::vector<WorkUnit> units;
  const uint64_t total = std::accumulate(cell_counts.begin(), cell_counts.end(), uint64_t(0));
  const bool split = cell_counts.size() < size_t(compute_ranks) && total > 0;
  for (uint32_t p = 0; p < cell_counts.size(); ++p) {
    const uint64_t n = cell_counts[p];
    uint64_t pieces = 1;
    if (split && n > 0) {
      // ceil(ranks * n / total), computed without overflow for any realistic count.
      const long double share = (long double)compute_ranks * (long double)n / (long double)total;
      pieces = std::max<uint64_t>(1, std::min<uint64_t>(n, uint64_t(std::ceil(share))));
    }
    for (uint64_t k = 0; k < pieces; ++k) {
      const uint64_t first = n * k / pieces, last = n * (k + 1) / pieces;
      units.push_back({p, first, last - first});
    }
  }
  std::vector<uint64_t> weights;
  for (const WorkUnit& u : units) weights.push_back(u.cell_count);
  std::vector<std::vector<WorkUnit>> out;
  for (const auto& items : balance(weights, compute_ranks)) {
    out.emplace_back();
    for (size_t i : items) out.back().push_back(units[i]);
  }
  return out;
}

std::vector<std::vector<WorkUnit>> spreadWork(const std::vector<uint64_t>& cell_counts, int compute_ranks,
                                              int pieces_per_rank) {
  TESSERA_CHECK(compute_ranks >= 1 && pieces_per_rank >= 1);
  const uint64_t total = std::accumulate(cell_counts.begin(), cell_counts.end(), uint64_t(0));
  const uint64_t piece = std::max<uint64_t>(1, total / (uint64_t(compute_ranks) * uint64_t(pieces_per_rank)));
  std::vector<std::vector<WorkUnit>> out(static_cast<size_t>(compute_ranks));
  const uint64_t ranks = out.size();
  uint64_t dealt = 0;
  for (uint32_t p = 0; p < cell_counts.size(); ++p) {
    const uint64_t n = cell_counts[p];
    const uint64_t pieces = std::max<uint64_t>(1, (n + piece / 2) / piece);
    for (uint64_t k = 0; k < pieces && n > 0; ++k, ++dealt) {
      const uint64_t first = n * k / pieces, last = n * (k + 1) / pieces;
      // Dealt back and forth (0, 1, .., R-1, R-1, .., 0, 0, ..): every round of R pieces gives each
      // rank one, and where the files share a pattern (each file's first half lit, say), dealing always
      // in the same direction would give one rank every file's first half. (10^6-cell airflow, 4 files,
      // 2 ranks: 2.34 M and 0.32 M particles dealt in one direction, 2.20 M and 0.46 M back and forth,
      // the ranks' generation times then within 1.2-1.6x instead of 1.4-2.3x: docs/BENCHMARKS.md.)
      const uint64_t round = dealt / ranks, seat = dealt % ranks;
      out[round % 2 == 0 ? seat : ranks - 1 - seat].push_back({p, first, last - first});
    }
  }
  return out;
}

std::vector<std::vector<WorkUnit>> wholePartitions(const std::vector<std::vector<uint32_t>>& map) {
  std::vector<std::vector<WorkUnit>> out;
  for (const auto& list : map) {
    out.emplace_back();
    for (uint32_t p : list) out.back().push_back({p, 0, UINT64_MAX});
  }
  return out;
}

}  // namespace tessera
