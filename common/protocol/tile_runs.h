// The run-length encoding of active sub-pixels (paper section 4.2 C), per tile and repetition, as sent
// from a compute rank to the display rank that owns the tile (docs/PROTOCOL.md, "Tile runs").
//
// Layout (little-endian, no padding): header {kind u8 = MessageKind::TileRuns, frame_id u64,
// repetition u32, tile u32, runs u32, subpixels u32}, then `runs` x {start u64 (row-major index
// y * width + x in the tile's sub-pixel rectangle), length u32}, then `subpixels` x {depth f32, rgb u32}
// in run order. A run covers consecutive sub-pixels of one row: it never wraps to the next row, so a
// receiver can merge it as one row segment. Runs are sent in increasing start order, are maximal
// within a message and have length >= 1; their lengths sum to `subpixels`.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/model/subpixel_buffer.h"
#include "common/protocol/message_kind.h"

namespace tessera {

struct TileRunsHeader {
  uint64_t frame_id = 0;
  uint32_t repetition = 0;
  uint32_t tile = 0;
  uint32_t runs = 0;
  uint32_t subpixels = 0;
};

inline constexpr size_t kTileRunsHeaderBytes = 1 + 8 + 4 * 4;
inline constexpr size_t kRunBytes = 8 + 4;
inline constexpr size_t kSubpixelBytes = 4 + 4;

// Upper bound on one encoded message carrying `active` sub-pixels: every run of length 1 (a checkerboard
// reaches it). When a tile is split by `max_subpixels`, the bound holds for each message with its own count.
inline constexpr size_t worstCaseEncodedBytes(uint64_t active) {
  return kTileRunsHeaderBytes + active * (kRunBytes + kSubpixelBytes);
}

// Encodes every active sub-pixel of `buffer` (one tile's buffer: indices are relative to its rectangle),
// scanning rows top to bottom, left to right, visiting only allocated blocks. Returns an empty vector if
// nothing is active (no payload is sent). `max_subpixels` (>= 1) splits very large tiles into several
// messages (each a valid message on its own, carrying at most that many sub-pixels; a run may be split
// across two messages).
std::vector<std::vector<uint8_t>> encodeTileRuns(const SubpixelBuffer& buffer, uint64_t frame_id,
                                                 uint32_t repetition, uint32_t tile,
                                                 uint32_t max_subpixels = 1u << 22);

// Reads the header only (checks the kind byte and that the message holds a whole header).
TileRunsHeader peekTileRunsHeader(std::span<const uint8_t> message);

// Depth-merges a message into `buffer` (the tile's buffer at the display) with the depth test of
// SubpixelBuffer::splat, so messages may be merged in any order. Throws RuntimeError for a malformed
// message (wrong kind, counts that do not match its size, zero-length runs, lengths that do not sum to
// the sub-pixel count, non-finite depths) or runs outside the buffer; the whole message is checked
// before anything is merged, so a rejected message leaves `buffer` unchanged. Returns the number of
// sub-pixels merged.
uint64_t mergeTileRuns(std::span<const uint8_t> message, SubpixelBuffer& buffer);

}  // namespace tessera
