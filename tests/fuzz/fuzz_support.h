// What the fuzz targets (tests/fuzz/, docs/ROBUSTNESS.md) share: the input as a file for the parsers
// that read files, and the contract every parser is held to: bad input is an error of the documented
// kind whose message names the input, never a crash, another exception, a hang or undefined behaviour.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <typeinfo>

#include "common/base/error.h"

namespace tessera::fuzz {

// Stops the run with a finding: libFuzzer saves the input that got here as a crash.
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "tessera fuzz finding: %s\n", what.c_str());
  std::abort();
}

// A directory of this process for input files, in /dev/shm (memory) where it exists.
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : (tmp ? tmp : "/tmp");
    std::filesystem::path d = base / ("tessera-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

// Writes the input to scratchDir()/name and returns the path.
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = (scratchDir() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) finding("cannot write the scratch file " + path);
  return path;
}

inline std::string_view text(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs f; bad input must surface as an InputError whose message contains `source` (the file or the
// name the text was parsed under). Returns whether f succeeded.
template <class F>
bool expectInputError(const std::string& source, F&& f) {
  try {
    f();
    return true;
  } catch (const InputError& e) {
    if (std::string_view(e.what()).find(source) == std::string_view::npos)
      finding("InputError does not name " + source + ": " + e.what());
  } catch (const std::exception& e) {
    finding(std::string("expected an InputError naming ") + source + ", got " + typeid(e).name() + ": " +
            e.what());
  }
  return false;
}

// Runs f; a malformed message must surface as a RuntimeError saying "malformed" (a wire message has no
// file to name), not an internal check failure. Returns whether f succeeded.
template <class F>
bool expectMalformed(F&& f) {
  try {
    f();
    return true;
  } catch (const RuntimeError& e) {
    const std::string_view what = e.what();
    if (what.find("malformed") == std::string_view::npos ||
        what.find("internal error") != std::string_view::npos)
      finding(std::string("a decoder's RuntimeError is not a 'malformed ...' message: ") + e.what());
  } catch (const std::exception& e) {
    finding(std::string("expected a RuntimeError, got ") + typeid(e).name() + ": " + e.what());
  }
  return false;
}

}  // namespace tessera::fuzz
