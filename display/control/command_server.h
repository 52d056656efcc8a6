// The control channel's TCP line server on the master (docs/CONTROL.md): accepts clients, reads their
// lines, answers malformed ones itself and hands parsed commands to the master thread, which replies
// whenever it is ready. One background thread, a poll() loop; nothing a client sends can block the
// master or crash the service.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "display/control/command.h"

namespace tessera::control {

// A connection, numbered from 1 in the order accepted; never reused while the server lives.
struct ClientId {
  uint64_t value = 0;
  auto operator<=>(const ClientId&) const = default;
};

// Where a command's reply goes: the client and the command's place among that client's lines. Replies
// reach a client in the order of its lines, so a script can pair them, even when the master answers a
// later line first (a "stats" while a "snapshot" waits for its repetitions).
struct ReplyTo {
  ClientId client;
  uint64_t line = 0;  // per client, from 0
  auto operator<=>(const ReplyTo&) const = default;
};

struct Incoming {
  ReplyTo reply_to;  // keep it to answer later (a snapshot answers when its poster is written)
  Command command;
  std::string text;  // the line as received, for logs
};

struct CommandServerLimits {
  int max_clients = 64;                // further connections get an error and are closed
  size_t max_output_bytes = 1u << 20;  // a client that reads less than this behind is dropped
  int max_unanswered = 64;             // a client's lines awaiting the master; beyond, it is not read
  double auth_timeout_s = 30;          // a client that has not sent the token by then is dropped
  double shutdown_flush_s = 1;         // how long the destructor tries to deliver the last replies
};

class CommandServer {
 public:
  // Listens on every address `host` resolves to (so "localhost" serves both 127.0.0.1 and ::1), on
  // `port` (0: an ephemeral one, see port()). Loopback addresses only, unless a token is given: then
  // every client must send "token VALUE" as its first line. Throws InputError for a bad host, port or
  // token, or a non-loopback address without a token; RuntimeError if the address cannot be bound
  // (in use, not local).
  CommandServer(const std::string& host, int port, std::optional<std::string> token,
                CommandServerLimits limits = {});
  // Wakes the thread, tries for limits.shutdown_flush_s to deliver replies already given (unanswered
  // lines get "error the server is shutting down"), closes every socket and joins.
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  int port() const { return port_; }
  // "127.0.0.1:7878", "[::1]:7878": what a client connects to, for the log.
  const std::string& address() const { return address_; }

  // Commands received since the last call, in arrival order; never blocks. Rethrows (as RuntimeError)
  // a failure that stopped the server thread.
  std::vector<Incoming> take();
  // Blocks until a command is waiting or `seconds` have passed; true if one is waiting.
  bool wait(double seconds);

  // Queues the reply to one command: a single line starting with "ok" or "error" (a newline inside is
  // replaced by a space). Thread-safe; a reply to a client that has gone, or a second reply to the same
  // line, is dropped.
  void reply(const ReplyTo& to, std::string_view line);

  // Clients connected now (authenticated or not).
  size_t clientCount() const;

 private:
  struct Client;
  void run();
  void serve();

  const CommandServerLimits limits_;
  const std::optional<std::string> token_;
  std::vector<int> listeners_;
  int wake_read_ = -1, wake_write_ = -1;
  int port_ = 0;
  std::string address_;

  // Shared between the master and the server thread.
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<Incoming> incoming_;
  std::map<ReplyTo, std::string> replies_;  // given by the master, not yet moved to their client
  size_t client_count_ = 0;
  bool stopping_ = false;
  std::exception_ptr failure_;

  std::thread thread_;
};

}  // namespace tessera::control
