// Errors a user can act on, and internal invariant checks.
//
// InputError carries a location (file plus line, byte offset or key) so that messages read
// "file:line: what was expected, what was found". Exceptions are converted to exit codes at one
// boundary (the command-line front end); the pipeline only throws.
#pragma once

#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace tessera {

// Exit status for bad input (files, configs, transfer functions, command-line arguments).
inline constexpr int kExitInputError = 2;
// Exit status for everything else that stops a run (I/O failure, internal error, MPI failure).
inline constexpr int kExitRuntimeError = 1;

// Where in an input a problem was found. Exactly one of line / byte_offset / key is usually set.
struct FileLoc {
  std::string file;
  int64_t line = -1;         // 1-based line number, or -1
  int64_t byte_offset = -1;  // 0-based byte offset, or -1
  std::string key;           // JSON key path such as "tiles[3].x", or empty

  std::string str() const;
};

// A problem with something the user gave us. what() is the full message including the location.
class InputError : public std::runtime_error {
 public:
  InputError(const FileLoc& loc, const std::string& message);
  explicit InputError(const std::string& message);  // no location (e.g. a command-line option)
  const FileLoc& loc() const { return loc_; }
  const std::string& message() const { return message_; }

 private:
  FileLoc loc_;
  std::string message_;
};

// Anything else that stops a run: failed writes, failed library calls, broken invariants.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
[[noreturn]] void checkFailed(const char* file, int line, const std::string& what);
template <typename A, typename B>
[[noreturn]] void checkOpFailed(const char* file, int line, const char* expr, const A& a, const B& b) {
  std::ostringstream os;
  os << "check failed: " << expr << " with values " << a << " and " << b;
  checkFailed(file, line, os.str());
}
}  // namespace detail

}  // namespace tessera

// Internal invariants (pbrt's CHECK family): always on, print both operands on failure.
#define TESSERA_CHECK(x) \
  ((x) ? (void)0 : ::tessera::detail::checkFailed(__FILE__, __LINE__, "check failed: " #x))
#define TESSERA_CHECK_OP(a, op, b)                                                                     \
  do {                                                                                                 \
    const auto& tessera_a_ = (a);                                                                      \
    const auto& tessera_b_ = (b);                                                                      \
    if (!(tessera_a_ op tessera_b_))                                                                   \
      ::tessera::detail::checkOpFailed(__FILE__, __LINE__, #a " " #op " " #b, tessera_a_, tessera_b_); \
  } while (0)
#define TESSERA_CHECK_EQ(a, b) TESSERA_CHECK_OP(a, ==, b)
#define TESSERA_CHECK_LE(a, b) TESSERA_CHECK_OP(a, <=, b)
#define TESSERA_CHECK_LT(a, b) TESSERA_CHECK_OP(a, <, b)
