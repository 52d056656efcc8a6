#include "display/partition_assignment.h"

#include <algorithm>
#include <numeric>

#include "common/error.h"

namespace tessera {

std::vector<std::vector<uint32_t>> balancePartitions(const std::vector<uint64_t>& cell_counts, int compute_ranks) {
  TESSERA_CHECK(compute_ranks >= 1);
  std::vector<uint32_t> order(cell_counts.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return cell_counts[a] > cell_counts[b]; });
  std::vector<uint64_t> load(static_cast<size_t>(compute_ranks), 0);
  std::vector<std::vector<uint32_t>> out(static_cast<size_t>(compute_ranks));
  for (uint32_t p : order) {
    const size_t r = size_t(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += cell_counts[p];
    out[r].push_back(p);
  }
  for (auto& v : out) std::sort(v.begin(), v.end());
  return out;
}

}  // namespace tessera
