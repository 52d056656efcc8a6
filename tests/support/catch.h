// The one way tests include Catch2, whichever major version CMake found (tests/CMakeLists.txt):
// v3 (<catch2/catch_all.hpp>: Debian 13, Ubuntu 24.04) or v2 (<catch2/catch.hpp>: Debian 12). Tests are
// written in the spelling both accept plus v2 names that v3 dropped, which are provided here for v3:
// the unqualified `Approx`, `Catch::Contains` / `Catch::Matchers::Contains` for substrings (v3's
// `ContainsSubstring`; its own `Matchers::Contains` templates, for ranges, stay as they are), and the
// string and exception matchers in namespace Catch (`Catch::StartsWith`, `Catch::Message`, ...).
#pragma once

#if !defined(TESSERA_CATCH2_MAJOR)
#if __has_include(<catch2/catch_all.hpp>)
#define TESSERA_CATCH2_MAJOR 3
#else
#define TESSERA_CATCH2_MAJOR 2
#endif
#endif

#if TESSERA_CATCH2_MAJOR >= 3
#include <catch2/catch_all.hpp>

#include <string>
#include <utility>

using Catch::Approx;

namespace Catch {
namespace Matchers {
// Non-templates, so they win over v3's range Contains(T&&) for string arguments.
inline auto Contains(const char* text, CaseSensitive cs = CaseSensitive::Yes) {
  return ContainsSubstring(std::string(text), cs);
}
inline auto Contains(const std::string& text, CaseSensitive cs = CaseSensitive::Yes) {
  return ContainsSubstring(text, cs);
}
inline auto Contains(std::string&& text, CaseSensitive cs = CaseSensitive::Yes) {
  return ContainsSubstring(std::move(text), cs);
}
}  // namespace Matchers
// v2 also had the matchers in namespace Catch itself.
using Matchers::Contains;
using Matchers::EndsWith;
using Matchers::Equals;
using Matchers::Message;
using Matchers::StartsWith;
}  // namespace Catch
#else
#include <catch2/catch.hpp>
#endif
