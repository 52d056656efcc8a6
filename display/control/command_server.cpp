// The control channel's TCP line server (command_server.h). The server thread owns every socket; the
// master only touches the two queues under the mutex (commands in, replies out) and the wake pipe.
#include "display/control/command_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "common/base/error.h"

namespace tessera::control {
namespace {

using Clock = std::chrono::steady_clock;

#ifdef MSG_NOSIGNAL
constexpr int kSendFlags = MSG_NOSIGNAL;  // a client gone mid-write must not SIGPIPE the master
#else
constexpr int kSendFlags = 0;
#endif

// How long a connection we close ourselves (wrong token) is drained after our last reply: closing a
// socket with unread input resets it, and the client could lose the reply that says why.
constexpr double kLingerSeconds = 2;
// After accept() runs out of file descriptors, the listener stays readable; wait this long before
// trying again rather than spinning.
constexpr double kAcceptPauseSeconds = 0.1;
constexpr size_t kReadChunk = 16384;

std::string errnoText(int err) {
  return std::strerror(err);
}

std::string seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", s);
  return text;
}

void setNonBlockingCloexec(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0 || fcntl(fd, F_SETFD, FD_CLOEXEC) < 0)
    throw RuntimeError("control channel: fcntl failed: " + errnoText(errno));
}

bool isLoopback(const sockaddr* a) {
  if (a->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(a);
    return (ntohl(in->sin_addr.s_addr) >> 24) == 127;
  }
  if (a->sa_family == AF_INET6) {
    const in6_addr& in6 = reinterpret_cast<const sockaddr_in6*>(a)->sin6_addr;
    if (IN6_IS_ADDR_LOOPBACK(&in6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&in6) && in6.s6_addr[12] == 127;
  }
  return false;
}

std::string numericHost(const sockaddr* a, socklen_t len) {
  char host[NI_MAXHOST] = "?";
  getnameinfo(a, len, host, sizeof host, nullptr, 0, NI_NUMERICHOST);
  return host;
}

int portOf(const sockaddr* a) {
  if (a->sa_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(a)->sin_port);
  return ntohs(reinterpret_cast<const sockaddr_in6*>(a)->sin6_port);
}

void setPort(sockaddr* a, int port) {
  if (a->sa_family == AF_INET)
    reinterpret_cast<sockaddr_in*>(a)->sin_port = htons(uint16_t(port));
  else
    reinterpret_cast<sockaddr_in6*>(a)->sin6_port = htons(uint16_t(port));
}

std::string hostPort(const std::string& host, int port) {
  return (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

// Host names and numeric addresses only: anything else (spaces, shell junk) is a typo, and rejecting it
// here keeps a mistyped option from waiting on a DNS timeout.
void checkHostSyntax(const std::string& host) {
  if (host.empty()) throw InputError("the --control address needs a host, e.g. 127.0.0.1:7878");
  for (const char c : host)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == ':' || c == '%' ||
          c == '_'))
      throw InputError("the --control host '" + host +
                       "' is not a host name or numeric address (letters, digits, '.', '-', ':')");
}

void checkToken(const std::optional<std::string>& token) {
  if (!token) return;
  if (token->empty()) throw InputError("the control token is empty; the token file must hold one word");
  if (token->size() + 6 > kMaxLineBytes)
    throw InputError("the control token is " + std::to_string(token->size()) + " bytes; at most " +
                     std::to_string(kMaxLineBytes - 6) + " fit in the 'token VALUE' line");
  for (const char c : *token) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f)
      throw InputError(
          "the control token must be one word of printable characters (no spaces or control bytes)");
  }
}

// Compares without an early exit, so the time taken does not tell a remote client how much it got right.
bool sameToken(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  const size_t n = std::max(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    const auto x = static_cast<unsigned char>(i < a.size() ? a[i] : 0);
    const auto y = static_cast<unsigned char>(i < b.size() ? b[i] : 0);
    diff |= unsigned(x ^ y);
  }
  return diff == 0;
}

