// The mapping table from partition files to compute ranks (paper section 4.2 A): balanced by cell
// count, or given explicitly. Each compute rank then loads only its own partitions.
#pragma once

#include <cstdint>
#include <vector>

namespace tessera {

// Greedy longest-processing-time assignment: partitions in decreasing cell count, each to the compute
// rank with the fewest cells so far (ties: lowest rank, then lowest partition index). Deterministic.
// Returns, per compute rank, its partition indices in increasing order.
std::vector<std::vector<uint32_t>> balancePartitions(const std::vector<uint64_t>& cell_counts, int compute_ranks);

}  // namespace tessera
