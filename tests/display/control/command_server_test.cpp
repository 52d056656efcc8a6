// The control channel's TCP server over real sockets on 127.0.0.1 (port 0): replies and their order,
// many clients, oversized and junk input, disconnects, the token, limits and shutdown. Every wait has a
// deadline, so a bug fails a check instead of hanging the test.
#include "display/control/command_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "support/catch.h"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <functional>
#include <random>
#include <thread>

#include "common/base/error.h"

using namespace tessera;
using namespace tessera::control;
using Catch::Contains;
using Catch::StartsWith;

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kTimeout = 5;  // seconds; far beyond what any step takes, short enough to fail fast

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Waits for a condition with a deadline (checking every few milliseconds); true if it came true.
bool eventually(const std::function<bool()>& condition, double timeout_s = kTimeout) {
  const auto start = Clock::now();
  while (!condition()) {
    if (since(start) > timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// A client socket with deadlines on every read and write.
class TestClient {
 public:
  explicit TestClient(int port, int receive_buffer_bytes = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(fd_ >= 0);
    if (receive_buffer_bytes > 0)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL) | O_NONBLOCK);
  }
  ~TestClient() { close(); }
  TestClient(const TestClient&) = delete;
  TestClient& operator=(const TestClient&) = delete;

  // Sends every byte, or returns false (connection reset, or no progress within the timeout).
  bool trySend(std::string_view bytes, double timeout_s = kTimeout) {
    const auto start = Clock::now();
    while (!bytes.empty()) {
      const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n > 0) {
        bytes.remove_prefix(size_t(n));
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
      if (since(start) > timeout_s) return false;
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 50);
    }
    return true;
  }
  void send(std::string_view bytes) { REQUIRE(trySend(bytes)); }

  // The next line without its newline; "<eof>" if the server closed, "<timeout>" if nothing came.
  std::string readLine(double timeout_s = kTimeout) {
    const auto start = Clock::now();
    for (;;) {
      if (const size_t nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (eof_) return "<eof>";
      const double left = timeout_s - since(start);
      if (left <= 0) return "<timeout>";
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, int(left * 1000) + 1) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n > 0)
        buffer_.append(chunk, size_t(n));
      else if (n == 0 || (errno != EAGAIN && errno != EINTR))
        eof_ = true;
    }
  }
  // True once the server has closed the connection and sent nothing more before.
  bool closedByServer(double timeout_s = kTimeout) { return readLine(timeout_s) == "<eof>"; }

  void shutdownWrite() { ::shutdown(fd_, SHUT_WR); }
  // Closes with a reset (SO_LINGER 0) instead of an orderly FIN.
  void reset() {
    const linger l{1, 0};
    setsockopt(fd_, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    close();
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  std::string buffer_;
  bool eof_ = false;
};

// The master's side in a test: the next command it receives, within the timeout.
class CommandQueue {
 public:
  explicit CommandQueue(CommandServer& server) : server_(server) {}
  Incoming next() {
    const auto start = Clock::now();
    while (pending_.empty()) {
      REQUIRE(since(start) < kTimeout);
      if (server_.wait(0.1))
        for (Incoming& in : server_.take()) pending_.push_back(std::move(in));
    }
    Incoming in = std::move(pending_.front());
    pending_.erase(pending_.begin());
    return in;
  }

 private:
  CommandServer& server_;
  std::vector<Incoming> pending_;
};

// A master that answers every command with "ok " and the command, and remembers what it saw.
class EchoMaster {
 public:
  explicit EchoMaster(CommandServer& server) : server_(server), thread_([this] { run(); }) {}
  ~EchoMaster() {
    stop_ = true;
    thread_.join();
  }
  std::vector<std::string> seen() {
    std::lock_guard lock(mutex_);
    return seen_;
  }

 private:
  void run() {
    while (!stop_)
      if (server_.wait(0.02))
        for (const Incoming& in : server_.take()) {
          {
            std::lock_guard lock(mutex_);
            seen_.push_back(in.text);
          }
          server_.reply(in.reply_to, "ok " + formatCommand(in.command));
        }
  }
  CommandServer& server_;
  std::mutex mutex_;
  std::vector<std::string> seen_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

TEST_CASE("a command reaches the master parsed, and its reply reaches the client") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  REQUIRE(server.port() > 0);
  CHECK(server.address() == "127.0.0.1:" + std::to_string(server.port()));
  TestClient client(server.port());
  client.send("camera azimuth 30\n");
  const Incoming in = master.next();
  REQUIRE(std::holds_alternative<CameraAzimuth>(in.command));
  CHECK(std::get<CameraAzimuth>(in.command).deg == 30);
  CHECK(in.text == "camera azimuth 30");
  CHECK(in.reply_to.line == 0);
  server.reply(in.reply_to, "ok azimuth 30");
  CHECK(client.readLine() == "ok azimuth 30");
  CHECK(server.clientCount() == 1);
}

TEST_CASE("malformed lines and help are answered by the server and never reach the master") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  TestClient client(server.port());
  client.send("camera zoom -1\r\nhelp\nfly away\n\nstats\r\n");
  CHECK_THAT(client.readLine(), StartsWith("error 'camera zoom' expects F > 0"));
  CHECK_THAT(client.readLine(), StartsWith("ok commands: camera azimuth DEG | "));
  CHECK_THAT(client.readLine(), StartsWith("error unknown command 'fly'"));
  CHECK_THAT(client.readLine(), StartsWith("error empty line"));
  // The first command the master sees is the fifth line, numbered 4 in the client's order.
  const Incoming in = master.next();
  CHECK(std::holds_alternative<Stats>(in.command));
  CHECK(in.reply_to.line == 4);
  server.reply(in.reply_to, "ok frame=1");
  CHECK(client.readLine() == "ok frame=1");
}

