// The small control messages of the frame protocol (docs/PROTOCOL.md, "Control messages"): markers,
// reports, the swap release, frame statistics and the poster's strip requests and answers.
//
// Every message starts with its MessageKind byte and is little-endian without padding. decode() checks
// the kind byte, the exact size and the values a receiver relies on, and throws RuntimeError naming the
// message kind; encode() checks the same invariants, so a sender never produces what a receiver rejects.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/protocol/message_kind.h"

namespace tessera {

// Sent by a compute rank to EVERY display rank after its last tile runs of repetition `repetition`
// (same tag, so it arrives after them). A display rank resolves the repetition once every compute rank's
// marker has arrived.
struct EndOfRepetition {
  uint64_t frame_id = 0;
  uint32_t repetition = 0;
  int32_t compute_rank = 0;
  uint64_t particles = 0;  // particles the rank generated in this repetition (all tiles)

  static constexpr size_t kBytes = 1 + 8 + 4 + 4 + 8;
  std::vector<uint8_t> encode() const;
  static EndOfRepetition decode(std::span<const uint8_t> message);
  bool operator==(const EndOfRepetition&) const = default;
};

// Sent by a display rank to every compute rank once it has resolved repetition `repetition` of a frame
// (flow control, docs/PROTOCOL.md): a compute rank starts a repetition only when every display rank has
// resolved the one kRepetitionsInFlight before it, so a display rank holds the buffers of at most that
// many repetitions, however far one compute rank would run ahead of another.
struct RepetitionResolved {
  uint64_t frame_id = 0;
  uint32_t repetition = 0;

  static constexpr size_t kBytes = 1 + 8 + 4;
  std::vector<uint8_t> encode() const;
  static RepetitionResolved decode(std::span<const uint8_t> message);
  bool operator==(const RepetitionResolved&) const = default;
};
inline constexpr uint32_t kRepetitionsInFlight = 4;

// Sent by a display rank to the master when all its tiles have resolved all repetitions of a frame.
struct TileDone {
  uint64_t frame_id = 0;
  int32_t display_rank = 0;
  uint32_t tiles = 0;  // number of tiles the rank resolved

  static constexpr size_t kBytes = 1 + 8 + 4 + 4;
  std::vector<uint8_t> encode() const;
  static TileDone decode(std::span<const uint8_t> message);
  bool operator==(const TileDone&) const = default;
};

// Sent by the master to every display rank once every display rank reported TileDone (swap mode
// "barrier"): present frame `frame_id` now.
struct Swap {
  uint64_t frame_id = 0;

  static constexpr size_t kBytes = 1 + 8;
  std::vector<uint8_t> encode() const;
  static Swap decode(std::span<const uint8_t> message);
  bool operator==(const Swap&) const = default;
};

enum class RankRole : uint8_t { Master = 0, Display = 1, Compute = 2 };
constexpr const char* rankRoleName(RankRole role) {
  switch (role) {
    case RankRole::Master:
      return "master";
    case RankRole::Display:
      return "display";
    case RankRole::Compute:
      return "compute";
  }
  return "unknown";
}

// Wall-clock seconds a rank spent in each stage of one frame (the stages of the paper's performance
// model, eqs. 19-31); a stage a role does not run stays 0.
struct StageSeconds {
  double load = 0, generate = 0, project = 0, encode = 0, send = 0, composite = 0, resolve = 0, present = 0;
  bool operator==(const StageSeconds&) const = default;
};

// Sent by every rank to the master after a frame, for the statistics CSV (the master may record its own
// directly or send it to itself).
struct FrameStats {
  uint64_t frame_id = 0;
  int32_t rank = 0;
  RankRole role = RankRole::Compute;
  StageSeconds seconds;
  uint64_t particles = 0;         // generated (compute ranks)
  uint64_t active_subpixels = 0;  // encoded (compute) or merged (display)
  uint64_t bytes_sent = 0;
  uint64_t bytes_received = 0;
  uint64_t peak_rss_bytes = 0;  // the rank's peak resident memory so far
  // Display ranks: when the frame was presented, in seconds of the host's real-time clock (the
  // frame-lock measurement compares display ranks of one host); 0 for other roles.
  double presented_at = 0;
  // Display ranks tracking noise: the squared standard errors of their pixels' means, summed over
  // pixels and channels, and how many pixel channels that is (0: no estimate).
  double noise_sum_squared = 0;
  uint64_t noise_samples = 0;
  // Compute ranks, the frame's first repetition: what was left out and what the clamp did.
  uint64_t cells = 0;              // visited
  uint64_t cells_culled = 0;       // outside the view (cell by cell, or with their partition)
  uint64_t cells_empty = 0;        // zero opacity over their range
  uint64_t partitions_culled = 0;  // whole partitions outside the view
  uint64_t cells_clamped = 0;      // the hard-core clamp (eq. 7) may limit their density
  uint64_t cells_extreme = 0;      // counts above kExtremeCellParticles
  uint32_t level_unclamped = 0;    // the smallest L without clamped cells (0: none clamped)
  double expected_particles = 0;   // eq. 8 summed over the cells
  double expected_particles_clamped = 0;

