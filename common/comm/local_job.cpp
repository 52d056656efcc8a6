#include "common/comm/local_job.h"

#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace tessera {

void runLocalJob(int size, const std::function<void(Communicator& comm, int rank)>& body, int* failed_rank) {
  auto group = makeLocalGroup(size);
  std::mutex mutex;
  std::exception_ptr failure;
  int failed = -1;
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r)
    threads.emplace_back([&, r] {
      try {
        body(*group[size_t(r)], r);
      } catch (const GroupAborted&) {
      } catch (...) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (!failure) failure = std::current_exception(), failed = r;
        }
        try {
          group[size_t(r)]->abort(1);
        } catch (const GroupAborted&) {
        }
      }
    });
  for (auto& t : threads) t.join();
  if (failed_rank) *failed_rank = failed;
  if (failure) std::rethrow_exception(failure);
}

}  // namespace tessera
