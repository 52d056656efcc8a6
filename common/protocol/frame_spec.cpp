// Encoding of the frame spec broadcast (docs/PROTOCOL.md, "Frame spec"). Doubles travel as their
// 8 bytes, so every rank sees bit-identical camera and transfer-function values: the determinism
// of the distributed render depends on it.
#include "common/protocol/frame_spec.h"

#include <string>

#include "common/base/error.h"
#include "common/protocol/message_kind.h"
#include "common/protocol/wire.h"

namespace tessera {

namespace {

constexpr const char* kWhat = "frame spec";
constexpr size_t kColorPointBytes = 4 * 8;
constexpr size_t kOpacityPointBytes = 2 * 8;

void putVec(WireWriter& w, const glm::dvec3& v) {
  w.f64(v.x);
  w.f64(v.y);
  w.f64(v.z);
}

glm::dvec3 getVec(WireReader& r) {
  const double x = r.f64(), y = r.f64(), z = r.f64();
  return {x, y, z};
}

bool getBool(WireReader& r, const char* field) {
  const size_t at = r.offset();
  const uint8_t b = r.u8();
  if (b > 1)
    throw RuntimeError(std::string("malformed ") + kWhat + " message: " + field + " at offset " +
                       std::to_string(at) + " is " + std::to_string(b) + ", expected 0 or 1");
  return b == 1;
}

// A point count, checked against the bytes left before anything is allocated for it.
uint32_t getCount(WireReader& r, size_t bytes_per_item, const char* field) {
  const size_t at = r.offset();
  const uint32_t n = r.u32();
  if (uint64_t(n) * bytes_per_item > r.remaining())
    throw RuntimeError(std::string("malformed ") + kWhat + " message: " + field + " at offset " +
                       std::to_string(at) + " is " + std::to_string(n) + ", but only " +
                       std::to_string(r.remaining()) + " bytes follow");
  return n;
}

int32_t getAtLeastOne(WireReader& r, const char* field) {
  const size_t at = r.offset();
  const int32_t v = r.i32();
  if (v < 1)
    throw RuntimeError(std::string("malformed ") + kWhat + " message: " + field + " at offset " +
                       std::to_string(at) + " is " + std::to_string(v) + ", expected at least 1");
  return v;
}

}  // namespace

std::vector<uint8_t> encodeFrameSpec(const FrameSpec& spec) {
  // The decoder rejects these, so a bad spec fails at the master instead of on every other rank.
  TESSERA_CHECK_LE(1, spec.level);
  TESSERA_CHECK_LE(spec.accumulate ? 0 : 1, spec.repetitions);
  TESSERA_CHECK_LE(0, spec.first_repetition);
  TESSERA_CHECK(spec.preview_scale >= 0 && spec.preview_scale <= 1);
  WireWriter w;
  w.u8(uint8_t(MessageKind::FrameSpec));
  w.u64(spec.frame_id);
  w.u8(spec.quit ? 1 : 0);

  const Camera& c = spec.camera;
  putVec(w, c.eye);
  putVec(w, c.center);
  putVec(w, c.up);
  w.f64(c.fovy_deg);
  w.u8(c.orthographic ? 1 : 0);
  w.f64(c.ortho_height);
  w.f64(c.near_dist);

  const TransferFunction& tf = spec.tf;
  w.str(tf.name);
  w.u8(tf.relative ? 1 : 0);
  w.f64(tf.dt);
  w.u8(tf.background ? 1 : 0);
  if (tf.background) putVec(w, *tf.background);
  w.u32(uint32_t(tf.color.size()));
  for (const TfColorPoint& p : tf.color) {
    w.f64(p.s);
    putVec(w, p.rgb);
  }
  w.u32(uint32_t(tf.opacity.size()));
  for (const TfOpacityPoint& p : tf.opacity) {
    w.f64(p.s);
    w.f64(p.alpha);
  }

  w.str(spec.field);
  w.i32(spec.level);
  w.i32(spec.repetitions);
  w.i32(spec.first_repetition);
  w.u8(spec.accumulate ? 1 : 0);
  w.u64(spec.seed);
  w.f64(spec.dt);
  putVec(w, spec.background);
  w.str(spec.tiles_dir);
  w.f64(spec.preview_scale);
  w.u8(spec.track_noise ? 1 : 0);
  w.u8(spec.count == CountMode::Paper ? 1 : 0);
  return w.take();
}

FrameSpec decodeFrameSpec(std::span<const uint8_t> bytes) {
  WireReader r(bytes, kWhat);
  readKind(r, MessageKind::FrameSpec);
  FrameSpec spec;
  spec.frame_id = r.u64();
  spec.quit = getBool(r, "quit flag");

  Camera& c = spec.camera;
  c.eye = getVec(r);
  c.center = getVec(r);
  c.up = getVec(r);
  c.fovy_deg = r.f64();
  c.orthographic = getBool(r, "orthographic flag");
  c.ortho_height = r.f64();
  c.near_dist = r.f64();

  TransferFunction& tf = spec.tf;
  tf.name = r.str();
  tf.relative = getBool(r, "transfer-function relative flag");
  tf.dt = r.f64();
  if (getBool(r, "transfer-function background flag")) tf.background = getVec(r);
  const uint32_t colors = getCount(r, kColorPointBytes, "colour point count");
  tf.color.resize(colors);
  for (TfColorPoint& p : tf.color) {
    p.s = r.f64();
    p.rgb = getVec(r);
  }
  const uint32_t opacities = getCount(r, kOpacityPointBytes, "opacity point count");
  tf.opacity.resize(opacities);
  for (TfOpacityPoint& p : tf.opacity) {
    p.s = r.f64();
    p.alpha = r.f64();
  }

  spec.field = r.str();
  spec.level = getAtLeastOne(r, "sub-pixel level");
  const size_t repetitions_at = r.offset();
  spec.repetitions = r.i32();
  spec.first_repetition = r.i32();
  spec.accumulate = getBool(r, "accumulate flag");
  if (spec.repetitions < (spec.accumulate ? 0 : 1) || spec.first_repetition < 0)
    throw RuntimeError(std::string("malformed ") + kWhat + " message: repetition count at offset " +
                       std::to_string(repetitions_at) + " is " + std::to_string(spec.repetitions) +
                       " from repetition " + std::to_string(spec.first_repetition) +
                       (spec.accumulate ? ", expected at least 0 from 0" : ", expected at least 1 from 0"));
  spec.seed = r.u64();
  spec.dt = r.f64();
  spec.background = getVec(r);
  spec.tiles_dir = r.str();
  const size_t scale_at = r.offset();
  spec.preview_scale = r.f64();
  if (!(spec.preview_scale >= 0 && spec.preview_scale <= 1))
    throw RuntimeError(std::string("malformed ") + kWhat + " message: preview scale at offset " +
                       std::to_string(scale_at) + " is " + std::to_string(spec.preview_scale) +
                       ", expected a number in [0, 1]");
  spec.track_noise = getBool(r, "noise flag");
  spec.count = getBool(r, "count mode") ? CountMode::Paper : CountMode::Poisson;
  r.expectEnd();
  return spec;
}

void sendFrameSpec(Communicator& comm, const FrameSpec& spec) {
  const std::vector<uint8_t> bytes = encodeFrameSpec(spec);
  for (int r = 0; r < comm.size(); ++r)
    if (r != comm.rank()) comm.send(r, kTagFrame, bytes);
}

FrameSpec receiveFrameSpec(Communicator& comm, double timeout_s) {
  const Message m = receiveOrThrow(comm, kTagFrame, timeout_s, "the next frame spec from the master");
  return decodeFrameSpec(m.payload);
}

}  // namespace tessera