  static constexpr size_t kBytes = 1 + 8 + 4 + 1 + 8 * 8 + 5 * 8 + 8 + 8 + 8 + 6 * 8 + 4 + 2 * 8;
  std::vector<uint8_t> encode() const;
  static FrameStats decode(std::span<const uint8_t> message);
  bool operator==(const FrameStats&) const = default;
};

// Sent by the master to a display rank: answer with the poster rows [y0, y1) (canvas pixel rows) of
// each of your tiles that intersects them, one PosterRows per such tile. An empty range (y0 == y1) is
// the end marker: the master sends it to every display rank after each frame's poster strips (at once
// when the frame has no poster), and a display rank serves requests until it arrives.
struct PosterRequest {
  uint64_t frame_id = 0;
  int32_t y0 = 0;
  int32_t y1 = 0;  // exclusive; 0 <= y0 <= y1

  static PosterRequest end(uint64_t frame_id) { return {frame_id, 0, 0}; }
  bool isEnd() const { return y0 == y1; }

  static constexpr size_t kBytes = 1 + 8 + 4 + 4;
  std::vector<uint8_t> encode() const;
  static PosterRequest decode(std::span<const uint8_t> message);
  bool operator==(const PosterRequest&) const = default;
};

// A display rank's answer to a PosterRequest for one tile: `rows` rows of `width` pixels starting at
// canvas pixel (x, y0), as 8-bit RGB, row by row, top to bottom. With `preview` set (kind
// PreviewRows) the same layout carries a scaled copy of a tile, in preview pixels, sent before the
// tile-done when the frame spec asks for a preview.
struct PosterRows {
  bool preview = false;
  uint64_t frame_id = 0;
  uint32_t tile = 0;
  int32_t x = 0;
  int32_t y0 = 0;
  int32_t width = 0;         // >= 1
  int32_t rows = 0;          // >= 1
  std::vector<uint8_t> rgb;  // rows * width * 3 bytes

  static constexpr size_t kHeaderBytes = 1 + 8 + 4 + 4 * 4;
  std::vector<uint8_t> encode() const;
  // `kind` is what the receiver expects: PosterRows, or PreviewRows for a preview.
  static PosterRows decode(std::span<const uint8_t> message, MessageKind kind = MessageKind::PosterRows);
  bool operator==(const PosterRows&) const = default;
};

// The keys of the live service (docs/CONTROL.md), the same in the control window and in tile windows.
enum class UiKey : uint8_t {
  Quit = 0,         // Escape, q, or closing a window
  NextField = 1,    // f
  NextTf = 2,       // t
  LevelUp = 3,      // up arrow
  LevelDown = 4,    // down arrow
  RepeatUp = 5,     // right arrow (R doubles)
  RepeatDown = 6,   // left arrow (R halves)
  ResetCamera = 7,  // r
  SavePoster = 8,   // p
};
inline constexpr uint8_t kUiKeyCount = 9;

// Sent by a display rank to the master when a key is pressed in one of its tile windows.
struct KeyPress {
  UiKey key = UiKey::Quit;

  static constexpr size_t kBytes = 1 + 1;
  std::vector<uint8_t> encode() const;
  static KeyPress decode(std::span<const uint8_t> message);
  bool operator==(const KeyPress&) const = default;
};

// A display rank's answer to a PosterRequest for one tile, compressed where the pixels are (the master
// only joins the pieces, common/io/png_stream.h): `rows` rows of `width` pixels starting at canvas
// pixel (x, y0), each row PNG-filtered (the filter the poster layout gives that row) and deflated on its
// own as a joinable segment; per row the segment's size in `data` and the Adler-32 of its
// width * 3 uncompressed bytes.
struct PosterSegments {
  uint64_t frame_id = 0;
  uint32_t tile = 0;
  int32_t x = 0;
  int32_t y0 = 0;
  int32_t width = 0;             // >= 1
  int32_t rows = 0;              // >= 1
  std::vector<uint32_t> sizes;   // rows
  std::vector<uint32_t> adlers;  // rows
  std::vector<uint8_t> data;     // sum of sizes

  static constexpr size_t kHeaderBytes = 1 + 8 + 4 + 4 * 4;
  std::vector<uint8_t> encode() const;
  static PosterSegments decode(std::span<const uint8_t> message);
  bool operator==(const PosterSegments&) const = default;
};

// Sent by the master to every compute rank between frames: load your share again with this field
// (the live service switches fields); each answers with a new DataSummary.
struct DataRequest {
  std::string field;

  std::vector<uint8_t> encode() const;
  static DataRequest decode(std::span<const uint8_t> message);
  bool operator==(const DataRequest&) const = default;
};

// What a compute rank loaded (sent once, before the first frame, and after every DataRequest): the master
// needs the bounds to frame the camera and the field's range to resolve a relative transfer function.
struct DataSummary {
  int32_t rank = 0;
  uint64_t cells = 0;
  uint64_t partitions = 0;
  uint64_t memory_bytes = 0;  // bytes of the loaded partitions
  double load_seconds = 0;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // bounds (lo > hi: nothing loaded)
  double smin = 0, smax = 0;                    // finite field range (smin > smax: no finite value)
  static constexpr size_t kBytes = 1 + 4 + 8 * 3 + 8 + 8 * 6 + 8 * 2;
  std::vector<uint8_t> encode() const;
  static DataSummary decode(std::span<const uint8_t> message);
};

}  // namespace tessera