TEST_CASE("replies reach a client in the order of its lines, whenever the master gives them") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  TestClient client(server.port());
  client.send("snapshot a.png\nbogus\nstats\n");
  const Incoming snapshot = master.next();
  const Incoming stats = master.next();
  REQUIRE(std::holds_alternative<Snapshot>(snapshot.command));
  REQUIRE(std::holds_alternative<Stats>(stats.command));
  // The master answers stats first; the snapshot's answer comes later (when its poster is written).
  server.reply(stats.reply_to, "ok frame=7");
  server.reply(snapshot.reply_to, "ok a.png");
  CHECK(client.readLine() == "ok a.png");
  CHECK_THAT(client.readLine(), StartsWith("error unknown command 'bogus'"));
  CHECK(client.readLine() == "ok frame=7");
}

TEST_CASE("a second reply to the same line is dropped") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  TestClient client(server.port());
  client.send("stats\nstop\n");
  const Incoming first = master.next();
  server.reply(first.reply_to, "ok one");
  server.reply(first.reply_to, "ok one again");
  server.reply(master.next().reply_to, "ok two");
  CHECK(client.readLine() == "ok one");
  CHECK(client.readLine() == "ok two");
}

TEST_CASE("a reply is one line starting with ok or error") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  TestClient client(server.port());
  client.send("stats\nstats\n");
  const Incoming in = master.next();
  CHECK_THROWS_AS(server.reply(in.reply_to, "fine"), RuntimeError);
  CHECK_THROWS_AS(server.reply(in.reply_to, "okay"), RuntimeError);
  server.reply(in.reply_to, "ok a\nb\r");
  server.reply(master.next().reply_to, "ok");
  CHECK(client.readLine() == "ok a b ");
  CHECK(client.readLine() == "ok");
}

TEST_CASE("several clients are served at once, each with its own replies") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  EchoMaster master(server);
  constexpr int kClients = 12;
  std::vector<std::unique_ptr<TestClient>> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(std::make_unique<TestClient>(server.port()));
  CHECK(eventually([&] { return server.clientCount() == kClients; }));
  // Interleaved: every client has a line in flight before any reads.
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < kClients; ++i)
      clients[i]->send("field f" + std::to_string(i) + "_" + std::to_string(round) + "\n");
    for (int i = 0; i < kClients; ++i)
      CHECK(clients[i]->readLine() == "ok field f" + std::to_string(i) + "_" + std::to_string(round));
  }
  clients.clear();
  CHECK(eventually([&] { return server.clientCount() == 0; }));
}

TEST_CASE("an oversized line gets the error and the connection still works") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  EchoMaster master(server);
  TestClient client(server.port());

  SECTION("just over the limit, then a command") {
    client.send("field " + std::string(kMaxLineBytes - 5, 'a') + "\nstats\n");
    CHECK(client.readLine() == "error line too long (limit 4096 bytes)");
    CHECK(client.readLine() == "ok stats");
  }
  SECTION("exactly at the limit, with \\n or \\r\\n") {
    const std::string name(kMaxLineBytes - 6, 'b');
    client.send("field " + name + "\nfield " + name + "\r\n");
    CHECK(client.readLine() == "ok field " + name);
    CHECK(client.readLine() == "ok field " + name);
  }
  SECTION("a line of 16 MiB is refused before it ends, and is not buffered") {
    // The error arrives while the line is still being sent: the server answers as soon as the limit is
    // passed, and discards the rest instead of holding it.
    client.send(std::string(64 * 1024, 'x'));
    CHECK(client.readLine() == "error line too long (limit 4096 bytes)");
    const std::string chunk(1 << 20, 'y');
    for (int i = 0; i < 16; ++i) client.send(chunk);
    client.send("\nquit\n");
    CHECK(client.readLine() == "ok quit");
    CHECK(master.seen() == std::vector<std::string>{"quit"});
  }
}

