// The in-process Communicator: a group of ranks that are threads of one process. It lets the whole
// distributed pipeline (routing, compositing, frame sync) run in a unit test, and the single-process mode
// use the same code paths as an MPI job.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "common/base/error.h"
#include "common/comm/communicator.h"

namespace tessera {
namespace {

using Clock = std::chrono::steady_clock;

// Timeouts this long are treated as "wait forever": converting them to a time_point would overflow.
constexpr double kForeverS = 1e9;

std::optional<Clock::time_point> deadlineAfter(double timeout_s) {
  if (!(timeout_s < kForeverS)) return std::nullopt;  // also catches +inf and NaN
  const double clamped = std::max(timeout_s, 0.0);
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(clamped));
}

// One rank's incoming messages, in arrival order. A sender is one thread, so its messages to this rank
// are appended in the order it sent them; taking the earliest match keeps MPI's non-overtaking rule.
struct Mailbox {
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<Message> messages;
};

// A broadcast in flight: the root deposits the bytes and returns (as MPI's root may), the other ranks
// copy them out; the last reader removes the slot.
struct BroadcastSlot {
  int root = -1;
  std::vector<uint8_t> data;
  int readers_left = 0;
};

struct Group {
  explicit Group(int n) : size(n), mailboxes(n), broadcast_calls(n, 0) {}

  const int size;
  std::vector<Mailbox> mailboxes;

  // Set once by the first abort(); every blocked or later call then throws GroupAborted.
  std::atomic<bool> aborted{false};
  std::atomic<int> abort_code{1};

  // Collectives. Each rank counts its own broadcast calls, so the n-th broadcast of every rank meets in
  // slot n and broadcasts can be issued back to back without any rank waiting for the others.
  std::mutex collective_mutex;
  std::condition_variable collective_changed;
  std::vector<uint64_t> broadcast_calls;
  std::map<uint64_t, BroadcastSlot> broadcasts;
  // Barrier by generation: a waiter leaves when the generation it entered in has completed, so a
  // fast rank entering the next barrier cannot be counted into the previous one.
  int barrier_arrived = 0;
  uint64_t barrier_generation = 0;

  void throwIfAborted() const {
    if (aborted.load(std::memory_order_acquire)) throw GroupAborted(abort_code.load());
  }
};

class LocalCommunicator final : public Communicator {
 public:
  LocalCommunicator(std::shared_ptr<Group> group, int rank) : group_(std::move(group)), rank_(rank) {}

  int rank() const override { return rank_; }
  int size() const override { return group_->size; }

  void send(int dest, int tag, std::vector<uint8_t> data) override {
    group_->throwIfAborted();
    checkRank(dest, "send to");
    checkTag(tag, "send");
    Message m;
    m.source = rank_;
    m.tag = tag;
    const size_t bytes = data.size();
    m.payload = std::move(data);
    Mailbox& box = group_->mailboxes[dest];
    {
      std::lock_guard lock(box.mutex);
      box.messages.push_back(std::move(m));
    }
    // notify_all: the receiver may wait on a different (tag, source) than this message; with one
    // receiving thread per rank this wakes exactly that thread.
    box.arrived.notify_all();
    bytes_sent_ += bytes;
  }

  bool receive(int tag, Message& out, double timeout_s, int source) override {
    checkTag(tag, "receive");
    if (source != kAnySource) checkRank(source, "receive from");
    const auto deadline = deadlineAfter(timeout_s);
    Mailbox& box = group_->mailboxes[rank_];
    std::unique_lock lock(box.mutex);
    while (true) {
      group_->throwIfAborted();
      auto it = std::find_if(box.messages.begin(), box.messages.end(), [&](const Message& m) {
        return m.tag == tag && (source == kAnySource || m.source == source);
      });
      if (it != box.messages.end()) {
        out = std::move(*it);
        box.messages.erase(it);
        bytes_received_ += out.payload.size();
        return true;
      }
      if (!deadline) {
        box.arrived.wait(lock);
      } else if (box.arrived.wait_until(lock, *deadline) == std::cv_status::timeout) {
        // One last look: a message or an abort may have come in just as the wait ran out.
        group_->throwIfAborted();
        it = std::find_if(box.messages.begin(), box.messages.end(), [&](const Message& m) {
          return m.tag == tag && (source == kAnySource || m.source == source);
        });
        if (it == box.messages.end()) return false;
      }
    }
  }

