// Fuzz target for the frame spec every rank decodes at the start of a frame (kTagFrame): a RuntimeError
// saying "malformed", or a spec that encodes back to exactly the received bytes.
#include <cstdint>
#include <span>

#include "common/protocol/frame_spec.h"
#include "fuzz_support.h"

using namespace tessera;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  FrameSpec spec;
  if (!fuzz::expectMalformed([&] { spec = decodeFrameSpec(bytes); })) return 0;
  const std::vector<uint8_t> again = encodeFrameSpec(spec);
  if (!std::equal(again.begin(), again.end(), bytes.begin(), bytes.end()))
    fuzz::finding("a decoded frame spec does not encode back to the same bytes");
  return 0;
}
