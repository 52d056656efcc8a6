// Encoding of the control messages (docs/PROTOCOL.md, "Control messages").
#include "common/protocol/control_messages.h"

#include <string>

#include "common/base/error.h"
#include "common/protocol/wire.h"

namespace tessera {

namespace {

WireWriter start(MessageKind kind, size_t bytes) {
  WireWriter w;
  w.bytes().reserve(bytes);
  w.u8(uint8_t(kind));
  return w;
}

WireReader open(std::span<const uint8_t> message, MessageKind kind) {
  WireReader r(message, messageKindName(kind));
  readKind(r, kind);
  return r;
}

[[noreturn]] void invalid(MessageKind kind, const std::string& what) {
  throw RuntimeError(std::string("malformed ") + messageKindName(kind) + " message: " + what);
}

void putSeconds(WireWriter& w, const StageSeconds& s) {
  for (double v : {s.load, s.generate, s.project, s.encode, s.send, s.composite, s.resolve, s.present})
    w.f64(v);
}

StageSeconds getSeconds(WireReader& r) {
  StageSeconds s;
  for (double* v :
       {&s.load, &s.generate, &s.project, &s.encode, &s.send, &s.composite, &s.resolve, &s.present}) {
    *v = r.f64();
    // A stage time is a measured duration: NaN or a negative value means a broken timer on the sender.
    if (!(*v >= 0))
      invalid(MessageKind::FrameStats, "stage time " + std::to_string(*v) + " s, expected >= 0");
  }
  return s;
}

bool validSeconds(const StageSeconds& s) {
  for (double v : {s.load, s.generate, s.project, s.encode, s.send, s.composite, s.resolve, s.present})
    if (!(v >= 0)) return false;
  return true;
}

// The header PosterRows, PreviewRows and PosterSegments share: frame, tile and the rectangle of the
// canvas the rows cover (x, y0, width, rows), checked on reading.
template <class M>
void writeTileRect(WireWriter& w, const M& m) {
  w.u64(m.frame_id);
  w.u32(m.tile);
  w.i32(m.x);
  w.i32(m.y0);
  w.i32(m.width);
  w.i32(m.rows);
}
template <class M>
void readTileRect(WireReader& r, MessageKind kind, M& m) {
  m.frame_id = r.u64();
  m.tile = r.u32();
  m.x = r.i32();
  m.y0 = r.i32();
  m.width = r.i32();
  m.rows = r.i32();
  if (m.x < 0 || m.y0 < 0 || m.width < 1 || m.rows < 1)
    invalid(kind, "rectangle at (" + std::to_string(m.x) + ", " + std::to_string(m.y0) + ") of " +
                      std::to_string(m.width) + " x " + std::to_string(m.rows) +
                      " pixels, expected x, y0 >= 0 and width, rows >= 1");
}

}  // namespace

std::vector<uint8_t> EndOfRepetition::encode() const {
  WireWriter w = start(MessageKind::EndOfRepetition, kBytes);
  w.u64(frame_id);
  w.u32(repetition);
  w.i32(compute_rank);
  w.u64(particles);
  return w.take();
}

EndOfRepetition EndOfRepetition::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::EndOfRepetition);
  EndOfRepetition m;
  m.frame_id = r.u64();
  m.repetition = r.u32();
  m.compute_rank = r.i32();
  m.particles = r.u64();
  r.expectEnd();
  if (m.compute_rank < 0)
    invalid(MessageKind::EndOfRepetition, "compute rank " + std::to_string(m.compute_rank));
  return m;
}

std::vector<uint8_t> RepetitionResolved::encode() const {
  WireWriter w = start(MessageKind::RepetitionResolved, kBytes);
  w.u64(frame_id);
  w.u32(repetition);
  return w.take();
}

RepetitionResolved RepetitionResolved::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::RepetitionResolved);
  RepetitionResolved m;
  m.frame_id = r.u64();
  m.repetition = r.u32();
  r.expectEnd();
  return m;
}

std::vector<uint8_t> TileDone::encode() const {
  WireWriter w = start(MessageKind::TileDone, kBytes);
  w.u64(frame_id);
  w.i32(display_rank);
  w.u32(tiles);
  return w.take();
}

TileDone TileDone::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::TileDone);
  TileDone m;
  m.frame_id = r.u64();
  m.display_rank = r.i32();
  m.tiles = r.u32();
  r.expectEnd();
  if (m.display_rank < 0) invalid(MessageKind::TileDone, "display rank " + std::to_string(m.display_rank));
  return m;
}

