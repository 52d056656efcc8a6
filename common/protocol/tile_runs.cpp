// Run-length encoding of a tile's active sub-pixels and its depth-merge at the display
// (docs/PROTOCOL.md, "Tile runs").
#include "common/protocol/tile_runs.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>

#include "common/base/error.h"
#include "common/protocol/wire.h"

namespace tessera {

// The sub-pixel payload is copied as the in-memory Subpixel array: that is the wire layout only on a
// little-endian host with an unpadded {f32, u32} struct (WireWriter makes the same assumption).
static_assert(std::endian::native == std::endian::little, "the wire format is little-endian");
static_assert(sizeof(Subpixel) == kSubpixelBytes && offsetof(Subpixel, depth) == 0 &&
              offsetof(Subpixel, rgb) == 4);

namespace {

constexpr const char* kWhat = messageKindName(MessageKind::TileRuns);

void put32(uint8_t* p, uint32_t v) {
  std::memcpy(p, &v, 4);
}
void put64(uint8_t* p, uint64_t v) {
  std::memcpy(p, &v, 8);
}

// Calls on(index, subpixel, starts_run, starts_message) for every active sub-pixel in row-major order.
// A run starts where the index is not the previous one plus 1, at the start of a row (runs never wrap)
// and at the start of a message (every `max_subpixels` sub-pixels). The encoder scans twice with it:
// once to count, once to write into messages allocated at their exact size.
template <class F>
void scanRuns(const SubpixelBuffer& buffer, uint32_t max_subpixels, F&& on) {
  const uint64_t width = uint64_t(buffer.width());
  uint64_t next = ~uint64_t(0);  // the index that would continue the open run
  uint32_t in_message = max_subpixels;
  buffer.forEachActiveRowMajor([&](int64_t x, int64_t y, const Subpixel& s) {
    const uint64_t index = uint64_t(y) * width + uint64_t(x);
    const bool starts_message = in_message == max_subpixels;
    if (starts_message) in_message = 0;
    ++in_message;
    on(index, s, starts_message || x == 0 || index != next, starts_message);
    next = index + 1;
  });
}

// Splits run starts into local (x, y), dividing only when the row changes: runs come in increasing
// order, usually several per row, and a 64-bit division costs more than the rest of a short run.
class RowLocator {
 public:
  explicit RowLocator(uint64_t width) : width_(width) {}
  void locate(uint64_t start, uint64_t& x, uint64_t& y) {
    if (start - row_begin_ >= width_) {  // also when start < row_begin_ (unsigned wrap)
      y_ = start / width_;
      row_begin_ = y_ * width_;
    }
    x = start - row_begin_;
    y = y_;
  }