TEST_CASE("a client that disconnects mid-line is dropped harmlessly") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  EchoMaster master(server);
  {
    TestClient quitter(server.port());
    quitter.send("stats\ncamera azim");
    CHECK(quitter.readLine() == "ok stats");
  }
  CHECK(eventually([&] { return server.clientCount() == 0; }));
  TestClient next(server.port());
  next.send("camera azimuth 5\n");
  CHECK(next.readLine() == "ok camera azimuth 5");
  // The cut-off line never reached the master.
  CHECK(master.seen() == std::vector<std::string>{"stats", "camera azimuth 5"});
}

TEST_CASE("a client that closes its sending side still gets its replies, then the server closes") {
  // printf '...' | nc -N: the client's EOF follows its lines at once, and the answers come later.
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  TestClient client(server.port());
  client.send("snapshot late.png\nstats\n");
  client.shutdownWrite();
  const Incoming snapshot = master.next();
  const Incoming stats = master.next();
  server.reply(stats.reply_to, "ok frame=1");
  server.reply(snapshot.reply_to, "ok late.png");
  CHECK(client.readLine() == "ok late.png");
  CHECK(client.readLine() == "ok frame=1");
  CHECK(client.closedByServer());
  CHECK(eventually([&] { return server.clientCount() == 0; }));
}

TEST_CASE("binary junk gets error replies and changes nothing") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  EchoMaster master(server);
  TestClient client(server.port());
  std::mt19937 rng(9);
  std::string junk(256 * 1024, '\0');
  for (char& c : junk) c = char(rng() & 0xff);
  junk += std::string("\0\0\xff\xfe", 4) + "\n";
  size_t lines = 0;
  for (const char c : junk) lines += c == '\n';
  client.send(junk);
  client.send("stats\n");
  // One reply per line: each an error (random lines do not spell a command), then the stats.
  for (size_t i = 0; i < lines; ++i) {
    const std::string reply = client.readLine();
    INFO("reply " << i << " of " << lines);
    REQUIRE_THAT(reply, StartsWith("error "));
    for (const char c : reply) REQUIRE((c >= 0x20 && c < 0x7f));
  }
  CHECK(client.readLine() == "ok stats");
  CHECK(master.seen() == std::vector<std::string>{"stats"});
}

TEST_CASE("a thousand connects and disconnects leave the server serving") {
  // Connections wait in the listen backlog faster than the server reaps them, so the client limit would
  // turn the last client away while closed ones still hold slots; this test is about churn, not limits.
  CommandServerLimits limits;
  limits.max_clients = 2000;
  CommandServer server("127.0.0.1", 0, std::nullopt, limits);
  EchoMaster master(server);
  for (int i = 0; i < 1000; ++i) {
    TestClient c(server.port());
    if (i % 3 == 1) c.send("stats");        // cut off mid-line
    if (i % 3 == 2) c.send("stats\nstop");  // a command whose reply finds the client gone
  }
  TestClient client(server.port());
  client.send("quit\n");
  CHECK(client.readLine() == "ok quit");
  CHECK(eventually([&] { return server.clientCount() == 1; }, 20));
}

TEST_CASE("a reply after the client left is dropped") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  CommandQueue master(server);
  ReplyTo gone;
  {
    TestClient client(server.port());
    client.send("snapshot later.png\n");
    gone = master.next().reply_to;
    SECTION("the client closed: the server cannot tell it from a half-close until the reply fails") {}
    SECTION("the client reset the connection: the server drops it at once") {
      client.reset();
      CHECK(eventually([&] { return server.clientCount() == 0; }));
    }
  }
  server.reply(gone, "ok later.png");
  CHECK(eventually([&] { return server.clientCount() == 0; }));
  // The next client is a new id and starts its own line numbers; the old reply does not reach it.
  TestClient next(server.port());
  next.send("stats\n");
  const Incoming in = master.next();
  CHECK(in.reply_to.client != gone.client);
  CHECK(in.reply_to.line == 0);
  server.reply(in.reply_to, "ok frame=2");
  CHECK(next.readLine() == "ok frame=2");
}

