// The direct send's flow control: a compute rank starts repetition first + i only once every display
// rank has resolved first + i - kRepetitionsInFlight, so a display rank never holds more than that many
// repetitions in flight, however far one compute rank runs ahead of another.
#include "display/compositing/direct_send.h"

#include <atomic>
#include <chrono>
#include <thread>

#include "support/catch.h"

#include "common/comm/communicator.h"
#include "common/protocol/message_kind.h"

using namespace tessera;

TEST_CASE("a compute rank runs at most kRepetitionsInFlight repetitions ahead of the slowest") {
  // Ranks: 0 master (idle), 1 display, 2 and 3 compute. Rank 2 renders nothing and is fast; rank 3 is
  // played by the test and holds back until rank 2 has run as far as it may.
  const wall::WallConfig wall = wall::parseWallConfig(
      R"({"grid": {"columns": 1, "rows": 1, "tile_width": 8, "tile_height": 8}, "windows": {"mode": "none"}})",
      "flow.json");
  const wall::TileLayout layout(wall);
  const wall::RankLayout ranks(1, 4);
  auto group = makeLocalGroup(4);
  FrameSpec frame;
  frame.frame_id = 7;
  frame.level = 1;
  frame.first_repetition = 3;  // a progressive frame's repetitions need not start at 0
  frame.repetitions = 12;
  const uint32_t first = 3, end = first + 12;

  std::atomic<int> started{0};  // repetitions rank 2 has been let start
  std::thread fast([&] {
    DirectSendOutput out(*group[2], wall, ranks, 30.0);
    out.beginFrame(frame);
    for (uint32_t r = first; r < end; ++r) {
      out.beginRepetition(r);
      started = int(r - first) + 1;
      out.endRepetition(r, 0);
    }
  });
  FrameStats stats;
  std::thread display([&] {
    std::vector<PixelAccumulator> acc;
    acc.emplace_back(0, 0, 8, 8, 1, std::nullopt);
    const std::vector<wall::TileId> tiles = {wall::TileId{0}};
    receiveDirectSend(*group[1], layout, tiles, ranks, frame, acc, 30.0, stats);
  });

  // Rank 3 has ended nothing: rank 2 may start repetitions first .. first + K - 1 and then must wait.
  for (int t = 0; t < 1000 && started.load() < int(kRepetitionsInFlight); ++t)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(started.load() == int(kRepetitionsInFlight));
  // Rank 3 ends its repetitions one at a time; each lets rank 2 start one more (never more than K
  // ahead of rank 3's ends).
  Communicator& slow = *group[3];
  for (uint32_t r = first; r < end; ++r) {
    EndOfRepetition e;
    e.frame_id = frame.frame_id;
    e.repetition = r;
    e.compute_rank = 3;
    slow.send(1, kTagTileData, e.encode());
    // Rank 3 itself waits like any compute rank: it reads the credits meant for it.
    if (r + kRepetitionsInFlight < end) {
      Message m;
      REQUIRE(slow.receive(kTagCredit, m, 30.0));
      CHECK(RepetitionResolved::decode(m.payload) == RepetitionResolved{frame.frame_id, r});
    }
    CHECK(started.load() <= int(r - first + 1 + kRepetitionsInFlight));
  }
  fast.join();
  display.join();
  CHECK(started.load() == 12);
  // Every credit was read: nothing is left queued for the next frame.
  Message left;
  CHECK_FALSE(group[2]->receive(kTagCredit, left, 0.05));
  CHECK_FALSE(group[3]->receive(kTagCredit, left, 0.05));
}

TEST_CASE("a resolution from another frame is a protocol error naming both frames") {
  const wall::WallConfig wall = wall::parseWallConfig(
      R"({"grid": {"columns": 1, "rows": 1, "tile_width": 8, "tile_height": 8}, "windows": {"mode": "none"}})",
      "flow.json");
  const wall::RankLayout ranks(1, 3);
  auto group = makeLocalGroup(3);
  FrameSpec frame;
  frame.frame_id = 5;
  frame.repetitions = 8;
  DirectSendOutput out(*group[2], wall, ranks, 5.0);
  out.beginFrame(frame);
  for (uint32_t r = 0; r < kRepetitionsInFlight; ++r) out.beginRepetition(r);  // no wait yet
  group[1]->send(2, kTagCredit, RepetitionResolved{4, 0}.encode());
  CHECK_THROWS_WITH(out.beginRepetition(kRepetitionsInFlight),
                    Catch::Contains("repetition 0 of frame 4") && Catch::Contains("frame 5"));
}
