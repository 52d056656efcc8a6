// Fuzz target for the control channel's command lines (display/control/command.h), which arrive over
// TCP from any client: parseLine never throws (a bad line is a ParseError with a message), and every
// command it accepts is formatted by formatCommand to a line that parses back to the same command.
#include <cstdint>
#include <string>
#include <variant>

#include "display/control/command.h"
#include "fuzz_support.h"

using namespace tessera;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view line = fuzz::text(data, size);
  control::ParsedLine parsed;
  try {
    parsed = control::parseLine(line);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parseLine threw instead of returning a ParseError: ") + e.what());
  }
  if (const auto* error = std::get_if<control::ParseError>(&parsed)) {
    if (error->message.empty()) fuzz::finding("a ParseError without a message");
    return 0;
  }
  if (const auto* command = std::get_if<control::Command>(&parsed)) {
    const std::string again = control::formatCommand(*command);
    const control::ParsedLine back = control::parseLine(again);
    const auto* same = std::get_if<control::Command>(&back);
    if (!same || !(*same == *command))
      fuzz::finding("formatCommand gives '" + again + "', which does not parse back");
  }
  return 0;
}