  void broadcast(std::vector<uint8_t>& data, int root) override {
    checkRank(root, "broadcast from");
    Group& g = *group_;
    std::unique_lock lock(g.collective_mutex);
    g.throwIfAborted();
    const uint64_t call = g.broadcast_calls[rank_]++;
    if (g.size == 1) return;
    if (rank_ == root) {
      BroadcastSlot& slot = g.broadcasts[call];
      if (slot.root >= 0) {
        throw RuntimeError("local communicator rank " + std::to_string(rank_) + ": broadcast #" +
                           std::to_string(call) + " has two roots, " + std::to_string(slot.root) + " and " +
                           std::to_string(root) + "; every rank must pass the same root");
      }
      slot.root = root;
      slot.data = data;
      slot.readers_left = g.size - 1;
      lock.unlock();
      g.collective_changed.notify_all();
      return;
    }
    g.collective_changed.wait(lock, [&] {
      auto it = g.broadcasts.find(call);
      return g.aborted.load() || (it != g.broadcasts.end() && it->second.root >= 0);
    });
    g.throwIfAborted();
    auto it = g.broadcasts.find(call);
    if (it->second.root != root) {
      throw RuntimeError("local communicator rank " + std::to_string(rank_) + ": broadcast #" +
                         std::to_string(call) + " expected root " + std::to_string(root) + " but rank " +
                         std::to_string(it->second.root) + " broadcast; every rank " +
                         "must pass the same root");
    }
    data = it->second.data;
    bytes_received_ += data.size();
    if (--it->second.readers_left == 0) g.broadcasts.erase(it);
  }

  void barrier() override {
    Group& g = *group_;
    std::unique_lock lock(g.collective_mutex);
    g.throwIfAborted();
    const uint64_t generation = g.barrier_generation;
    if (++g.barrier_arrived == g.size) {
      g.barrier_arrived = 0;
      ++g.barrier_generation;
      lock.unlock();
      g.collective_changed.notify_all();
      return;
    }
    g.collective_changed.wait(lock, [&] { return g.aborted.load() || g.barrier_generation != generation; });
    g.throwIfAborted();
  }

  // send() delivers into the destination's mailbox before it returns, so nothing is ever pending.
  void flushSends() override { group_->throwIfAborted(); }

  [[noreturn]] void abort(int exit_code) override {
    Group& g = *group_;
    {
      // The first abort decides the exit code, as the first MPI_Abort would end the job.
      std::lock_guard lock(g.collective_mutex);
      if (!g.aborted.load()) {
        g.abort_code.store(exit_code);
        g.aborted.store(true, std::memory_order_release);
      }
    }
    // `aborted` was set under the collective mutex, so collective waiters cannot miss it; for the
    // mailboxes, take each lock before notifying so that a receiver that has checked `aborted` but not
    // yet started to wait cannot miss the wake-up.
    for (Mailbox& box : g.mailboxes) {
      { std::lock_guard lock(box.mutex); }
      box.arrived.notify_all();
    }
    g.collective_changed.notify_all();
    throw GroupAborted(g.abort_code.load());
  }

  uint64_t bytesSent() const override { return bytes_sent_.load(); }
  uint64_t bytesReceived() const override { return bytes_received_.load(); }

 private:
  void checkRank(int r, const char* what) const {
    if (r < 0 || r >= group_->size) {
      throw RuntimeError("local communicator rank " + std::to_string(rank_) + ": " + what + " rank " +
                         std::to_string(r) + ", but the group has ranks 0.." +
                         std::to_string(group_->size - 1));
    }
  }
  void checkTag(int tag, const char* what) const {
    // Same rule as MPI (tags are non-negative), so code tested here also runs over MPI.
    if (tag < 0) {
      throw RuntimeError("local communicator rank " + std::to_string(rank_) + ": " + what + " with tag " +
                         std::to_string(tag) + ", but tags must be >= 0");
    }
  }

  std::shared_ptr<Group> group_;
  const int rank_;
  // Atomic so that statistics may be read from another thread than the one using the communicator.
  std::atomic<uint64_t> bytes_sent_{0};
  std::atomic<uint64_t> bytes_received_{0};
};

}  // namespace

std::vector<std::unique_ptr<Communicator>> makeLocalGroup(int size) {
  if (size < 1)
    throw RuntimeError("makeLocalGroup: a group needs at least 1 rank, got " + std::to_string(size));
  auto group = std::make_shared<Group>(size);
  std::vector<std::unique_ptr<Communicator>> ranks;
  ranks.reserve(size);
  for (int r = 0; r < size; ++r) ranks.push_back(std::make_unique<LocalCommunicator>(group, r));
  return ranks;
}

}  // namespace tessera
