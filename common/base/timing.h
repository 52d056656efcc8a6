// Wall-clock timing and memory readings for the statistics every rank reports.
#pragma once

#include <chrono>
#include <cstdint>

#include <sys/resource.h>

namespace tessera {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The process's peak resident memory so far, in bytes.
inline uint64_t peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return uint64_t(u.ru_maxrss) * 1024;  // ru_maxrss is in KiB on Linux
}

}  // namespace tessera
