#include "display/compositing/direct_send.h"

#include <algorithm>
#include <map>
#include <memory>
#include <string>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "common/protocol/message_kind.h"
#include "common/protocol/tile_runs.h"

namespace tessera {

// ---------------------------------------------------------------------------------------------------
// Compute side.

DirectSendOutput::DirectSendOutput(Communicator& comm, const wall::WallConfig& wall,
                                   const wall::RankLayout& ranks, double timeout_s)
    : comm_(comm), wall_(wall), ranks_(ranks), timeout_s_(timeout_s) {}

void DirectSendOutput::beginFrame(const FrameSpec& frame) {
  std::lock_guard lock(mutex_);
  frame_id_ = frame.frame_id;
  first_repetition_ = uint32_t(frame.first_repetition);
  resolved_.assign(size_t(ranks_.displayCount()), 0);
  encode_s_ = send_s_ = 0;
  active_ = 0;
}

void DirectSendOutput::beginRepetition(uint32_t repetition) {
  // Repetition first + i waits for every display rank's resolution of first + i - K. A display rank
  // resolves a frame's repetitions in increasing order (each compute rank ends them in order, and a
  // repetition is resolved by the last of its ends), so counting them suffices.
  const uint32_t i = repetition - first_repetition_;
  if (i < kRepetitionsInFlight) return;
  const uint32_t needed = i - kRepetitionsInFlight + 1;
  const int first_display = ranks_.displayRank(wall::DisplayIndex{0}).value;
  for (int d = 0; d < ranks_.displayCount(); ++d) {
    while (resolved_[size_t(d)] < needed) {
      const Message m = receiveOrThrow(comm_, kTagCredit, timeout_s_,
                                       "display ranks to resolve repetition " +
                                           std::to_string(first_repetition_ + needed - 1) + " of frame " +
                                           std::to_string(frame_id_));
      const RepetitionResolved r = RepetitionResolved::decode(m.payload);
      const int from = m.source - first_display;
      if (from < 0 || from >= ranks_.displayCount() || r.frame_id != frame_id_ ||
          r.repetition != first_repetition_ + resolved_[size_t(from)])
        throw RuntimeError("compute rank " + std::to_string(comm_.rank()) + " received the resolution of " +
                           "repetition " + std::to_string(r.repetition) + " of frame " +
                           std::to_string(r.frame_id) + " from rank " + std::to_string(m.source) +
                           " while waiting for frame " + std::to_string(frame_id_) + "'s");
      ++resolved_[size_t(from)];
    }
  }
}

void DirectSendOutput::take(uint32_t repetition, int tile, const SubpixelBuffer& buffer) {
  const auto t0 = Clock::now();
  std::vector<std::vector<uint8_t>> messages = encodeTileRuns(buffer, frame_id_, repetition, uint32_t(tile));
  uint64_t active = 0;
  for (const auto& m : messages) active += peekTileRunsHeader(m).subpixels;
  const double seconds = secondsSince(t0);
  const int dest = ranks_.displayRank(wall_.displays.ownerOf(wall::TileId{tile})).value;
  std::lock_guard lock(mutex_);
  for (auto& m : messages) outbox_.push_back({dest, std::move(m)});
  encode_s_ += seconds;
  active_ += active;
}

void DirectSendOutput::poll() {
  std::vector<Outgoing> ready;
  {
    std::lock_guard lock(mutex_);
    ready.swap(outbox_);
  }
  if (ready.empty()) return;
  const auto t0 = Clock::now();
  for (Outgoing& m : ready) comm_.send(m.dest, kTagTileData, std::move(m.bytes));
  const double seconds = secondsSince(t0);
  std::lock_guard lock(mutex_);
  send_s_ += seconds;
}

void DirectSendOutput::endRepetition(uint32_t repetition, uint64_t particles) {
  poll();  // every run of the repetition goes before its marker (same tag: MPI keeps the order)
  EndOfRepetition end;
  end.frame_id = frame_id_;
  end.repetition = repetition;
  end.compute_rank = comm_.rank();
  end.particles = particles;
  const std::vector<uint8_t> message = end.encode();
  for (int d = 0; d < ranks_.displayCount(); ++d)
    comm_.send(ranks_.displayRank(wall::DisplayIndex{d}).value, kTagTileData, message);
}

void DirectSendOutput::addStats(FrameStats& stats) const {
  // Called after the pipeline's threads are joined: nothing else touches the counters.
  stats.seconds.encode += encode_s_;
  stats.seconds.send += send_s_;
  stats.active_subpixels += active_;
}

// ---------------------------------------------------------------------------------------------------
// Display side.

void receiveDirectSend(Communicator& comm, const wall::TileLayout& layout,
                       std::span<const wall::TileId> tiles, const wall::RankLayout& ranks,
                       const FrameSpec& frame, std::vector<PixelAccumulator>& accumulators, double timeout_s,
                       FrameStats& stats) {
  TESSERA_CHECK_EQ(tiles.size(), accumulators.size());
  const int L = frame.level;
  std::map<int, size_t> slot;  // tile id -> position in `tiles`
  for (size_t i = 0; i < tiles.size(); ++i) slot[tiles[i].value] = i;
  auto unexpected = [&](const Message& m, const std::string& what) {
    return RuntimeError("display rank " + std::to_string(comm.rank()) + " received " + what + " from rank " +
                        std::to_string(m.source) + " while rendering frame " +
                        std::to_string(frame.frame_id) + " (repetitions " +
                        std::to_string(frame.first_repetition) + " to " +
                        std::to_string(frame.first_repetition + frame.repetitions - 1) + ")");
  };

  // Per repetition in flight: one buffer per tile (created when runs arrive) and how many compute ranks
  // have finished it.
  struct Pending {
    std::vector<std::unique_ptr<SubpixelBuffer>> tiles;
    int ends = 0;
  };
  std::map<uint32_t, Pending> pending;
  const int compute_ranks = ranks.computeCount();
  const uint32_t first = uint32_t(frame.first_repetition), end = first + uint32_t(frame.repetitions);
  // The repetitions compute ranks wait for (DirectSendOutput::beginRepetition): all but the last K.
  const uint32_t credited_end = end - std::min<uint32_t>(uint32_t(frame.repetitions), kRepetitionsInFlight);
  std::vector<bool> complete(size_t(frame.repetitions), false);
  for (int resolved = 0; resolved < frame.repetitions;) {
    const Message m = receiveOrThrow(comm, kTagTileData, timeout_s,
                                     "tile data of frame " + std::to_string(frame.frame_id) + " (" +
                                         std::to_string(resolved) + " of " +
                                         std::to_string(frame.repetitions) + " repetitions complete)");
    const auto t0 = Clock::now();
    const MessageKind kind = peekMessageKind(m.payload);
    if (kind == MessageKind::TileRuns) {
      const TileRunsHeader h = peekTileRunsHeader(m.payload);
      const auto it = slot.find(int(h.tile));
      if (it == slot.end() || h.frame_id != frame.frame_id || h.repetition < first || h.repetition >= end)
        throw unexpected(m, "runs for tile " + std::to_string(h.tile) + ", frame " +
                                std::to_string(h.frame_id) + ", repetition " + std::to_string(h.repetition) +
                                ", which it does not own or expect,");
      Pending& p = pending[h.repetition];
      if (p.tiles.empty()) p.tiles.resize(tiles.size());
      auto& buffer = p.tiles[it->second];
      if (!buffer) {
        const wall::PixelRect& r = layout.tileRectAt(int(h.tile));
        buffer = std::make_unique<SubpixelBuffer>(SubpixelBuffer::forPixels(r.x, r.y, r.width, r.height, L));
      }
      stats.active_subpixels += mergeTileRuns(m.payload, *buffer);
      stats.seconds.composite += secondsSince(t0);
    } else if (kind == MessageKind::EndOfRepetition) {
      const EndOfRepetition e = EndOfRepetition::decode(m.payload);
      if (e.frame_id != frame.frame_id || e.repetition < first || e.repetition >= end ||
          complete[e.repetition - first])
        throw unexpected(m, "the end of repetition " + std::to_string(e.repetition) + " of frame " +
                                std::to_string(e.frame_id));
      Pending& p = pending[e.repetition];
      if (++p.ends < compute_ranks) continue;
      // Complete: resolve every tile's repetition (background where nothing landed), free the buffers.
      if (p.tiles.empty()) p.tiles.resize(tiles.size());
      for (size_t i = 0; i < tiles.size(); ++i) {
        if (p.tiles[i])
          accumulators[i].add(*p.tiles[i]);
        else
          accumulators[i].addEmpty();
      }
      pending.erase(e.repetition);
      complete[e.repetition - first] = true;
      if (e.repetition < credited_end) {
        const std::vector<uint8_t> credit = RepetitionResolved{frame.frame_id, e.repetition}.encode();
        for (int c = 0; c < compute_ranks; ++c) comm.send(ranks.computeRank(c).value, kTagCredit, credit);
      }
      ++resolved;
      stats.seconds.resolve += secondsSince(t0);
    } else {
      throw unexpected(m, std::string("an unexpected ") + messageKindName(kind) + " message");
    }
  }
}

}  // namespace tessera