double secondsUntil(Clock::time_point t, Clock::time_point now) {
  return std::chrono::duration<double>(t - now).count();
}

Clock::time_point after(Clock::time_point t, double seconds) {
  return t + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace

// One connection, owned by the server thread.
struct CommandServer::Client {
  int fd = -1;
  ClientId id;
  bool authenticated = false;
  Clock::time_point connected;

  std::string inbox;  // bytes read, not yet split into lines (held while too many are unanswered)
  size_t inbox_pos = 0;
  std::string line;         // the line being assembled, at most kMaxLineBytes + 1 ('\r') bytes
  bool discarding = false;  // inside an over-long line, until its newline

  uint64_t next_line = 0;                 // the number the next complete line gets
  uint64_t next_reply = 0;                // the line whose reply goes out next
  std::set<uint64_t> with_master;         // lines the master has not answered yet
  std::map<uint64_t, std::string> ready;  // answers waiting for the answers of earlier lines
  std::string out;                        // bytes to send
  size_t out_pos = 0;

  bool read_closed = false;  // the client sent EOF: deliver what is owed, then close
  bool closing = false;      // we end this connection once `out` is sent (wrong token, timeout)
  bool lingering = false;    // our side is shut down; draining input until EOF or the deadline
  Clock::time_point linger_deadline;
  bool dead = false;  // close now

  size_t unsent() const { return out.size() - out_pos; }
  bool owesNothing() const { return with_master.empty() && ready.empty() && unsent() == 0; }

  void answer(uint64_t n, std::string text) {
    ready.emplace(n, std::move(text));
    for (auto it = ready.begin(); it != ready.end() && it->first == next_reply; it = ready.erase(it)) {
      out += it->second;
      out += '\n';
      ++next_reply;
    }
  }
  void answerNow(std::string text) { answer(next_line++, std::move(text)); }
};

CommandServer::CommandServer(const std::string& host, int port, std::optional<std::string> token,
                             CommandServerLimits limits)
    : limits_(limits), token_(std::move(token)) {
  checkHostSyntax(host);
  if (port < 0 || port > 65535)
    throw InputError("the --control port must be in [0, 65535] (0: any free port), found " +
                     std::to_string(port));
  checkToken(token_);

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;  // not AI_ADDRCONFIG: it hides loopback on hosts with no other address
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found); rc != 0)
    throw InputError("cannot resolve the --control host '" + host + "': " + gai_strerror(rc));
  std::vector<std::pair<sockaddr_storage, socklen_t>> addresses;
  for (const addrinfo* a = found; a; a = a->ai_next) {
    if (a->ai_family != AF_INET && a->ai_family != AF_INET6) continue;
    sockaddr_storage s{};
    std::memcpy(&s, a->ai_addr, a->ai_addrlen);
    const bool dup = std::any_of(addresses.begin(), addresses.end(), [&](const auto& e) {
      return e.second == a->ai_addrlen && std::memcmp(&e.first, &s, a->ai_addrlen) == 0;
    });
    if (!dup) addresses.emplace_back(s, socklen_t(a->ai_addrlen));
  }
  freeaddrinfo(found);
  if (addresses.empty()) throw InputError("the --control host '" + host + "' has no IPv4 or IPv6 address");
  if (!token_)
    for (const auto& [s, len] : addresses)
      if (!isLoopback(reinterpret_cast<const sockaddr*>(&s)))
        throw InputError("a non-loopback --control address needs --token-file (" + host + " is " +
                         numericHost(reinterpret_cast<const sockaddr*>(&s), len) +
                         "; without a token only 127.0.0.1, ::1 or localhost are allowed)");

  const auto closeAll = [this] {
    for (const int fd : listeners_) ::close(fd);
    listeners_.clear();
  };
  // Every address the host names, on one port: the first bound decides it when the port is 0. IPv4
  // first, so the address shown for "localhost" is the one every client can reach. An address of a
  // family this host cannot use (IPv6 disabled) is skipped if another one binds; one in use is an
  // error, since a client connecting there would reach someone else's server.
  std::stable_sort(addresses.begin(), addresses.end(), [](const auto& a, const auto& b) {
    return a.first.ss_family == AF_INET && b.first.ss_family != AF_INET;
  });
  std::string unusable;  // why the last skipped address could not be used
  for (auto& [s, len] : addresses) {
    auto* sa = reinterpret_cast<sockaddr*>(&s);
    if (port_ != 0) setPort(sa, port_);
    const std::string where = hostPort(numericHost(sa, len), port_ != 0 ? port_ : port);
    const int fd = ::socket(sa->sa_family, SOCK_STREAM, 0);
    if (fd < 0) {
      if (errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT) {
        unusable = "cannot listen for control commands on " + where + ": " + errnoText(errno);
        continue;
      }
      closeAll();
      throw RuntimeError("control channel: cannot create a socket for " + where + ": " + errnoText(errno));
    }
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    // "::" must not also take the IPv4 port, which "0.0.0.0" of the same host may want.
    if (sa->sa_family == AF_INET6) setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one);
    if (::bind(fd, sa, len) != 0 || ::listen(fd, SOMAXCONN) != 0) {
      const int err = errno;
      ::close(fd);
      std::string hint;
      if (err == EADDRINUSE) hint = " (another tessera serve? choose another port with --control HOST:PORT)";
      if (err == EADDRNOTAVAIL) hint = " (the address is not one of this host's)";
      if (err == EACCES) hint = " (ports below 1024 need privileges)";
      const std::string message =
          "cannot listen for control commands on " + where + ": " + errnoText(err) + hint;
      if (err == EADDRNOTAVAIL || err == EAFNOSUPPORT) {
        unusable = message;
        continue;
      }
      closeAll();
      throw RuntimeError(message);
    }
    try {
      setNonBlockingCloexec(fd);
    } catch (...) {
      ::close(fd);
      closeAll();
      throw;
    }
    if (port_ == 0) {
      sockaddr_storage bound{};
      socklen_t bound_len = sizeof bound;
      getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &bound_len);
      port_ = portOf(reinterpret_cast<sockaddr*>(&bound));
      address_ = hostPort(numericHost(sa, len), port_);
    }
    listeners_.push_back(fd);
  }
  if (listeners_.empty()) throw RuntimeError(unusable);

  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) {
    closeAll();
    throw RuntimeError("control channel: cannot create the wake-up pipe: " + errnoText(errno));
  }
  wake_read_ = pipe_fds[0];
  wake_write_ = pipe_fds[1];
  try {
    setNonBlockingCloexec(wake_read_);
    setNonBlockingCloexec(wake_write_);
    thread_ = std::thread([this] { run(); });
  } catch (...) {
    closeAll();
    ::close(wake_read_);
    ::close(wake_write_);
    throw;
  }
}

