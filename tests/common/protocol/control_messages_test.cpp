// The control messages of the frame protocol: round trips, the byte layout, and rejection of truncated,
// padded, mislabelled and impossible messages (common/control_messages.cpp).
#include "common/protocol/control_messages.h"
#include "common/protocol/frame_spec.h"

#include <cmath>

#include "support/catch.h"

#include <limits>
#include <string>

using namespace tessera;

namespace {

EndOfRepetition sampleEnd() {
  return {0xfffffffffffffffeull, 9999, 12345, 1ull << 40};
}
TileDone sampleDone() {
  return {42, 3, 16};
}
Swap sampleSwap() {
  return {0x0102030405060708ull};
}
FrameStats sampleStats() {
  FrameStats s;
  s.frame_id = 17;
  s.rank = 5;
  s.role = RankRole::Display;
  s.seconds = {0.5, 1.0 / 3.0, 2e-9, 0, 1e3, 0.125, 7.25, 1e-300};
  s.particles = 123456789012ull;
  s.active_subpixels = 1ull << 33;
  s.bytes_sent = 99;
  s.bytes_received = std::numeric_limits<uint64_t>::max();
  s.peak_rss_bytes = 123456789012ull;
  s.presented_at = 1765766400.123456;
  s.noise_sum_squared = 1234.5;
  s.noise_samples = 3 * 1920 * 1080;
  s.cells = 10000000;
  s.cells_culled = 3;
  s.cells_empty = 4;
  s.partitions_culled = 5;
  s.cells_clamped = 6;
  s.cells_extreme = 7;
  s.level_unclamped = 9;
  s.expected_particles = 1.5e9;
  s.expected_particles_clamped = 2.25e7;
  return s;
}
PosterRequest sampleRequest() {
  return {8, 1024, 1088};
}
PosterRows sampleRows() {
  PosterRows r;
  r.frame_id = 8;
  r.tile = 6;
  r.x = 3840;
  r.y0 = 1024;
  r.width = 5;
  r.rows = 3;
  for (int i = 0; i < 5 * 3 * 3; ++i) r.rgb.push_back(uint8_t(i * 17));
  return r;
}

// Checks round trip, kind byte, every truncation and a trailing byte for one message.
template <class M>
void checkWireContract(const M& m, MessageKind kind) {
  const std::vector<uint8_t> bytes = m.encode();
  REQUIRE(!bytes.empty());
  CHECK(bytes[0] == uint8_t(kind));
  CHECK(peekMessageKind(bytes) == kind);
  CHECK(M::decode(bytes) == m);
  const std::string name = messageKindName(kind);
  for (size_t n = 0; n < bytes.size(); ++n) {
    INFO(name << " prefix of " << n << " bytes");
    CHECK_THROWS_WITH(M::decode(std::span<const uint8_t>(bytes.data(), n)),
                      Catch::Contains("malformed " + name + " message"));
  }
  auto padded = bytes;
  padded.push_back(0);
  CHECK_THROWS_WITH(M::decode(padded), Catch::Contains("malformed " + name + " message"));
  auto relabelled = bytes;
  relabelled[0] = uint8_t(kind == MessageKind::TileRuns ? MessageKind::Swap : MessageKind::TileRuns);
  CHECK_THROWS_WITH(M::decode(relabelled), Catch::Contains(name) && Catch::Contains("kind byte"));
}

}  // namespace

