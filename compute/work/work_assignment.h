// The mapping table from the dataset to compute ranks (paper section 4.2 A). With many partition files,
// files are assigned to ranks; with fewer files than compute ranks (one large file, say), files are
// split into cell ranges, so that every rank gets a share and no rank holds the whole mesh. Each compute
// rank then loads only its own share. Global cell ids do not depend on the split (Partition::first_local).
#pragma once

#include <cstdint>
#include <vector>

namespace tessera {

// A share of one partition file: cells [first_cell, first_cell + cell_count).
struct WorkUnit {
  uint32_t partition = 0;
  uint64_t first_cell = 0;
  uint64_t cell_count = 0;
  friend bool operator==(const WorkUnit&, const WorkUnit&) = default;
};

// Greedy longest-processing-time assignment: partitions in decreasing cell count, each to the compute
// rank with the fewest cells so far (ties: lowest rank, then lowest partition index). Deterministic.
// Returns, per compute rank, its partition indices in increasing order.
std::vector<std::vector<uint32_t>> balancePartitions(const std::vector<uint64_t>& cell_counts,
                                                     int compute_ranks);

// The balanced table over work units: whole partitions when there are at least as many partitions as
// compute ranks; otherwise partition p is cut into ceil(compute_ranks * cells_p / total) equal cell
// ranges first. Per compute rank, its units in (partition, first cell) order.
std::vector<std::vector<WorkUnit>> assignWork(const std::vector<uint64_t>& cell_counts, int compute_ranks);

// The default table: work spread evenly. Partitions are cut into pieces of about total / (ranks x
// pieces_per_rank) consecutive cells, and the pieces, in dataset order, are dealt to the ranks in turn
// (back and forth, so that a pattern shared by the files does not fall to one rank):
// every rank gets the same number of cells (within one piece) from all over the dataset, so whatever
// the view and the transfer function light up, its particles and plan work are shared about evenly.
// (Balancing whole partitions by cell count left one rank 7 times the particles of another on the
// synthetic airflow set: where particles are depends on the view, not on cell counts.) Each piece is
// still a run of consecutive cells, so it stays compact in space and in the file.
std::vector<std::vector<WorkUnit>> spreadWork(const std::vector<uint64_t>& cell_counts, int compute_ranks,
                                              int pieces_per_rank = 4);

// An explicit table of whole partitions as work units (cell_count UINT64_MAX: to the end of the file).
std::vector<std::vector<WorkUnit>> wholePartitions(const std::vector<std::vector<uint32_t>>& map);

}  // namespace tessera