std::vector<uint8_t> Swap::encode() const {
  WireWriter w = start(MessageKind::Swap, kBytes);
  w.u64(frame_id);
  return w.take();
}

Swap Swap::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::Swap);
  Swap m;
  m.frame_id = r.u64();
  r.expectEnd();
  return m;
}

std::vector<uint8_t> FrameStats::encode() const {
  TESSERA_CHECK(validSeconds(seconds));
  WireWriter w = start(MessageKind::FrameStats, kBytes);
  w.u64(frame_id);
  w.i32(rank);
  w.u8(uint8_t(role));
  putSeconds(w, seconds);
  w.u64(particles);
  w.u64(active_subpixels);
  w.u64(bytes_sent);
  w.u64(bytes_received);
  w.u64(peak_rss_bytes);
  w.f64(presented_at);
  w.f64(noise_sum_squared);
  w.u64(noise_samples);
  for (uint64_t v : {cells, cells_culled, cells_empty, partitions_culled, cells_clamped, cells_extreme})
    w.u64(v);
  w.u32(level_unclamped);
  w.f64(expected_particles);
  w.f64(expected_particles_clamped);
  return w.take();
}

FrameStats FrameStats::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::FrameStats);
  FrameStats m;
  m.frame_id = r.u64();
  m.rank = r.i32();
  const uint8_t role = r.u8();
  if (role > uint8_t(RankRole::Compute))
    invalid(MessageKind::FrameStats,
            "role byte " + std::to_string(role) + ", expected 0 (master), 1 (display) or 2 (compute)");
  m.role = RankRole(role);
  m.seconds = getSeconds(r);
  m.particles = r.u64();
  m.active_subpixels = r.u64();
  m.bytes_sent = r.u64();
  m.bytes_received = r.u64();
  m.peak_rss_bytes = r.u64();
  m.presented_at = r.f64();
  m.noise_sum_squared = r.f64();
  m.noise_samples = r.u64();
  for (uint64_t* v :
       {&m.cells, &m.cells_culled, &m.cells_empty, &m.partitions_culled, &m.cells_clamped, &m.cells_extreme})
    *v = r.u64();
  m.level_unclamped = r.u32();
  m.expected_particles = r.f64();
  m.expected_particles_clamped = r.f64();
  r.expectEnd();
  if (!(m.noise_sum_squared >= 0))
    invalid(MessageKind::FrameStats, "noise sum " + std::to_string(m.noise_sum_squared) + ", expected >= 0");
  if (m.rank < 0) invalid(MessageKind::FrameStats, "rank " + std::to_string(m.rank));
  if (!(m.presented_at >= 0))
    invalid(MessageKind::FrameStats, "presentation time " + std::to_string(m.presented_at));
  return m;
}

std::vector<uint8_t> PosterRequest::encode() const {
  TESSERA_CHECK(0 <= y0 && y0 <= y1);
  WireWriter w = start(MessageKind::PosterRequest, kBytes);
  w.u64(frame_id);
  w.i32(y0);
  w.i32(y1);
  return w.take();
}

PosterRequest PosterRequest::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::PosterRequest);
  PosterRequest m;
  m.frame_id = r.u64();
  m.y0 = r.i32();
  m.y1 = r.i32();
  r.expectEnd();
  if (!(0 <= m.y0 && m.y0 <= m.y1))
    invalid(MessageKind::PosterRequest,
            "rows [" + std::to_string(m.y0) + ", " + std::to_string(m.y1) + "), expected 0 <= y0 <= y1");
  return m;
}

std::vector<uint8_t> PosterRows::encode() const {
  TESSERA_CHECK(x >= 0 && y0 >= 0 && width >= 1 && rows >= 1);
  TESSERA_CHECK_EQ(rgb.size(), size_t(width) * size_t(rows) * 3);
  WireWriter w =
      start(preview ? MessageKind::PreviewRows : MessageKind::PosterRows, kHeaderBytes + rgb.size());
  writeTileRect(w, *this);
  w.raw(rgb.data(), rgb.size());
  return w.take();
}

