// Fuzz target for the control messages of the frame protocol (control_messages.h: end-of-repetition,
// tile-done, swap, frame-stats, poster-request, poster-rows, preview-rows, key-press, data-request,
// data-summary), dispatched on the
// kind byte as receivers do (peekMessageKind): every decoder either throws a RuntimeError saying
// "malformed" or returns a message that encodes back to exactly the received bytes. Every decoder also
// sees every input, so each must refuse the others' kind bytes.
#include <cstdint>
#include <span>
#include <vector>

#include "common/protocol/control_messages.h"
#include "common/protocol/message_kind.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {
template <class M, class Decode>
void roundTrip(std::span<const uint8_t> bytes, const char* name, Decode decode) {
  M m;
  if (!fuzz::expectMalformed([&] { m = decode(bytes); })) return;
  if (bytes.empty() || bytes[0] != uint8_t(peekMessageKind(bytes)))
    fuzz::finding(std::string(name) + " accepted a message without a valid kind byte");
  std::vector<uint8_t> again;
  try {
    again = m.encode();
  } catch (const std::exception& e) {
    fuzz::finding(std::string(name) + ": a decoded message does not encode: " + e.what());
  }
  if (!std::equal(again.begin(), again.end(), bytes.begin(), bytes.end()))
    fuzz::finding(std::string(name) + ": a decoded message does not encode back to the same bytes");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  fuzz::expectMalformed([&] { peekMessageKind(bytes); });
  const auto plain = [](auto tag) {
    return [](std::span<const uint8_t> b) { return decltype(tag)::decode(b); };
  };
  roundTrip<EndOfRepetition>(bytes, "end-of-repetition", plain(EndOfRepetition{}));
  roundTrip<RepetitionResolved>(bytes, "repetition-resolved", plain(RepetitionResolved{}));
  roundTrip<TileDone>(bytes, "tile-done", plain(TileDone{}));
  roundTrip<Swap>(bytes, "swap", plain(Swap{}));
  roundTrip<FrameStats>(bytes, "frame-stats", plain(FrameStats{}));
  roundTrip<PosterRequest>(bytes, "poster-request", plain(PosterRequest{}));
  roundTrip<PosterRows>(bytes, "poster-rows", plain(PosterRows{}));
  roundTrip<PosterRows>(bytes, "preview-rows", [](std::span<const uint8_t> b) {
    return PosterRows::decode(b, MessageKind::PreviewRows);
  });
  roundTrip<KeyPress>(bytes, "key-press", plain(KeyPress{}));
  roundTrip<DataRequest>(bytes, "data-request", plain(DataRequest{}));
  roundTrip<DataSummary>(bytes, "data-summary", plain(DataSummary{}));
  return 0;
}
