#include "common/base/chunk_pool.h"

#include <mutex>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace tessera::chunk_pool {

namespace {

struct Pool {
  std::mutex mutex;
  std::vector<void*> idle;
};

// Never destroyed: a buffer released during static destruction still finds it.
Pool& pool() {
  static Pool* p = new Pool;
  return *p;
}

}  // namespace

void* acquire() {
  {
    Pool& p = pool();
    std::lock_guard lock(p.mutex);
    if (!p.idle.empty()) {
      void* c = p.idle.back();
      p.idle.pop_back();
      return c;
    }
  }
  void* c = ::operator new(kChunkBytes, std::align_val_t(kChunkBytes));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(c, kChunkBytes, MADV_HUGEPAGE);  // advice only: without huge pages the chunk works as well
#endif
  return c;
}

void release(void* chunk) noexcept {
  if (!chunk) return;
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  try {
    p.idle.push_back(chunk);
  } catch (...) {  // no memory for the list: give the chunk back to the system instead
    ::operator delete(chunk, std::align_val_t(kChunkBytes));
  }
}

size_t idleBytes() {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.idle.size() * kChunkBytes;
}

}  // namespace tessera::chunk_pool