TEST_CASE("with a token, nothing but the token is accepted first") {
  CommandServer server("127.0.0.1", 0, std::string("s3cr3t-Token"));
  EchoMaster master(server);

  SECTION("commands before the token are refused and change nothing; the right token opens") {
    TestClient client(server.port());
    client.send("stats\nhelp\ncamera zoom -1\ntoken\nstats\n");
    for (int i = 0; i < 5; ++i)
      CHECK(client.readLine() == "error not authenticated: send 'token VALUE' first");
    client.send("token s3cr3t-Token\nstats\n");
    CHECK(client.readLine() == "ok authenticated");
    CHECK(client.readLine() == "ok stats");
    CHECK(master.seen() == std::vector<std::string>{"stats"});
  }
  SECTION("a wrong token is refused and the connection closed, even with more lines behind it") {
    TestClient client(server.port());
    client.send("token s3cr3t-Toke\nstats\nquit\n");
    CHECK(client.readLine() == "error wrong token; closing the connection");
    CHECK(client.closedByServer());
    CHECK(master.seen().empty());
  }
  SECTION("a token longer than the right one is wrong") {
    TestClient client(server.port());
    client.send("token s3cr3t-Token2\n");
    CHECK(client.readLine() == "error wrong token; closing the connection");
    CHECK(client.closedByServer());
  }
  SECTION("each connection authenticates for itself") {
    TestClient a(server.port()), b(server.port());
    a.send("token s3cr3t-Token\nstats\n");
    CHECK(a.readLine() == "ok authenticated");
    CHECK(a.readLine() == "ok stats");
    b.send("stats\n");
    CHECK(b.readLine() == "error not authenticated: send 'token VALUE' first");
  }
}

TEST_CASE("a client that never sends the token is dropped after the timeout") {
  CommandServerLimits limits;
  limits.auth_timeout_s = 0.2;
  CommandServer server("127.0.0.1", 0, std::string("tok"), limits);
  TestClient client(server.port());
  CHECK(client.readLine() == "error no token within 0.2 s; closing the connection");
  CHECK(client.closedByServer());
  client.close();  // else the server drains the connection for a while in case more input is coming
  CHECK(eventually([&] { return server.clientCount() == 0; }));
}

TEST_CASE("without a token configured, a token line is acknowledged and nothing else changes") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  EchoMaster master(server);
  TestClient client(server.port());
  client.send("token anything\nstats\n");
  CHECK(client.readLine() == "ok this server needs no token");
  CHECK(client.readLine() == "ok stats");
}

TEST_CASE("a non-loopback address is refused without a token") {
  CHECK_THROWS_MATCHES(
      CommandServer("0.0.0.0", 0, std::nullopt), InputError,
      Catch::Message("a non-loopback --control address needs --token-file (0.0.0.0 is 0.0.0.0; "
                     "without a token only 127.0.0.1, ::1 or localhost are allowed)"));
  // With a token it binds, and a client (even from loopback) must authenticate.
  CommandServer server("0.0.0.0", 0, std::string("tok"));
  CHECK(server.address() == "0.0.0.0:" + std::to_string(server.port()));
  TestClient client(server.port());
  client.send("stats\n");
  CHECK(client.readLine() == "error not authenticated: send 'token VALUE' first");
}

TEST_CASE("loopback by any name needs no token") {
  for (const char* host : {"127.0.0.1", "localhost", "127.0.0.2"}) {
    INFO(host);
    CommandServer server(host, 0, std::nullopt);
    CHECK(server.port() > 0);
  }
}

