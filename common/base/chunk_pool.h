// Large memory chunks for buffers that are filled at random and released all at once (the sub-pixel
// buffers): 2 MiB, 2 MiB-aligned and advised as transparent huge pages where the system has them, so a
// depth test touching a 100 MB buffer almost at random needs one TLB entry per 2 MiB instead of one
// per 4 KiB (the batched depth test ran 1.15-1.6x faster with them: docs/BENCHMARKS.md). Released
// chunks are kept for the next user instead of being returned to the system, so a buffer refilled
// every repetition does not fault its pages in again; the pool never holds more than the peak in use.
#pragma once

#include <cstddef>

namespace tessera::chunk_pool {

inline constexpr size_t kChunkBytes = size_t(2) << 20;

// A chunk of kChunkBytes, uninitialised (thread-safe). Throws std::bad_alloc when out of memory.
void* acquire();
// Gives a chunk from acquire() back (thread-safe).
void release(void* chunk) noexcept;
// Bytes held by the pool and not in use (for the statistics and tests).
size_t idleBytes();

}  // namespace tessera::chunk_pool