TEST_CASE("Every control message round-trips and rejects truncated, padded and relabelled bytes") {
  SECTION("end of repetition") {
    checkWireContract(sampleEnd(), MessageKind::EndOfRepetition);
  }
  SECTION("repetition resolved") {
    checkWireContract(RepetitionResolved{0x0102030405060708ull, 77}, MessageKind::RepetitionResolved);
  }
  SECTION("tile done") {
    checkWireContract(sampleDone(), MessageKind::TileDone);
  }
  SECTION("swap") {
    checkWireContract(sampleSwap(), MessageKind::Swap);
  }
  SECTION("frame stats, every role") {
    for (const RankRole role : {RankRole::Master, RankRole::Display, RankRole::Compute}) {
      FrameStats s = sampleStats();
      s.role = role;
      checkWireContract(s, MessageKind::FrameStats);
    }
  }
  SECTION("poster request") {
    checkWireContract(sampleRequest(), MessageKind::PosterRequest);
  }
  SECTION("poster rows") {
    checkWireContract(sampleRows(), MessageKind::PosterRows);
  }
  SECTION("preview rows") {
    PosterRows p = sampleRows();
    p.preview = true;
    const auto bytes = p.encode();
    CHECK(peekMessageKind(bytes) == MessageKind::PreviewRows);
    CHECK(PosterRows::decode(bytes, MessageKind::PreviewRows) == p);
    for (size_t n = 0; n < bytes.size(); ++n)
      CHECK_THROWS_WITH(
          PosterRows::decode(std::span<const uint8_t>(bytes.data(), n), MessageKind::PreviewRows),
          Catch::Contains("malformed preview-rows message"));
    // A preview is not a poster strip, and the other way round.
    CHECK_THROWS_WITH(PosterRows::decode(bytes), Catch::Contains("kind byte is 11 (preview-rows)"));
    CHECK_THROWS_WITH(PosterRows::decode(sampleRows().encode(), MessageKind::PreviewRows),
                      Catch::Contains("kind byte is 6 (poster-rows)"));
  }
  SECTION("poster segments") {
    PosterSegments s;
    s.frame_id = 4;
    s.tile = 7;
    s.x = 40;
    s.y0 = 12;
    s.width = 9;
    s.rows = 3;
    s.sizes = {2, 0, 3};
    s.adlers = {0xdeadbeef, 1, 0x01020304};
    s.data = {1, 2, 3, 4, 5};
    checkWireContract(s, MessageKind::PosterSegments);
    auto bytes = s.encode();
    bytes.push_back(9);  // a byte the sizes do not account for
    CHECK_THROWS_WITH(PosterSegments::decode(bytes), Catch::Contains("add up to 5 bytes"));
  }
  SECTION("key press") {
    for (uint8_t k = 0; k < kUiKeyCount; ++k) checkWireContract(KeyPress{UiKey(k)}, MessageKind::KeyPress);
    CHECK_THROWS_WITH(KeyPress::decode(std::vector<uint8_t>{12, kUiKeyCount}), Catch::Contains("key 9"));
  }
  SECTION("data request") {
    checkWireContract(DataRequest{"velocity"}, MessageKind::DataRequest);
    CHECK_THROWS_WITH(DataRequest::decode(std::vector<uint8_t>{10, 0, 0, 0, 0}),
                      Catch::Contains("empty field"));
  }
}

TEST_CASE("Control messages have the documented sizes and little-endian layout") {
  CHECK(sampleEnd().encode().size() == EndOfRepetition::kBytes);
  CHECK(EndOfRepetition::kBytes == 25);
  CHECK(sampleDone().encode().size() == TileDone::kBytes);
  CHECK(TileDone::kBytes == 17);
  CHECK(sampleStats().encode().size() == FrameStats::kBytes);
  CHECK(FrameStats::kBytes == 210);
  CHECK(sampleRequest().encode().size() == PosterRequest::kBytes);
  CHECK(PosterRequest::kBytes == 17);
  CHECK(sampleRows().encode().size() == PosterRows::kHeaderBytes + 5 * 3 * 3);
  CHECK(PosterRows::kHeaderBytes == 29);
  const std::vector<uint8_t> swap = sampleSwap().encode();
  CHECK(swap == std::vector<uint8_t>{4, 8, 7, 6, 5, 4, 3, 2, 1});
}

