#include "common/base/error.h"

namespace tessera {

std::string FileLoc::str() const {
  std::string s = file.empty() ? std::string("<input>") : file;
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "literal" + std::string&&.
  if (line >= 0) s.append(":").append(std::to_string(line));
  if (byte_offset >= 0) s.append(": byte ").append(std::to_string(byte_offset));
  if (!key.empty()) s += ": key '" + key + "'";
  return s;
}

InputError::InputError(const FileLoc& loc, const std::string& message)
    : std::runtime_error(loc.str() + ": " + message), loc_(loc), message_(message) {}

InputError::InputError(const std::string& message) : std::runtime_error(message), message_(message) {}

namespace detail {
void checkFailed(const char* file, int line, const std::string& what) {
  throw RuntimeError(std::string(file) + ":" + std::to_string(line) + ": internal error: " + what);
}
}  // namespace detail

}  // namespace tessera