CommandServer::~CommandServer() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_write_, &byte, 1);
  thread_.join();
  for (const int fd : listeners_) ::close(fd);
  ::close(wake_read_);
  ::close(wake_write_);
}

std::vector<Incoming> CommandServer::take() {
  std::lock_guard lock(mutex_);
  if (failure_) {
    try {
      std::rethrow_exception(failure_);
    } catch (const std::exception& e) {
      throw RuntimeError(std::string("the control channel stopped: ") + e.what());
    }
  }
  std::vector<Incoming> taken;
  taken.swap(incoming_);
  return taken;
}

bool CommandServer::wait(double seconds) {
  std::unique_lock lock(mutex_);
  const auto ready = [this] { return !incoming_.empty() || failure_ != nullptr; };
  if (!(seconds > 0)) return ready();
  // Clamp so the conversion to clock ticks cannot overflow (a day is as good as forever here).
  const auto timeout = std::chrono::duration<double>(std::min(seconds, 86400.0));
  arrived_.wait_for(lock, timeout, ready);
  return ready();
}

void CommandServer::reply(const ReplyTo& to, std::string_view line) {
  TESSERA_CHECK(line == "ok" || line.starts_with("ok ") || line.starts_with("error "));
  std::string text(line);
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    replies_.try_emplace(to, std::move(text));
  }
  // A full pipe already holds a wake-up, so EAGAIN is fine.
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_write_, &byte, 1);
}