TEST_CASE("bad addresses and tokens are refused with a reason") {
  CHECK_THROWS_WITH(CommandServer("", 0, std::nullopt), Contains("needs a host"));
  CHECK_THROWS_WITH(CommandServer("bad host", 0, std::nullopt), Contains("'bad host' is not a host name"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", -1, std::nullopt), Contains("port must be in [0, 65535]"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", 65536, std::nullopt), Contains("found 65536"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", 0, std::string()), Contains("token is empty"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", 0, std::string("two words")), Contains("one word"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", 0, std::string("tok\n")), Contains("one word"));
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", 0, std::string(kMaxLineBytes, 't')), Contains("at most 4090"));
}

TEST_CASE("a port in use is an error that says so") {
  CommandServer first("127.0.0.1", 0, std::nullopt);
  const std::string where = "127.0.0.1:" + std::to_string(first.port());
  CHECK_THROWS_AS(CommandServer("127.0.0.1", first.port(), std::nullopt), RuntimeError);
  CHECK_THROWS_WITH(CommandServer("127.0.0.1", first.port(), std::nullopt),
                    Contains("cannot listen for control commands on " + where) && Contains("in use"));
}

TEST_CASE("an address that is not this host's is an error that says so") {
  // 192.0.2.1 is TEST-NET-1 (RFC 5737): never a local address.
  CHECK_THROWS_AS(CommandServer("192.0.2.1", 0, std::string("tok")), RuntimeError);
  CHECK_THROWS_WITH(
      CommandServer("192.0.2.1", 0, std::string("tok")),
      Contains("cannot listen for control commands on 192.0.2.1:0") && Contains("not one of this host's"));
}

TEST_CASE("too many clients: the one over the limit is told and closed") {
  CommandServerLimits limits;
  limits.max_clients = 2;
  CommandServer server("127.0.0.1", 0, std::nullopt, limits);
  EchoMaster master(server);
  TestClient a(server.port()), b(server.port());
  CHECK(eventually([&] { return server.clientCount() == 2; }));
  TestClient c(server.port());
  CHECK(c.readLine() == "error too many control clients (limit 2); try later");
  CHECK(c.closedByServer());
  a.send("stats\n");
  CHECK(a.readLine() == "ok stats");
}

TEST_CASE("a client that does not read its replies is dropped, and does not hold up anyone") {
  CommandServerLimits limits;
  limits.max_output_bytes = 64 * 1024;
  CommandServer server("127.0.0.1", 0, std::nullopt, limits);
  EchoMaster master(server);
  TestClient other(server.port());
  TestClient sink(server.port(), 4096);
  // Each "help" is answered by the server with a line ~80 times longer: the replies pile up until the
  // buffers between us and the server are full, then past the cap, and the server drops the client.
  std::string helps;
  for (int i = 0; i < 8192; ++i) helps += "help\n";
  bool dropped = false;
  for (int i = 0; i < 2000 && !dropped; ++i) dropped = !sink.trySend(helps, 1);
  CHECK(dropped);
  CHECK(eventually([&] { return server.clientCount() == 1; }));
  other.send("stats\n");
  CHECK(other.readLine() == "ok stats");
}

TEST_CASE("a client far ahead of the master is not read until the master catches up") {
  CommandServerLimits limits;
  limits.max_unanswered = 4;
  CommandServer server("127.0.0.1", 0, std::nullopt, limits);
  CommandQueue master(server);
  TestClient client(server.port());
  for (int i = 0; i < 10; ++i) client.send("camera orbit " + std::to_string(i) + "\n");
  std::vector<Incoming> taken;
  for (int i = 0; i < 4; ++i) taken.push_back(master.next());
  // No fifth while four are unanswered (correct code never delivers one, so this cannot fail falsely).
  CHECK(!server.wait(0.2));
  for (const Incoming& in : taken) server.reply(in.reply_to, "ok " + formatCommand(in.command));
  for (int i = 4; i < 10; ++i) {
    const Incoming in = master.next();
    CHECK(std::get<CameraOrbit>(in.command).deg == i);
    server.reply(in.reply_to, "ok " + formatCommand(in.command));
  }
  for (int i = 0; i < 10; ++i) CHECK(client.readLine() == "ok camera orbit " + std::to_string(i));
}

TEST_CASE("wait returns when a command arrives, and after its timeout otherwise") {
  CommandServer server("127.0.0.1", 0, std::nullopt);
  auto start = Clock::now();
  CHECK(!server.wait(0.05));
  CHECK(since(start) >= 0.04);
  CHECK(!server.wait(0));
  CHECK(!server.wait(-1));
  CHECK(server.take().empty());
  TestClient client(server.port());
  bool sent = false;  // Catch's assertions are for the main thread only
  std::thread sender([&] { sent = client.trySend("stats\n"); });
  start = Clock::now();
  CHECK(server.wait(kTimeout));
  CHECK(since(start) < kTimeout);
  sender.join();
  CHECK(sent);
  CHECK(server.take().size() == 1);
}

TEST_CASE("shutdown delivers the replies given and answers what was not") {
  TestClient* raw = nullptr;
  std::unique_ptr<TestClient> client;
  {
    CommandServer server("127.0.0.1", 0, std::nullopt);
    CommandQueue master(server);
    client = std::make_unique<TestClient>(server.port());
    raw = client.get();
    raw->send("snapshot never.png\nquit\n");
    const Incoming snapshot = master.next();
    const Incoming quit = master.next();
    CHECK(std::holds_alternative<Snapshot>(snapshot.command));
    server.reply(quit.reply_to, "ok quitting");
    // The server goes at once, as it does when the master ends the job after "quit".
  }
  CHECK(raw->readLine() == "error the server is shutting down");
  CHECK(raw->readLine() == "ok quitting");
  CHECK(raw->closedByServer());
}