PosterRows PosterRows::decode(std::span<const uint8_t> message, MessageKind kind) {
  TESSERA_CHECK(kind == MessageKind::PosterRows || kind == MessageKind::PreviewRows);
  WireReader r = open(message, kind);
  PosterRows m;
  m.preview = kind == MessageKind::PreviewRows;
  readTileRect(r, kind, m);
  // Both factors are < 2^31, so the product fits in 64 bits.
  const uint64_t n = uint64_t(m.width) * uint64_t(m.rows) * 3;
  if (n != r.remaining())
    invalid(kind, std::to_string(m.width) + " x " + std::to_string(m.rows) + " pixels need " +
                      std::to_string(n) + " bytes of RGB, the message has " + std::to_string(r.remaining()));
  const uint8_t* p = r.raw(size_t(n));
  m.rgb.assign(p, p + n);
  r.expectEnd();
  return m;
}

}  // namespace tessera

namespace tessera {

std::vector<uint8_t> DataSummary::encode() const {
  WireWriter w = start(MessageKind::DataSummary, kBytes);
  w.i32(rank);
  w.u64(cells);
  w.u64(partitions);
  w.u64(memory_bytes);
  w.f64(load_seconds);
  for (double v : lo) w.f64(v);
  for (double v : hi) w.f64(v);
  w.f64(smin);
  w.f64(smax);
  return w.take();
}

DataSummary DataSummary::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::DataSummary);
  DataSummary m;
  m.rank = r.i32();
  m.cells = r.u64();
  m.partitions = r.u64();
  m.memory_bytes = r.u64();
  m.load_seconds = r.f64();
  for (double& v : m.lo) v = r.f64();
  for (double& v : m.hi) v = r.f64();
  m.smin = r.f64();
  m.smax = r.f64();
  r.expectEnd();
  if (m.rank < 0) invalid(MessageKind::DataSummary, "rank " + std::to_string(m.rank));
  return m;
}

std::vector<uint8_t> DataRequest::encode() const {
  TESSERA_CHECK(!field.empty());
  WireWriter w = start(MessageKind::DataRequest, 1 + 4 + field.size());
  w.str(field);
  return w.take();
}

DataRequest DataRequest::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::DataRequest);
  DataRequest m;
  m.field = r.str();
  r.expectEnd();
  if (m.field.empty()) invalid(MessageKind::DataRequest, "empty field name");
  return m;
}

std::vector<uint8_t> KeyPress::encode() const {
  TESSERA_CHECK(uint8_t(key) < kUiKeyCount);
  WireWriter w = start(MessageKind::KeyPress, kBytes);
  w.u8(uint8_t(key));
  return w.take();
}

KeyPress KeyPress::decode(std::span<const uint8_t> message) {
  WireReader r = open(message, MessageKind::KeyPress);
  const uint8_t key = r.u8();
  r.expectEnd();
  if (key >= kUiKeyCount)
    invalid(MessageKind::KeyPress,
            "key " + std::to_string(key) + ", expected 0 to " + std::to_string(kUiKeyCount - 1));
  return KeyPress{UiKey(key)};
}

std::vector<uint8_t> PosterSegments::encode() const {
  TESSERA_CHECK(x >= 0 && y0 >= 0 && width >= 1 && rows >= 1);
  TESSERA_CHECK(sizes.size() == size_t(rows) && adlers.size() == size_t(rows));
  uint64_t total = 0;
  for (uint32_t n : sizes) total += n;
  TESSERA_CHECK_EQ(total, uint64_t(data.size()));
  WireWriter w = start(MessageKind::PosterSegments, kHeaderBytes + 8 * size_t(rows) + data.size());
  writeTileRect(w, *this);
  for (int i = 0; i < rows; ++i) w.u32(sizes[size_t(i)]), w.u32(adlers[size_t(i)]);
  w.raw(data.data(), data.size());
  return w.take();
}

PosterSegments PosterSegments::decode(std::span<const uint8_t> message) {
  constexpr MessageKind kind = MessageKind::PosterSegments;
  WireReader r = open(message, kind);
  PosterSegments m;
  readTileRect(r, kind, m);
  if (uint64_t(m.rows) * 8 > r.remaining())
    invalid(kind, std::to_string(m.rows) + " rows need " + std::to_string(uint64_t(m.rows) * 8) +
                      " bytes of sizes, the message has " + std::to_string(r.remaining()));
  uint64_t total = 0;
  for (int i = 0; i < m.rows; ++i) {
    m.sizes.push_back(r.u32());
    m.adlers.push_back(r.u32());
    total += m.sizes.back();
  }
  if (total != r.remaining())
    invalid(kind, "the rows' segments add up to " + std::to_string(total) + " bytes, the message has " +
                      std::to_string(r.remaining()));
  const uint8_t* p = r.raw(size_t(total));
  m.data.assign(p, p + total);
  r.expectEnd();
  return m;
}

}  // namespace tessera
