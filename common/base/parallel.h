// Running work on a few threads: body(t) on `threads` threads (t = 0 on the calling thread), the first
// exception stopping the others at their next look at `failed` and rethrown on the caller's thread.
#pragma once

#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace tessera {

template <class Body>
void onThreads(int threads, std::atomic<bool>& failed, Body&& body) {
  std::exception_ptr failure;
  std::mutex mutex;
  auto guarded = [&](int t) {
    try {
      body(t);
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
}

// item(i) for every i in [0, n), taken in order by `threads` threads.
template <class Item>
void forEachOnThreads(size_t n, int threads, Item&& item) {
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  onThreads(threads < 1 ? 1 : threads, failed, [&](int) {
    for (size_t i; !failed && (i = next.fetch_add(1)) < n;) item(i);
  });
}

}  // namespace tessera
