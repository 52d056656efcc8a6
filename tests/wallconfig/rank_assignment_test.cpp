// Display ranks <-> tiles (contiguous, round-robin, explicit) and MPI ranks <-> roles.
#include "wallconfig/rank_assignment.h"

#include <set>
#include <vector>

#include "support/catch.h"

#include "common/base/error.h"
#include "tests/support/test_paths.h"
#include "wallconfig/wall_config.h"

using namespace tessera;
using namespace tessera::wall;
using Catch::Matchers::Contains;

namespace {

std::vector<int> tilesOf(const TileAssignment& a, int d) {
  std::vector<int> v;
  for (TileId t : a.tilesOf(DisplayIndex{d})) v.push_back(t.value);
  return v;
}

// Every tile owned once, ownerOf consistent with tilesOf, every display rank non-empty.
void checkPartition(const TileAssignment& a) {
  std::vector<int> seen(size_t(a.tileCount()), 0);
  for (int d = 0; d < a.displayCount(); ++d) {
    CHECK(!a.tilesOf(DisplayIndex{d}).empty());
    for (TileId t : a.tilesOf(DisplayIndex{d})) {
      ++seen[t.value];
      CHECK(a.ownerOf(t) == DisplayIndex{d});
    }
  }
  for (int s : seen) CHECK(s == 1);
}

}  // namespace

TEST_CASE("a contiguous assignment gives blocks of consecutive tiles differing in size by at most one") {
  const TileAssignment a = TileAssignment::contiguous(7, 3);
  CHECK(a.kind() == AssignmentKind::Contiguous);
  CHECK(tilesOf(a, 0) == std::vector<int>{0, 1, 2});
  CHECK(tilesOf(a, 1) == std::vector<int>{3, 4});
  CHECK(tilesOf(a, 2) == std::vector<int>{5, 6});
  checkPartition(a);
  for (int tiles = 1; tiles <= 12; ++tiles)
    for (int d = 1; d <= tiles; ++d) {
      const TileAssignment b = TileAssignment::contiguous(tiles, d);
      checkPartition(b);
      for (int i = 0; i < d; ++i) {
        const size_t n = b.tilesOf(DisplayIndex{i}).size();
        CHECK((n == size_t(tiles / d) || n == size_t(tiles / d + 1)));
      }
    }
}

TEST_CASE("a round-robin assignment deals tiles out in turn") {
  const TileAssignment a = TileAssignment::roundRobin(8, 3);
  CHECK(a.kind() == AssignmentKind::RoundRobin);
  CHECK(tilesOf(a, 0) == std::vector<int>{0, 3, 6});
  CHECK(tilesOf(a, 1) == std::vector<int>{1, 4, 7});
  CHECK(tilesOf(a, 2) == std::vector<int>{2, 5});
  for (int tiles = 1; tiles <= 12; ++tiles)
    for (int d = 1; d <= tiles; ++d) checkPartition(TileAssignment::roundRobin(tiles, d));
}

TEST_CASE("an explicit assignment keeps the listed order and ownership") {
  const FileLoc loc{"wall.json", -1, -1, "display_ranks.assignment"};
  const TileAssignment a =
      TileAssignment::fromLists({{TileId{3}, TileId{0}}, {TileId{2}}, {TileId{1}}}, 4, loc);
  CHECK(a.kind() == AssignmentKind::Explicit);
  CHECK(a.displayCount() == 3);
  CHECK(tilesOf(a, 0) == std::vector<int>{3, 0});
  CHECK(a.ownerOf(TileId{1}) == DisplayIndex{2});
  checkPartition(a);
}

TEST_CASE("an explicit assignment rejects tiles owned twice or never") {
  const FileLoc loc{"wall.json", -1, -1, "display_ranks.assignment"};
  try {
    TileAssignment::fromLists({{TileId{0}}, {TileId{1}, TileId{0}}}, 2, loc);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().file == "wall.json");
    CHECK(e.loc().key == "display_ranks.assignment[1][1]");
    CHECK_THAT(e.what(), Contains("tile 0 is assigned to display rank 0"));
  }
  try {
    TileAssignment::fromLists({{TileId{0}}}, 2, loc);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.loc().key == "display_ranks.assignment");
    CHECK_THAT(e.what(), Contains("tile 1 is not assigned to any display rank"));
  }
  CHECK_THROWS_AS(TileAssignment::fromLists({}, 2, loc), InputError);
}

TEST_CASE("rank 0 is the master, ranks 1 to D display, the rest compute") {
  const RankLayout layout(2, 6);
  CHECK(layout.computeCount() == 3);
  const RankRoles master = layout.rolesOf(Rank{0});
  CHECK(master.master);
  CHECK(!master.display());
  CHECK(!master.compute());
  for (int d = 0; d < 2; ++d) {
    const RankRoles r = layout.rolesOf(Rank{1 + d});
    CHECK(!r.master);
    CHECK(!r.compute());
    CHECK(r.display_index == d);
    CHECK(layout.displayRank(DisplayIndex{d}) == Rank{1 + d});
  }
  for (int c = 0; c < 3; ++c) {
    const RankRoles r = layout.rolesOf(Rank{3 + c});
    CHECK(r.compute());
    CHECK(r.compute_index == c);
    CHECK(!r.master);
    CHECK(!r.display());
    CHECK(layout.computeRank(c) == Rank{3 + c});
  }
}

TEST_CASE("every rank of every job size has exactly one role, and every role is played") {
  for (int d = 1; d <= 4; ++d)
    for (int world = minimumWorldSize(d); world <= 9; ++world) {
      const RankLayout layout(d, world);
      int masters = 0, computes = 0;
      std::set<int> displays, compute_indices;
      for (int r = 0; r < world; ++r) {
        const RankRoles roles = layout.rolesOf(Rank{r});
        CHECK(int(roles.master) + int(roles.display()) + int(roles.compute()) == 1);
        masters += roles.master;
        computes += roles.compute();
        if (roles.display()) displays.insert(roles.display_index);
        if (roles.compute()) compute_indices.insert(roles.compute_index);
      }
      CHECK(masters == 1);
      CHECK(int(displays.size()) == d);
      CHECK(computes == layout.computeCount());
      CHECK(int(compute_indices.size()) == computes);
    }
}

TEST_CASE("a job with too few ranks for the wall is rejected with the numbers") {
  const WallConfig cfg = loadWallConfig(test::sourcePath("wallconfig/examples/wall-2x2.json"));
  CHECK_NOTHROW(checkRankCount(cfg, 4));
  CHECK_NOTHROW(checkRankCount(cfg, 17));
  for (int world : {1, 2, 3}) {
    try {
      checkRankCount(cfg, world);
      FAIL("accepted " << world << " ranks");
    } catch (const InputError& e) {
      CHECK(e.loc().file == cfg.source);
      CHECK(e.loc().key == "display_ranks");
      CHECK_THAT(e.what(), Contains("this wall has 2 display ranks, so a job needs at least 4 ranks"));
      CHECK_THAT(e.what(), Contains("ranks 1..2 display"));
      CHECK_THAT(e.what(), Contains("at least one compute rank); the job has " + std::to_string(world)));
    }
  }
  CHECK_THROWS_AS(RankLayout::forJob(cfg, 3), InputError);
  CHECK(RankLayout::forJob(cfg, 5).computeCount() == 2);
}
