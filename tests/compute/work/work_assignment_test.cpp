#include "compute/work/work_assignment.h"

#include "support/catch.h"

#include <map>
#include <set>

using namespace tessera;

namespace {
// Every cell of every partition appears in exactly one unit, across all ranks.
void checkCoversExactly(const std::vector<std::vector<WorkUnit>>& table, const std::vector<uint64_t>& cells) {
  std::map<uint32_t, std::vector<std::pair<uint64_t, uint64_t>>> ranges;
  for (const auto& rank : table)
    for (const WorkUnit& u : rank) ranges[u.partition].push_back({u.first_cell, u.cell_count});
  for (uint32_t p = 0; p < cells.size(); ++p) {
    auto& r = ranges[p];
    std::sort(r.begin(), r.end());
    uint64_t next = 0;
    for (auto [first, count] : r) {
      CHECK(first == next);
      next = first + count;
    }
    CHECK(next == cells[p]);
  }
}
}  // namespace

TEST_CASE("whole partitions are balanced by cell count when there are enough of them") {
  const std::vector<uint64_t> cells = {100, 90, 80, 70, 60, 50};
  const auto table = assignWork(cells, 3);
  REQUIRE(table.size() == 3);
  for (const auto& rank : table) {
    uint64_t load = 0;
    for (const WorkUnit& u : rank) {
      CHECK(u.first_cell == 0);
      CHECK(u.cell_count == cells[u.partition]);
      load += u.cell_count;
    }
    CHECK(load == 150);  // LPT finds the perfect split here: 100+50, 90+60, 80+70
  }
  checkCoversExactly(table, cells);
  CHECK(balancePartitions(cells, 3) == std::vector<std::vector<uint32_t>>{{0, 5}, {1, 4}, {2, 3}});
}

TEST_CASE("one large file is split by cell range over all compute ranks") {
  for (int ranks : {2, 3, 5, 16}) {
    INFO(ranks << " ranks");
    const std::vector<uint64_t> cells = {1000003};
    const auto table = assignWork(cells, ranks);
    checkCoversExactly(table, cells);
    for (const auto& rank : table) {
      REQUIRE(rank.size() == 1);
      // Shares differ by at most one cell.
      CHECK(rank[0].cell_count >= 1000003 / uint64_t(ranks));
      CHECK(rank[0].cell_count <= 1000003 / uint64_t(ranks) + 1);
    }
  }
  // Fewer partitions than ranks, unequal sizes: every rank gets work, every cell once.
  const std::vector<uint64_t> cells = {500, 100, 3};
  const auto table = assignWork(cells, 6);
  checkCoversExactly(table, cells);
  for (const auto& rank : table) CHECK(!rank.empty());
  // Deterministic.
  CHECK(assignWork(cells, 6) == table);
}

TEST_CASE("spread work gives every rank the same cells, within a piece, from all over the dataset") {
  const std::vector<uint64_t> cells = {400000, 90000, 80000, 700000, 6000, 1};
  uint64_t total = 0;
  for (uint64_t c : cells) total += c;
  for (int ranks : {1, 2, 3, 7}) {
    INFO(ranks << " ranks");
    const auto table = spreadWork(cells, ranks, 16);
    REQUIRE(int(table.size()) == ranks);
    checkCoversExactly(table, cells);
    const uint64_t piece = total / (uint64_t(ranks) * 16);
    uint64_t lo = UINT64_MAX, hi = 0;
    for (const auto& rank : table) {
      uint64_t load = 0;
      std::set<uint32_t> partitions;
      for (const WorkUnit& u : rank) load += u.cell_count, partitions.insert(u.partition);
      lo = std::min(lo, load), hi = std::max(hi, load);
      // The two big partitions are spread over every rank.
      if (ranks > 1) CHECK(partitions.count(0) + partitions.count(3) == 2);
    }
    // Pieces are within a factor of ~1.5 of the nominal size, dealt in turn: loads differ by about one.
    CHECK(hi - lo <= 2 * piece + 1);
  }
  CHECK(spreadWork(cells, 3) == spreadWork(cells, 3));  // deterministic
}

TEST_CASE("the spread deals back and forth: a pattern every file shares is shared by the ranks") {
  // Four files of two pieces each, two ranks: dealt in one direction, rank 0 would get every file's
  // first half (where, in a synthetic flow, all the particles may be).
  const std::vector<uint64_t> cells = {1000, 1000, 1000, 1000};
  const auto table = spreadWork(cells, 2, 4);
  checkCoversExactly(table, cells);
  for (const auto& rank : table) {
    REQUIRE(rank.size() == 4);
    int first_halves = 0;
    for (const WorkUnit& u : rank) first_halves += u.first_cell == 0;
    CHECK(first_halves == 2);
  }
  // Three ranks, nine pieces: each round of three gives each rank one piece.
  const auto three = spreadWork({900, 900, 900}, 3, 3);
  for (const auto& rank : three) CHECK(rank.size() == 3);
}