size_t CommandServer::clientCount() const {
  std::lock_guard lock(mutex_);
  return client_count_;
}

void CommandServer::run() {
  try {
    serve();
  } catch (...) {
    std::lock_guard lock(mutex_);
    failure_ = std::current_exception();
    arrived_.notify_all();
  }
}

void CommandServer::serve() {
  std::map<ClientId, Client> clients;
  uint64_t last_id = 0;
  Clock::time_point accept_paused_until{};
  std::vector<pollfd> fds;
  std::vector<ClientId> polled;  // the client of fds[i + first_client]
  std::vector<Incoming> arrivals;

  const auto closeClient = [&](std::map<ClientId, Client>::iterator it) {
    ::close(it->second.fd);
    return clients.erase(it);
  };
  const auto closeAllClients = [&] {
    for (auto it = clients.begin(); it != clients.end();) it = closeClient(it);
    std::lock_guard lock(mutex_);
    client_count_ = 0;
  };

  // Sends what the client's buffer holds, as far as the socket takes it now.
  const auto flush = [&](Client& c) {
    while (c.unsent() > 0) {
      const ssize_t n = ::send(c.fd, c.out.data() + c.out_pos, c.unsent(), kSendFlags);
      if (n > 0) {
        c.out_pos += size_t(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) c.dead = true;  // reset, broken pipe
        break;
      }
    }
    if (c.out_pos == c.out.size()) {
      c.out.clear();
      c.out_pos = 0;
    } else if (c.out_pos > (1u << 16) && c.out_pos > c.out.size() / 2) {
      c.out.erase(0, c.out_pos);
      c.out_pos = 0;
    }
  };

  const auto closeAfterReply = [](Client& c, std::string text) {
    c.answerNow(std::move(text));
    c.closing = true;
  };

  // One complete line (terminator removed): answered here, or passed to the master.
  const auto handleLine = [&](Client& c, std::string_view text) {
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (text.size() > kMaxLineBytes) {
      c.answerNow("error line too long (limit " + std::to_string(kMaxLineBytes) + " bytes)");
      return;
    }
    ParsedLine parsed = parseLine(text);
    if (const auto* auth = std::get_if<Authenticate>(&parsed)) {
      if (!token_)
        c.answerNow("ok this server needs no token");
      else if (sameToken(auth->token, *token_)) {
        c.authenticated = true;
        c.answerNow("ok authenticated");
      } else {
        closeAfterReply(c, "error wrong token; closing the connection");
      }
      return;
    }
    if (token_ && !c.authenticated) {
      c.answerNow("error not authenticated: send 'token VALUE' first");
      return;
    }
    if (const auto* error = std::get_if<ParseError>(&parsed)) {
      c.answerNow("error " + error->message);
    } else if (std::holds_alternative<Help>(parsed)) {
      c.answerNow("ok " + helpText());
    } else {
      const uint64_t n = c.next_line++;
      c.with_master.insert(n);
      arrivals.push_back(Incoming{ReplyTo{c.id, n}, std::get<Command>(std::move(parsed)), std::string(text)});
    }
  };

  // Splits the inbox into lines while the master is not too far behind this client.
  const auto parseInbox = [&](Client& c) {
    while (c.inbox_pos < c.inbox.size() && !c.closing &&
           c.with_master.size() < size_t(std::max(1, limits_.max_unanswered))) {
      const size_t nl = c.inbox.find('\n', c.inbox_pos);
      const size_t end = nl == std::string::npos ? c.inbox.size() : nl;
      if (!c.discarding) {
        // An over-long line is answered as soon as it is known to be one and then skipped, never held.
        const size_t room = kMaxLineBytes + 1 - c.line.size();  // + 1: the '\r' of "\r\n"
        if (end - c.inbox_pos > room) {
          c.answerNow("error line too long (limit " + std::to_string(kMaxLineBytes) + " bytes)");
          c.line.clear();
          c.discarding = true;
        } else {
          c.line.append(c.inbox, c.inbox_pos, end - c.inbox_pos);
        }
      }
      if (nl == std::string::npos) {
        c.inbox_pos = c.inbox.size();
        break;
      }
      c.inbox_pos = nl + 1;
      if (c.discarding) {
        c.discarding = false;
        continue;
      }
      handleLine(c, c.line);
      c.line.clear();
    }
    if (c.inbox_pos == c.inbox.size() || c.closing) {
      c.inbox.clear();
      c.inbox_pos = 0;
    }
  };

  const auto readClient = [&](Client& c) {
    char buffer[kReadChunk];
    const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, 0);
    if (n > 0) {
      if (!c.lingering) c.inbox.append(buffer, size_t(n));
    } else if (n == 0) {
      // Lines still in the inbox are answered; a line cut off by the disconnect stays in `line` and is
      // dropped with the client: it did not finish saying it.
      c.read_closed = true;
      if (c.lingering) c.dead = true;
    } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      c.dead = true;
    }
  };

  const auto acceptClients = [&](int listener, Clock::time_point now) {
    for (;;) {
      const int fd = ::accept(listener, nullptr, nullptr);
      if (fd < 0) {
        if (errno == EINTR || errno == ECONNABORTED) continue;
        if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM)
          accept_paused_until = after(now, kAcceptPauseSeconds);
        return;  // EAGAIN: none left
      }
      try {
        setNonBlockingCloexec(fd);
      } catch (const RuntimeError&) {
        ::close(fd);
        continue;
      }
      if (clients.size() >= size_t(std::max(0, limits_.max_clients))) {
        const std::string msg =
            "error too many control clients (limit " + std::to_string(limits_.max_clients) + "); try later\n";
        [[maybe_unused]] const ssize_t n = ::send(fd, msg.data(), msg.size(), kSendFlags);
        ::close(fd);
        continue;
      }
      const ClientId id{++last_id};
      Client& c = clients[id];
      c.fd = fd;
      c.id = id;
      c.connected = now;
    }
  };

  for (;;) {
    const Clock::time_point now = Clock::now();
    bool stopping = false;
    {
      // The master's replies into their clients' queues, in line order.
      std::lock_guard lock(mutex_);
      stopping = stopping_;
      for (auto& [to, text] : replies_) {
        const auto it = clients.find(to.client);
        if (it == clients.end() || it->second.with_master.erase(to.line) == 0) continue;  // gone, or twice
        it->second.answer(to.line, std::move(text));
      }
      replies_.clear();
    }
    if (stopping) break;

    // Deadlines and what each client is owed, then who is closed.
    for (auto it = clients.begin(); it != clients.end();) {
      Client& c = it->second;
      if (token_ && !c.authenticated && !c.closing &&
          secondsUntil(after(c.connected, limits_.auth_timeout_s), now) <= 0)
        closeAfterReply(
            c, "error no token within " + seconds(limits_.auth_timeout_s) + " s; closing the connection");
      parseInbox(c);
      flush(c);
      if (c.unsent() > limits_.max_output_bytes) c.dead = true;  // it does not read its replies
      if (c.closing && !c.lingering && c.owesNothing()) {
        ::shutdown(c.fd, SHUT_WR);
        c.lingering = true;
        c.linger_deadline = after(now, kLingerSeconds);
      }
      if (c.lingering && (c.read_closed || now >= c.linger_deadline)) c.dead = true;
      if (!c.closing && c.read_closed && c.inbox.empty() && c.owesNothing()) c.dead = true;
      it = c.dead ? closeClient(it) : std::next(it);
    }
    {
      std::lock_guard lock(mutex_);
      client_count_ = clients.size();
      if (!arrivals.empty()) {
        for (Incoming& a : arrivals) incoming_.push_back(std::move(a));
        arrivals.clear();
        arrived_.notify_all();
      }
    }

    // What to wait for, and until when.
    fds.clear();
    polled.clear();
    fds.push_back({wake_read_, POLLIN, 0});
    const bool accepting = now >= accept_paused_until;
    if (accepting)
      for (const int fd : listeners_) fds.push_back({fd, POLLIN, 0});
    const size_t first_client = fds.size();
    double timeout_s = accepting ? -1 : secondsUntil(accept_paused_until, now);
    for (auto& [id, c] : clients) {
      short events = 0;
      const bool wants_input =
          c.inbox.empty() && !c.read_closed &&
          (c.lingering || c.with_master.size() < size_t(std::max(1, limits_.max_unanswered)));
      if (wants_input) events |= POLLIN;
      if (c.unsent() > 0) events |= POLLOUT;
      fds.push_back({c.fd, events, 0});
      polled.push_back(id);
      const auto deadline = [&](Clock::time_point t) {
        const double s = std::max(0.0, secondsUntil(t, now));
        timeout_s = timeout_s < 0 ? s : std::min(timeout_s, s);
      };
      if (c.lingering) deadline(c.linger_deadline);
      if (token_ && !c.authenticated && !c.closing) deadline(after(c.connected, limits_.auth_timeout_s));
    }
    const int timeout_ms = timeout_s < 0 ? -1 : int(std::ceil(std::min(timeout_s, 3600.0) * 1000));
    const int ready = ::poll(fds.data(), nfds_t(fds.size()), timeout_ms);
    if (ready < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError("control channel: poll failed: " + errnoText(errno));
    }

    if (fds[0].revents & POLLIN) {
      char drain[256];
      while (::read(wake_read_, drain, sizeof drain) > 0) {
      }
    }
    const Clock::time_point polled_at = Clock::now();
    for (size_t i = 1; i < first_client; ++i)
      if (fds[i].revents & POLLIN) acceptClients(fds[i].fd, polled_at);
    for (size_t i = first_client; i < fds.size(); ++i) {
      const short revents = fds[i].revents;
      if (revents == 0) continue;
      Client& c = clients.at(polled[i - first_client]);
      // POLLERR / POLLHUP: reset, or closed both ways; nothing can reach the client any more. (A client
      // that only closed its sending side is POLLIN and an EOF: it still gets its replies.)
      if (revents & (POLLERR | POLLHUP)) {
        c.dead = true;
        continue;
      }
      if (revents & POLLIN) readClient(c);
      if ((revents & POLLOUT) && !c.dead) flush(c);
    }
  }

  // Shutting down: whatever the master did not answer is answered now, and what is owed is sent for a
  // short while; then every connection closes.
  for (auto& [id, c] : clients) {
    for (const uint64_t n : c.with_master) c.answer(n, "error the server is shutting down");
    c.with_master.clear();
  }
  const Clock::time_point give_up = after(Clock::now(), limits_.shutdown_flush_s);
  for (;;) {
    fds.clear();
    polled.clear();
    for (auto& [id, c] : clients) {
      if (c.dead || c.unsent() == 0) continue;
      fds.push_back({c.fd, POLLOUT, 0});
      polled.push_back(id);
    }
    const double left = secondsUntil(give_up, Clock::now());
    if (fds.empty() || left <= 0) break;
    if (::poll(fds.data(), nfds_t(fds.size()), int(std::ceil(left * 1000))) < 0 && errno != EINTR) break;
    for (size_t i = 0; i < fds.size(); ++i)
      if (fds[i].revents) flush(clients.at(polled[i]));
  }
  closeAllClients();
}

}  // namespace tessera::control
