// The compositing strategy of the wall: direct send by tile (IceT's "direct" strategy, here with tiles
// owned by display ranks). Both sides are in this file (docs/PROTOCOL.md, sections 2 and 4):
//
//   compute rank   every tile buffer the particle pipeline hands over is run-length encoded (on the
//                  worker thread that hands it) and sent to the display rank that owns the tile (on the
//                  rank's own thread); after each repetition an EndOfRepetition goes to EVERY display
//                  rank, with or without runs, so each knows when a repetition is complete. Repetition
//                  first + i starts only once every display rank has resolved repetition
//                  first + i - kRepetitionsInFlight (RepetitionResolved, on kTagCredit).
//   display rank   runs are depth-merged into a per-(repetition, tile) buffer in any arrival order; once
//                  every compute rank's EndOfRepetition for a repetition has arrived, its tiles are
//                  resolved into the tiles' pixel accumulators and the buffers are freed; every compute
//                  rank is told (for the repetitions a compute rank waits for, no more: none is left
//                  unread).
#pragma once

#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "common/comm/communicator.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/frame_spec.h"
#include "compute/compute_rank.h"
#include "display/compositing/pixel_accumulator.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/wall_config.h"

namespace tessera {

// The compute side.
class DirectSendOutput final : public ComputeOutput {
 public:
  // timeout_s: the longest wait for a display rank's RepetitionResolved.
  DirectSendOutput(Communicator& comm, const wall::WallConfig& wall, const wall::RankLayout& ranks,
                   double timeout_s);

  void beginFrame(const FrameSpec& frame) override;
  void beginRepetition(uint32_t repetition) override;  // the rank's thread: waits for credits
  void take(uint32_t repetition, int tile, const SubpixelBuffer& buffer) override;  // worker threads
  void poll() override;  // the rank's thread: sends
  void endRepetition(uint32_t repetition, uint64_t particles) override;
  void addStats(FrameStats& stats) const override;

 private:
  struct Outgoing {
    int dest;
    std::vector<uint8_t> bytes;
  };
  Communicator& comm_;
  const wall::WallConfig& wall_;
  const wall::RankLayout& ranks_;
  double timeout_s_;
  uint64_t frame_id_ = 0;
  uint32_t first_repetition_ = 0;
  std::vector<uint32_t> resolved_;  // per display rank: repetitions of this frame it has resolved

  std::mutex mutex_;  // guards what worker threads touch
  std::vector<Outgoing> outbox_;
  double encode_s_ = 0, send_s_ = 0;
  uint64_t active_ = 0;
};

// The display side: receives frame `frame`'s tile data for this display rank's `tiles` (accumulators in
// the same order) until all of its repetitions are resolved. Adds composite and resolve seconds and the
// merged sub-pixels to `stats`. Throws RuntimeError for a message it does not expect.
void receiveDirectSend(Communicator& comm, const wall::TileLayout& layout,
                       std::span<const wall::TileId> tiles, const wall::RankLayout& ranks,
                       const FrameSpec& frame, std::vector<PixelAccumulator>& accumulators, double timeout_s,
                       FrameStats& stats);

}  // namespace tessera