 private:
  uint64_t width_, row_begin_ = 0, y_ = 0;
};

void writeHeader(uint8_t* p, uint64_t frame_id, uint32_t repetition, uint32_t tile, uint32_t runs,
                 uint32_t subpixels) {
  p[0] = uint8_t(MessageKind::TileRuns);
  put64(p + 1, frame_id);
  put32(p + 9, repetition);
  put32(p + 13, tile);
  put32(p + 17, runs);
  put32(p + 21, subpixels);
}
static_assert(kTileRunsHeaderBytes == 25);

TileRunsHeader readHeader(WireReader& r) {
  readKind(r, MessageKind::TileRuns);
  TileRunsHeader h;
  h.frame_id = r.u64();
  h.repetition = r.u32();
  h.tile = r.u32();
  h.runs = r.u32();
  h.subpixels = r.u32();
  return h;
}

[[noreturn]] void fail(const TileRunsHeader& h, const std::string& what) {
  throw RuntimeError(std::string("malformed ") + kWhat + " message (frame " + std::to_string(h.frame_id) +
                     ", repetition " + std::to_string(h.repetition) + ", tile " + std::to_string(h.tile) +
                     "): " + what);
}

}  // namespace

std::vector<std::vector<uint8_t>> encodeTileRuns(const SubpixelBuffer& buffer, uint64_t frame_id,
                                                 uint32_t repetition, uint32_t tile, uint32_t max_subpixels) {
  TESSERA_CHECK(max_subpixels >= 1);
  // Pass 1: runs and sub-pixels per message. Counting first costs one more scan of the active blocks
  // but no intermediate copies: each message is allocated once at its exact size (fresh memory is
  // expensive, page faults dominated a collect-then-serialize encoder).
  struct Counts {
    uint32_t runs = 0, subpixels = 0;
  };
  std::vector<Counts> counts;
  scanRuns(buffer, max_subpixels, [&](uint64_t, const Subpixel&, bool starts_run, bool starts_message) {
    if (starts_message) counts.emplace_back();
    counts.back().runs += starts_run;
    ++counts.back().subpixels;
  });

  // Pass 2: write. A run's length is written when the next run, the next message or the scan starts.
  std::vector<std::vector<uint8_t>> messages;
  messages.reserve(counts.size());
  uint8_t* run_at = nullptr;  // the open run's record
  uint8_t* subpixel_at = nullptr;
  uint32_t run_length = 0;
  const auto closeRun = [&] {
    if (run_at) {
      put32(run_at + 8, run_length);
      run_at += kRunBytes;
    }
  };
  scanRuns(buffer, max_subpixels,
           [&](uint64_t index, const Subpixel& s, bool starts_run, bool starts_message) {
             if (starts_run) closeRun();
             if (starts_message) {
               const Counts& c = counts[messages.size()];
               auto& m = messages.emplace_back(kTileRunsHeaderBytes + size_t(c.runs) * kRunBytes +
                                               size_t(c.subpixels) * kSubpixelBytes);
               writeHeader(m.data(), frame_id, repetition, tile, c.runs, c.subpixels);
               run_at = m.data() + kTileRunsHeaderBytes;
               subpixel_at = run_at + size_t(c.runs) * kRunBytes;
             }
             if (starts_run) {
               put64(run_at, index);
               run_length = 0;
             }
             ++run_length;
             std::memcpy(subpixel_at, &s, kSubpixelBytes);
             subpixel_at += kSubpixelBytes;
           });
  closeRun();
  return messages;
}

TileRunsHeader peekTileRunsHeader(std::span<const uint8_t> message) {
  WireReader r(message, kWhat);
  return readHeader(r);
}

uint64_t mergeTileRuns(std::span<const uint8_t> message, SubpixelBuffer& buffer) {
  WireReader r(message, kWhat);
  const TileRunsHeader h = readHeader(r);
  // 64-bit arithmetic: the counts are u32, so neither product can overflow.
  const uint64_t expected =
      kTileRunsHeaderBytes + uint64_t(h.runs) * kRunBytes + uint64_t(h.subpixels) * kSubpixelBytes;
  if (message.size() != expected)
    fail(h, std::to_string(h.runs) + " runs and " + std::to_string(h.subpixels) + " sub-pixels need " +
                std::to_string(expected) + " bytes, the message has " + std::to_string(message.size()));
  if (h.runs > h.subpixels)
    fail(h, std::to_string(h.runs) + " runs for " + std::to_string(h.subpixels) + " sub-pixels");

  // Check everything before merging anything, so a rejected message leaves the buffer unchanged.
  const uint64_t width = uint64_t(buffer.width()), height = uint64_t(buffer.height());
  const uint8_t* run_bytes = r.raw(size_t(h.runs) * kRunBytes);
  const uint8_t* subpixel_bytes = r.raw(size_t(h.subpixels) * kSubpixelBytes);
  r.expectEnd();
  uint64_t total = 0;
  RowLocator check_rows(width);
  for (uint32_t i = 0; i < h.runs; ++i) {
    uint64_t start, x, y;
    uint32_t length;
    std::memcpy(&start, run_bytes + size_t(i) * kRunBytes, 8);
    std::memcpy(&length, run_bytes + size_t(i) * kRunBytes + 8, 4);
    if (length == 0) fail(h, "run " + std::to_string(i) + " has length 0");
    check_rows.locate(start, x, y);
    if (y >= height || x + length > width)
      fail(h, "run " + std::to_string(i) + " (start " + std::to_string(start) + ", length " +
                  std::to_string(length) + ") is outside the " + std::to_string(width) + " x " +
                  std::to_string(height) + " sub-pixel buffer or wraps a row");
    total += length;
  }
  if (total != h.subpixels)
    fail(h, "run lengths sum to " + std::to_string(total) + ", the header says " +
                std::to_string(h.subpixels) + " sub-pixels");
  for (uint32_t i = 0; i < h.subpixels; ++i) {
    float depth;
    std::memcpy(&depth, subpixel_bytes + size_t(i) * kSubpixelBytes, 4);
    // A sender only has finite depths (the empty marker is +inf and never sent; NaN never wins a test).
    if (!std::isfinite(depth)) fail(h, "sub-pixel " + std::to_string(i) + " has a non-finite depth");
  }

  // Merge: each run is one row segment; its sub-pixels are copied in block-sized pieces to an aligned
  // array (the wire bytes are unaligned) and depth-tested with one block lookup per piece.
  const uint8_t* sp = subpixel_bytes;
  RowLocator rows(width);
  for (uint32_t i = 0; i < h.runs; ++i) {
    uint64_t start, x, y;
    uint32_t length;
    std::memcpy(&start, run_bytes + size_t(i) * kRunBytes, 8);
    std::memcpy(&length, run_bytes + size_t(i) * kRunBytes + 8, 4);
    rows.locate(start, x, y);
    for (uint32_t done = 0; done < length;) {
      Subpixel piece[SubpixelBuffer::kBlock];
      const uint32_t n = std::min<uint32_t>(length - done, SubpixelBuffer::kBlock);
      std::memcpy(piece, sp, size_t(n) * kSubpixelBytes);
      buffer.mergeRow(int64_t(x), int64_t(y), piece, n);
      sp += size_t(n) * kSubpixelBytes;
      x += n;
      done += n;
    }
  }
  return h.subpixels;
}

}  // namespace tessera