TEST_CASE("Control messages with impossible values are rejected") {
  SECTION("an unknown role") {
    auto bytes = sampleStats().encode();
    bytes[1 + 8 + 4] = 3;
    CHECK_THROWS_WITH(FrameStats::decode(bytes), Catch::Contains("role byte 3"));
  }
  SECTION("a negative stage time") {
    FrameStats s = sampleStats();
    s.seconds.load = 1;
    auto bytes = s.encode();
    bytes[1 + 8 + 4 + 1 + 7] = 0xbf;  // the sign bit of the first stage time: 1.0 becomes -1.0
    CHECK_THROWS_WITH(FrameStats::decode(bytes),
                      Catch::Contains("frame-stats") && Catch::Contains("stage time"));
  }
  SECTION("a poster strip that ends before it starts") {
    PosterRequest r = sampleRequest();
    auto bytes = r.encode();
    bytes[1 + 8 + 4 + 1] = 0;  // y1 = 1088 = 0x440 becomes 0x040 = 64 < y0
    CHECK_THROWS_WITH(PosterRequest::decode(bytes),
                      Catch::Contains("poster-request") && Catch::Contains("y0 <= y1"));
  }
  SECTION("poster rows whose pixels do not match the rectangle") {
    PosterRows r = sampleRows();
    auto bytes = r.encode();
    bytes[1 + 8 + 4 + 4 + 4] = 6;  // width 5 -> 6: 18 more bytes expected
    CHECK_THROWS_WITH(PosterRows::decode(bytes),
                      Catch::Contains("poster-rows") && Catch::Contains("need 54 bytes"));
    bytes[1 + 8 + 4 + 4 + 4] = 0;  // width 0
    CHECK_THROWS_WITH(PosterRows::decode(bytes), Catch::Contains("width, rows >= 1"));
  }
  SECTION("a negative rank") {
    EndOfRepetition e = sampleEnd();
    e.compute_rank = -1;
    CHECK_THROWS_WITH(EndOfRepetition::decode(e.encode()), Catch::Contains("compute rank -1"));
  }
}

TEST_CASE("The poster end marker is an empty strip and round-trips") {
  const PosterRequest end = PosterRequest::end(31);
  CHECK(end.isEnd());
  CHECK_FALSE(sampleRequest().isEnd());
  const PosterRequest decoded = PosterRequest::decode(end.encode());
  CHECK(decoded.isEnd());
  CHECK(decoded.frame_id == 31);
}

TEST_CASE("The kind of a message is read from its first byte") {
  CHECK(peekMessageKind(sampleRows().encode()) == MessageKind::PosterRows);
  CHECK(peekMessageKind(encodeFrameSpec(FrameSpec{})) == MessageKind::FrameSpec);
  CHECK(peekMessageKind(RepetitionResolved{}.encode()) == MessageKind::RepetitionResolved);
  const std::vector<uint8_t> empty, zero{0}, past{15};
  CHECK_THROWS_WITH(peekMessageKind(empty), Catch::Contains("empty"));
  CHECK_THROWS_WITH(peekMessageKind(zero), Catch::Contains("unknown kind byte 0"));
  CHECK_THROWS_WITH(peekMessageKind(past), Catch::Contains("unknown kind byte 15"));
}

TEST_CASE("A data summary round-trips and rejects a wrong size") {
  DataSummary s;
  s.rank = 3;
  s.cells = 123456789;
  s.partitions = 4;
  s.memory_bytes = 1u << 30;
  s.load_seconds = 0.25;
  s.lo[0] = -1e7, s.lo[1] = -0.0, s.lo[2] = 1e-300;
  s.hi[0] = 1e7, s.hi[1] = 2, s.hi[2] = 3;
  s.smin = -5, s.smax = 7.5;
  const std::vector<uint8_t> bytes = s.encode();
  CHECK(bytes.size() == DataSummary::kBytes);
  CHECK(peekMessageKind(bytes) == MessageKind::DataSummary);
  const DataSummary d = DataSummary::decode(bytes);
  CHECK(d.rank == 3);
  CHECK(d.cells == s.cells);
  CHECK(d.lo[0] == -1e7);
  CHECK(std::signbit(d.lo[1]));
  CHECK(d.lo[2] == 1e-300);
  CHECK(d.smax == 7.5);
  std::vector<uint8_t> short_message(bytes.begin(), bytes.end() - 1);
  CHECK_THROWS_WITH(DataSummary::decode(short_message), Catch::Contains("data-summary"));
}
