#include "display/display_rank.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "common/base/error.h"
#include "common/base/timing.h"
#include "common/model/image.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/frame_spec.h"
#include "common/protocol/message_kind.h"
#include "display/compositing/direct_send.h"
#include "display/compositing/pixel_accumulator.h"
#include "display/presenters/poster.h"
#include "display/presenters/preview.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

namespace {

void writeTilePngs(const std::string& dir, std::span<const wall::TileId> tiles,
                   const std::vector<Image>& images) {
  std::filesystem::create_directories(dir);
  for (size_t i = 0; i < tiles.size(); ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/tile_%03d.png", tiles[i].value);
    writePng(dir + name, images[i]);
  }
}

// The next frame spec. With windows, their events are handled meanwhile (so they stay responsive
// between frames) and the keys pressed go to the master.
FrameSpec nextFrame(Communicator& comm, TilePresenter* presenter, double wait_s) {
  if (!presenter) return receiveFrameSpec(comm, wait_s);
  const auto t0 = Clock::now();
  Message m;
  while (!comm.receive(kTagFrame, m, 0.02)) {
    for (const UiKey key : presenter->pollKeys()) comm.send(0, kTagKeys, KeyPress{key}.encode());
    if (secondsSince(t0) > wait_s)
      throw RuntimeError(
          "rank " + std::to_string(comm.rank()) + " waited " + std::to_string(int(wait_s)) +
          " s for the next frame spec from the master; a rank has stopped or is far too slow (see "
          "--timeout)");
  }
  return decodeFrameSpec(m.payload);
}

}  // namespace

void runDisplayRank(Communicator& comm, const DisplayRankSpec& spec) {
  TESSERA_CHECK(spec.wall && spec.ranks);
  const wall::WallConfig& wall = *spec.wall;
  const wall::TileLayout layout(wall);
  const auto tiles = wall.displays.tilesOf(wall::DisplayIndex{spec.display_index});
  std::unique_ptr<TilePresenter> presenter;
  if (spec.make_presenter) presenter = spec.make_presenter(spec.display_index);

  std::vector<PixelAccumulator> accumulators;  // kept from frame to frame for progressive refinement
  std::vector<Image> images;                   // the tiles' images, their memory kept likewise
  int level = 0;
  for (;;) {
    const FrameSpec frame = nextFrame(comm, presenter.get(), spec.frame_wait_s);
    if (frame.quit) break;
    FrameStats stats;
    stats.frame_id = frame.frame_id;
    stats.rank = comm.rank();
    stats.role = RankRole::Display;
    const uint64_t sent_before = comm.bytesSent(), received_before = comm.bytesReceived();

    // A frame that accumulates adds to the previous frame's sums (the same view and level, refined).
    if (frame.accumulate && (accumulators.empty() || frame.level != level))
      throw RuntimeError("display rank " + std::to_string(comm.rank()) + ": frame " +
                         std::to_string(frame.frame_id) +
                         " accumulates at L = " + std::to_string(frame.level) + " onto " +
                         (accumulators.empty() ? "nothing" : "L = " + std::to_string(level)));
    if (!frame.accumulate) {
      const std::optional<uint32_t> noise =
          frame.track_noise ? std::optional(packRgb(frame.background)) : std::nullopt;
      // The same tiles at the same level: the sums start over in the memory they had (reallocated,
      // 16-28 bytes a tile pixel faulted in every frame were a fifth of a display rank's time).
      if (!accumulators.empty() && accumulators.front().matches(frame.level, noise)) {
        for (PixelAccumulator& a : accumulators) a.restart();
      } else {
        accumulators.clear();
        for (const wall::TileId tile : tiles) {
          const wall::PixelRect& r = layout.tileRect(tile);
          accumulators.emplace_back(r.x, r.y, r.width, r.height, frame.level, noise);
        }
      }
      level = frame.level;
    }
    receiveDirectSend(comm, layout, tiles, *spec.ranks, frame, accumulators, spec.timeout_s, stats);

    auto t0 = Clock::now();
    const uint32_t background = packRgb(frame.background);
    images.resize(accumulators.size());
    for (size_t i = 0; i < accumulators.size(); ++i) {
      const PixelAccumulator& a = accumulators[i];
      a.resolve(background, images[i]);
      if (const auto noise = a.noise()) {
        stats.noise_sum_squared += noise->sum_squared_error;
        stats.noise_samples += noise->samples;
      }
    }
    stats.seconds.resolve += secondsSince(t0);
    if (presenter)
      for (size_t i = 0; i < tiles.size(); ++i) presenter->upload(tiles[i].value, images[i]);
    // The control window's preview goes before the tile-done (same tag: it arrives first).
    if (frame.preview_scale > 0)
      for (size_t i = 0; i < tiles.size(); ++i)
        if (auto rows = tilePreview(layout, tiles[i].value, images[i], frame.preview_scale, frame.frame_id))
          comm.send(0, kTagToMaster, rows->encode());

    TileDone done;
    done.frame_id = frame.frame_id;
    done.display_rank = comm.rank();
    done.tiles = uint32_t(tiles.size());
    comm.send(0, kTagToMaster, done.encode());
    if (wall.swap == wall::SwapMode::Barrier) {
      const Message m = receiveOrThrow(comm, kTagToDisplay, spec.timeout_s,
                                       "the swap of frame " + std::to_string(frame.frame_id));
      const Swap swap = Swap::decode(m.payload);
      if (swap.frame_id != frame.frame_id)
        throw RuntimeError("display rank " + std::to_string(comm.rank()) + " got the swap of frame " +
                           std::to_string(swap.frame_id) + " while showing frame " +
                           std::to_string(frame.frame_id));
    }
    t0 = Clock::now();
    if (presenter) presenter->present();
    stats.presented_at =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    if (!frame.tiles_dir.empty()) writeTilePngs(frame.tiles_dir, tiles, images);
    stats.seconds.present = secondsSince(t0);
    comm.flushSends();
    stats.bytes_sent = comm.bytesSent() - sent_before;
    stats.bytes_received = comm.bytesReceived() - received_before;
    stats.peak_rss_bytes = peakRssBytes();
    comm.send(0, kTagToMaster, stats.encode());

    servePosterRequests(comm, wall, tiles, images, frame.frame_id, spec.timeout_s);
  }
  comm.flushSends();
  if (presenter && spec.hold_s > 0) presenter->hold(spec.hold_s);
}

}  // namespace tessera
