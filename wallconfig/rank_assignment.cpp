// Display-rank ownership of tiles and the rank-to-role plan of a job.
#include "wallconfig/rank_assignment.h"

#include <string>

#include "wallconfig/wall_config.h"

namespace tessera::wall {

namespace {
// "[i]"; built by appending because GCC 12 warns falsely (-Wrestrict) on "[" + std::string.
std::string bracketed(size_t i) {
  std::string s(1, '[');
  s += std::to_string(i);
  s += ']';
  return s;
}
}  // namespace

const char* toString(AssignmentKind kind) {
  switch (kind) {
    case AssignmentKind::Contiguous:
      return "contiguous";
    case AssignmentKind::RoundRobin:
      return "round-robin";
    case AssignmentKind::Explicit:
      return "explicit";
  }
  return "?";
}

TileAssignment::TileAssignment(AssignmentKind kind, std::vector<std::vector<TileId>> tiles_of, int tile_count)
    : kind_(kind), tiles_of_(std::move(tiles_of)), owner_(size_t(tile_count), DisplayIndex{-1}) {
  for (size_t d = 0; d < tiles_of_.size(); ++d) {
    TESSERA_CHECK(!tiles_of_[d].empty());
    for (TileId t : tiles_of_[d]) {
      TESSERA_CHECK(t.value >= 0 && t.value < tile_count);
      TESSERA_CHECK_EQ(owner_[t.value].value, -1);
      owner_[t.value] = DisplayIndex{int(d)};
    }
  }
  for (DisplayIndex d : owner_) TESSERA_CHECK(d.value >= 0);
}

TileAssignment TileAssignment::contiguous(int tile_count, int display_count) {
  TESSERA_CHECK(display_count >= 1 && display_count <= tile_count);
  std::vector<std::vector<TileId>> lists(static_cast<size_t>(display_count));
  const int base = tile_count / display_count;
  const int extra = tile_count % display_count;  // the first `extra` ranks get base + 1
  int next = 0;
  for (int d = 0; d < display_count; ++d) {
    const int n = base + (d < extra ? 1 : 0);
    for (int i = 0; i < n; ++i) lists[d].push_back(TileId{next++});
  }
  return TileAssignment(AssignmentKind::Contiguous, std::move(lists), tile_count);
}

TileAssignment TileAssignment::roundRobin(int tile_count, int display_count) {
  TESSERA_CHECK(display_count >= 1 && display_count <= tile_count);
  std::vector<std::vector<TileId>> lists(static_cast<size_t>(display_count));
  for (int t = 0; t < tile_count; ++t) lists[t % display_count].push_back(TileId{t});
  return TileAssignment(AssignmentKind::RoundRobin, std::move(lists), tile_count);
}

TileAssignment TileAssignment::fromLists(const std::vector<std::vector<TileId>>& lists, int tile_count,
                                         const FileLoc& loc) {
  auto at = [&](const std::string& suffix) {
    FileLoc l = loc;
    l.key += suffix;
    return l;
  };
  if (lists.empty())
    throw InputError(loc, "expected at least one display rank (a list of tile ids), found none");
  // first_seen[t] = "[d][i]" of the first occurrence, to name both places of a duplicate.
  std::vector<std::string> first_seen(static_cast<size_t>(tile_count));
  std::vector<int> owner(size_t(tile_count), -1);
  for (size_t d = 0; d < lists.size(); ++d) {
    const std::string rank_pos = bracketed(d);
    if (lists[d].empty())
      throw InputError(at(rank_pos), "display rank " + std::to_string(d) +
                                         " owns no tile; every display rank needs at least one tile");
    for (size_t i = 0; i < lists[d].size(); ++i) {
      const std::string pos = rank_pos + bracketed(i);
      const int t = lists[d][i].value;
      if (t < 0 || t >= tile_count)
        throw InputError(at(pos), "expected a tile id in 0.." + std::to_string(tile_count - 1) +
                                      " (the wall has " + std::to_string(tile_count) + " tiles), found " +
                                      std::to_string(t));
      if (owner[t] >= 0)
        throw InputError(at(pos), "tile " + std::to_string(t) + " is assigned to display rank " +
                                      std::to_string(owner[t]) + " (at " + loc.key + first_seen[t] +
                                      ") and again to display rank " + std::to_string(d) +
                                      "; every tile must be owned by exactly one display rank");
      owner[t] = int(d);
      first_seen[t] = pos;
    }
  }
  std::string missing;
  int missing_count = 0;
  for (int t = 0; t < tile_count; ++t) {
    if (owner[t] >= 0) continue;
    if (missing_count++ > 0) missing += ", ";
    missing += std::to_string(t);
  }
  if (missing_count > 0)
    throw InputError(loc, std::string(missing_count == 1 ? "tile " : "tiles ") + missing +
                              (missing_count == 1 ? " is" : " are") +
                              " not assigned to any display rank; every tile must be owned by exactly one "
                              "display rank");
  std::vector<std::vector<TileId>> copy = lists;
  return TileAssignment(AssignmentKind::Explicit, std::move(copy), tile_count);
}

DisplayIndex TileAssignment::ownerOf(TileId tile) const {
  TESSERA_CHECK(tile.value >= 0 && tile.value < tileCount());
  return owner_[tile.value];
}

std::span<const TileId> TileAssignment::tilesOf(DisplayIndex display) const {
  TESSERA_CHECK(display.value >= 0 && display.value < displayCount());
  return tiles_of_[display.value];
}

RankLayout::RankLayout(int display_count, int world_size)
    : display_count_(display_count), world_size_(world_size) {
  TESSERA_CHECK(display_count >= 1);
  TESSERA_CHECK(world_size >= minimumWorldSize(display_count));
}

RankLayout RankLayout::forJob(const WallConfig& config, int world_size) {
  checkRankCount(config, world_size);
  return RankLayout(config.displayCount(), world_size);
}

Rank RankLayout::displayRank(DisplayIndex display) const {
  TESSERA_CHECK(display.value >= 0 && display.value < display_count_);
  return Rank{1 + display.value};
}

Rank RankLayout::computeRank(int compute_index) const {
  TESSERA_CHECK(compute_index >= 0 && compute_index < computeCount());
  return Rank{1 + display_count_ + compute_index};
}

RankRoles RankLayout::rolesOf(Rank rank) const {
  TESSERA_CHECK(rank.value >= 0 && rank.value < world_size_);
  RankRoles roles;
  if (rank.value == 0)
    roles.master = true;
  else if (rank.value <= display_count_)
    roles.display_index = rank.value - 1;
  else
    roles.compute_index = rank.value - 1 - display_count_;
  return roles;
}

void checkRankCount(const WallConfig& config, int world_size) {
  const int d = config.displayCount();
  if (world_size >= minimumWorldSize(d)) return;
  FileLoc loc{config.source, -1, -1, "display_ranks"};
  throw InputError(
      loc, "this wall has " + std::to_string(d) + " display rank" + (d == 1 ? "" : "s") +
               ", so a job needs at least " + std::to_string(minimumWorldSize(d)) +
               " ranks (rank 0 master, " +
               (d == 1 ? std::string("rank 1 display") : "ranks 1.." + std::to_string(d) + " display") +
               ", at least one compute rank); the job has " + std::to_string(world_size));
}

}  // namespace tessera::wall
