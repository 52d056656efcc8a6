// The small message-passing interface the distributed pipeline talks to (IceT's communicator idea):
// routing, compositing and frame sync never call MPI directly, so they run in one process in tests
// (LocalGroup: one thread per rank) and over MPI in production (MpiCommunicator).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace tessera {

inline constexpr int kAnySource = -1;

struct Message {
  int source = -1;
  int tag = -1;
  std::vector<uint8_t> payload;
};

class Communicator {
 public:
  virtual ~Communicator() = default;

  virtual int rank() const = 0;
  virtual int size() const = 0;

  // Sends `data` to `dest` with `tag` and returns at once; the communicator owns the bytes until they
  // are delivered (move a message in: no copy is made). Messages from one rank to another with the same
  // tag arrive in the order they were sent (MPI's non-overtaking rule). Sending to oneself is allowed.
  virtual void send(int dest, int tag, std::vector<uint8_t> data) = 0;

  // Receives the next message with `tag` (from `source`, or from any rank with kAnySource). Waits at
  // most `timeout_s` seconds; returns false if nothing arrived by then.
  virtual bool receive(int tag, Message& out, double timeout_s, int source = kAnySource) = 0;

  // Collective: the root's `data` is copied to every rank (replacing their `data`).
  virtual void broadcast(std::vector<uint8_t>& data, int root) = 0;
  // Collective: returns when every rank has entered it.
  virtual void barrier() = 0;
  // Waits until every send issued by this rank so far has completed (its buffers are released).
  virtual void flushSends() = 0;

  // Ends every rank of the job with `exit_code` (after `message` is printed by the caller). For the
  // in-process group: marks the group aborted so that every blocked call on every rank throws.
  [[noreturn]] virtual void abort(int exit_code) = 0;

  // Bytes passed to send() and received by receive()/broadcast() so far (for the statistics).
  virtual uint64_t bytesSent() const = 0;
  virtual uint64_t bytesReceived() const = 0;
};

// Receives the next message with `tag` or throws RuntimeError saying which rank waited how long for
// what (`waiting_for`, e.g. "the swap of frame 3").
Message receiveOrThrow(Communicator& comm, int tag, double timeout_s, const std::string& waiting_for);

// Thrown by a LocalGroup communicator's blocked calls after another rank called abort().
struct GroupAborted : std::exception {
  int exit_code = 1;
  explicit GroupAborted(int code) : exit_code(code) {}
  const char* what() const noexcept override { return "the communicator group was aborted by another rank"; }
};

// An in-process group of `size` communicators (one per rank, to be used from one thread each).
std::vector<std::unique_ptr<Communicator>> makeLocalGroup(int size);

}  // namespace tessera
