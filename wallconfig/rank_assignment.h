// Display ranks <-> tiles, and MPI ranks <-> roles.
//
// A wall configuration names D display ranks and which tiles each owns (TileAssignment). A job of W
// ranks (MPI processes, or the threads of one process) then plays the roles in a fixed order
// (RankLayout): rank 0 is the master, ranks 1..D are the display ranks in order, ranks D+1..W-1 compute.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "common/base/error.h"
#include "wallconfig/types.h"

namespace tessera::wall {

struct WallConfig;

enum class AssignmentKind {
  Contiguous,  // display rank d owns a block of consecutive tile ids
  RoundRobin,  // tile t belongs to display rank t mod D
  Explicit,    // the configuration lists the tiles of every display rank
};
const char* toString(AssignmentKind kind);  // "contiguous", "round-robin", "explicit"

// Which display rank owns which tiles: every tile exactly once, every display rank at least one tile.
class TileAssignment {
 public:
  // Blocks of consecutive ids; the first (tile_count mod D) display ranks get one tile more, so block
  // sizes differ by at most one. Requires 1 <= display_count <= tile_count (checked).
  static TileAssignment contiguous(int tile_count, int display_count);
  // Tile t to display rank t mod D. Requires 1 <= display_count <= tile_count (checked).
  static TileAssignment roundRobin(int tile_count, int display_count);
  // lists[d] holds the tiles of display rank d, in the order the display rank keeps them. Throws
  // InputError when a list is empty, an id is out of range, or a tile is owned twice or never; the
  // error's key is loc.key with the list position appended ("display_ranks.assignment[1][0]").
  static TileAssignment fromLists(const std::vector<std::vector<TileId>>& lists, int tile_count,
                                  const FileLoc& loc);

  AssignmentKind kind() const { return kind_; }
  int displayCount() const { return int(tiles_of_.size()); }
  int tileCount() const { return int(owner_.size()); }
  DisplayIndex ownerOf(TileId tile) const;
  std::span<const TileId> tilesOf(DisplayIndex display) const;

 private:
  TileAssignment(AssignmentKind kind, std::vector<std::vector<TileId>> tiles_of, int tile_count);

  AssignmentKind kind_ = AssignmentKind::Contiguous;
  std::vector<std::vector<TileId>> tiles_of_;  // per display rank
  std::vector<DisplayIndex> owner_;            // per tile
};

// What one rank does in the job: exactly one of the three roles.
struct RankRoles {
  bool master = false;
  int display_index = -1;  // 0..D-1 for a display rank, else -1
  int compute_index = -1;  // 0..computeCount()-1 for a compute rank, else -1

  bool display() const { return display_index >= 0; }
  bool compute() const { return compute_index >= 0; }
};

// The fixed mapping from ranks to roles for a job of world_size ranks and D display ranks.
class RankLayout {
 public:
  // world_size must be at least D + 2 (checked; call checkRankCount first for a user message).
  RankLayout(int display_count, int world_size);
  // Validates with checkRankCount, then builds the layout.
  static RankLayout forJob(const WallConfig& config, int world_size);

  int worldSize() const { return world_size_; }
  int displayCount() const { return display_count_; }
  int computeCount() const { return world_size_ - 1 - display_count_; }

  Rank master() const { return Rank{0}; }
  Rank displayRank(DisplayIndex display) const;
  Rank computeRank(int compute_index) const;
  RankRoles rolesOf(Rank rank) const;

 private:
  int display_count_ = 1;
  int world_size_ = 3;
};

// Smallest job for D display ranks: master + D display ranks + one compute rank.
constexpr int minimumWorldSize(int display_count) {
  return display_count + 2;
}

// Throws InputError (file = the config, key "display_ranks") when a job of world_size ranks
// cannot run this wall: it needs world_size >= minimumWorldSize(D).
void checkRankCount(const WallConfig& config, int world_size);

}  // namespace tessera::wall
