// The in-process communicator group: one thread per rank. Catch2 assertions are not thread-safe, so
// each rank's thread only records what it saw; the checks run on the main thread after the join.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <string>
#include <thread>

#include "support/catch.h"

#include "common/base/error.h"
#include "common/comm/communicator.h"

using namespace tessera;
using Clock = std::chrono::steady_clock;

namespace {

// Runs `body(comm)` on one thread per rank and returns each rank's exception (or null).
std::vector<std::exception_ptr> runGroup(int size, const std::function<void(Communicator&)>& body) {
  auto group = makeLocalGroup(size);
  std::vector<std::exception_ptr> errors(size);
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r) {
    threads.emplace_back([&, r] {
      try {
        body(*group[r]);
      } catch (...) {
        errors[r] = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  return errors;
}

void requireNoErrors(const std::vector<std::exception_ptr>& errors) {
  for (size_t r = 0; r < errors.size(); ++r) {
    if (!errors[r]) continue;
    try {
      std::rethrow_exception(errors[r]);
    } catch (const std::exception& e) {
      FAIL("rank " << r << " threw: " << e.what());
    } catch (...) {
      FAIL("rank " << r << " threw a non-standard exception");
    }
  }
}

std::vector<uint8_t> bytes(std::initializer_list<int> values) {
  std::vector<uint8_t> out;
  for (int v : values) out.push_back(static_cast<uint8_t>(v));
  return out;
}

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

TEST_CASE("a message reaches its destination with its source, tag and bytes") {
  constexpr int n = 3;
  std::vector<std::vector<Message>> received(n);
  requireNoErrors(runGroup(n, [&](Communicator& c) {
    for (int dest = 0; dest < n; ++dest) {
      if (dest != c.rank()) c.send(dest, 10 + c.rank(), bytes({c.rank(), dest, 42}));
    }
    for (int source = 0; source < n; ++source) {
      if (source == c.rank()) continue;
      Message m;
      if (c.receive(10 + source, m, 10.0, source)) received[c.rank()].push_back(std::move(m));
    }
  }));
  for (int r = 0; r < n; ++r) {
    REQUIRE(received[r].size() == n - 1);
    for (const Message& m : received[r]) {
      CHECK(m.tag == 10 + m.source);
      CHECK(m.payload == bytes({m.source, r, 42}));
    }
  }
}

TEST_CASE("receive selects by tag and by source and leaves other messages queued") {
  std::vector<Message> got(3);
  std::vector<bool> later_found(2, true);
  requireNoErrors(runGroup(3, [&](Communicator& c) {
    if (c.rank() == 0) {
      c.send(1, 1, bytes({'a'}));
      c.send(1, 2, bytes({'b'}));
    } else if (c.rank() == 2) {
      c.send(1, 1, bytes({'c'}));
    }
    c.barrier();  // every message is queued at rank 1 before it starts receiving
    if (c.rank() != 1) return;
    c.receive(2, got[0], 1.0, kAnySource);
    c.receive(1, got[1], 1.0, 2);
    c.receive(1, got[2], 1.0, kAnySource);
    Message none;
    later_found[0] = c.receive(1, none, 0.0, kAnySource);
    later_found[1] = c.receive(2, none, 0.0, 0);
  }));
  CHECK(got[0].payload == bytes({'b'}));
  CHECK(got[0].source == 0);
  CHECK(got[1].payload == bytes({'c'}));
  CHECK(got[1].source == 2);
  CHECK(got[2].payload == bytes({'a'}));
  CHECK(got[2].tag == 1);
  CHECK_FALSE(later_found[0]);
  CHECK_FALSE(later_found[1]);
}

TEST_CASE("messages from one rank with one tag arrive in the order they were sent") {
  constexpr int count = 2000;
  std::vector<int> order5, order6;
  requireNoErrors(runGroup(2, [&](Communicator& c) {
    if (c.rank() == 0) {
      // Interleave two tags so that a receiver draining one tag must skip over the other.
      for (int i = 0; i < count; ++i) {
        const auto seq = bytes({i & 0xff, (i >> 8) & 0xff});
        c.send(1, 5, seq);
        c.send(1, 6, seq);
      }
      return;
    }
    // Receiving concurrently with the sends: order must hold while the queue is still growing.
    Message m;
    for (int i = 0; i < count; ++i) {
      if (!c.receive(5, m, 10.0, 0)) return;
      order5.push_back(m.payload[0] | (m.payload[1] << 8));
    }
    for (int i = 0; i < count; ++i) {
      if (!c.receive(6, m, 10.0, kAnySource)) return;
      order6.push_back(m.payload[0] | (m.payload[1] << 8));
    }
  }));
  REQUIRE(order5.size() == count);
  REQUIRE(order6.size() == count);
  for (int i = 0; i < count; ++i) {
    CHECK(order5[i] == i);
    CHECK(order6[i] == i);
  }
}

TEST_CASE("an any-source receive takes messages from every rank, including itself") {
  constexpr int n = 5;
  std::vector<Message> at_root;
  requireNoErrors(runGroup(n, [&](Communicator& c) {
    c.send(0, 3, bytes({c.rank(), c.rank() * 2}));
    if (c.rank() != 0) return;
    for (int i = 0; i < n; ++i) {
      Message m;
      if (c.receive(3, m, 10.0)) at_root.push_back(std::move(m));
    }
  }));
  REQUIRE(at_root.size() == n);
  std::vector<int> sources;
  for (const Message& m : at_root) {
    sources.push_back(m.source);
    CHECK(m.payload == bytes({m.source, m.source * 2}));
  }
  std::sort(sources.begin(), sources.end());
  CHECK(sources == std::vector<int>{0, 1, 2, 3, 4});
}

TEST_CASE("a receive with nothing to match returns false after about its timeout") {
  auto group = makeLocalGroup(2);
  Message m;
  SECTION("a short timeout") {
    const auto start = Clock::now();
    CHECK_FALSE(group[0]->receive(1, m, 0.15));
    const double elapsed = secondsSince(start);
    CHECK(elapsed >= 0.15);
    CHECK(elapsed < 0.15 + 0.5);
  }
  SECTION("a zero timeout only looks") {
    const auto start = Clock::now();
    CHECK_FALSE(group[0]->receive(1, m, 0.0));
    CHECK(secondsSince(start) < 0.1);
  }
  SECTION("a message with another tag or from another source does not match") {
    group[1]->send(0, 2, bytes({1}));
    group[0]->send(0, 1, bytes({2}));
    CHECK_FALSE(group[0]->receive(1, m, 0.05, 1));
    CHECK(group[0]->receive(2, m, 0.05, 1));
    CHECK(group[0]->receive(1, m, 0.05, 0));
  }
}

TEST_CASE("a message that arrives during a wait ends the wait at once") {
  double waited = -1;
  bool found = false;
  requireNoErrors(runGroup(2, [&](Communicator& c) {
    if (c.rank() == 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      c.send(0, 9, bytes({7}));
      return;
    }
    Message m;
    const auto start = Clock::now();
    found = c.receive(9, m, 20.0);
    waited = secondsSince(start);
  }));
  CHECK(found);
  CHECK(waited >= 0.04);
  CHECK(waited < 5.0);
}

TEST_CASE("broadcast and barrier can be used many times in a row") {
  const int n = GENERATE(1, 2, 5);
  constexpr int rounds = 300;
  std::vector<std::vector<std::vector<uint8_t>>> seen(n);
  std::atomic<int> arrivals{0};
  std::vector<int> early_leavers(n, 0);
  auto payload = [](int round) {
    std::vector<uint8_t> v(static_cast<size_t>(round % 7));  // includes empty broadcasts
    for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<uint8_t>(round * 31 + i);
    return v;
  };
  requireNoErrors(runGroup(n, [&](Communicator& c) {
    for (int round = 0; round < rounds; ++round) {
      const int root = round % n;
      // Non-roots start with junk that the broadcast must replace.
      std::vector<uint8_t> data = c.rank() == root ? payload(round) : std::vector<uint8_t>(9, 0xee);
      c.broadcast(data, root);
      seen[c.rank()].push_back(data);
      ++arrivals;
      c.barrier();
      // Nobody may leave barrier k before all n ranks arrived at it.
      if (arrivals.load() < (round + 1) * n) ++early_leavers[c.rank()];
    }
  }));
  for (int r = 0; r < n; ++r) {
    CHECK(early_leavers[r] == 0);
    REQUIRE(seen[r].size() == rounds);
    for (int round = 0; round < rounds; ++round) CHECK(seen[r][round] == payload(round));
  }
}

TEST_CASE("back-to-back broadcasts from a root that does not wait reach every rank in order") {
  constexpr int n = 3;
  std::vector<std::vector<int>> firsts(n);
  requireNoErrors(runGroup(n, [&](Communicator& c) {
    for (int i = 0; i < 50; ++i) {
      std::vector<uint8_t> data = c.rank() == 2 ? bytes({i}) : std::vector<uint8_t>{};
      c.broadcast(data, 2);
      firsts[c.rank()].push_back(data.empty() ? -1 : data[0]);
      // Rank 0 lags behind so the root runs ahead by many broadcasts.
      if (c.rank() == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }));
  for (int r = 0; r < n; ++r) {
    REQUIRE(firsts[r].size() == 50);
    for (int i = 0; i < 50; ++i) CHECK(firsts[r][i] == i);
  }
}

TEST_CASE("abort on one rank unblocks the other ranks, whose calls throw GroupAborted") {
  constexpr int n = 4;
  std::vector<int> codes(n, -1);
  std::vector<double> waited(n, -1);
  const auto start = Clock::now();
  auto errors = runGroup(n, [&](Communicator& c) {
    try {
      Message m;
      switch (c.rank()) {
        case 0:
          c.receive(1, m, 30.0);
          break;  // a long receive
        case 1:
          c.receive(1, m, 1e300, 3);
          break;  // "forever"
        case 2:
          c.barrier();
          break;  // a collective that cannot complete
        case 3:
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          c.abort(7);
      }
    } catch (const GroupAborted& e) {
      codes[c.rank()] = e.exit_code;
      waited[c.rank()] = secondsSince(start);
    }
  });
  requireNoErrors(errors);
  for (int r = 0; r < n; ++r) {
    INFO("rank " << r);
    CHECK(codes[r] == 7);
    CHECK(waited[r] < 5.0);
  }
  CHECK(waited[0] >= 0.09);
}

TEST_CASE("after an abort every call on every rank throws GroupAborted with the first code") {
  auto group = makeLocalGroup(2);
  CHECK_THROWS_AS(group[0]->abort(5), GroupAborted);
  CHECK_THROWS_AS(group[1]->abort(6), GroupAborted);  // a second abort keeps the first code
  std::vector<uint8_t> data;
  Message m;
  try {
    group[1]->send(0, 1, data);
    FAIL("send after abort did not throw");
  } catch (const GroupAborted& e) {
    CHECK(e.exit_code == 5);
  }
  CHECK_THROWS_AS(group[0]->receive(1, m, 0.0), GroupAborted);
  CHECK_THROWS_AS(group[1]->broadcast(data, 0), GroupAborted);
  CHECK_THROWS_AS(group[0]->barrier(), GroupAborted);
  CHECK_THROWS_AS(group[0]->flushSends(), GroupAborted);
}

TEST_CASE("byte counters count sent payloads and received messages and broadcasts") {
  constexpr int n = 3;
  std::vector<uint64_t> sent(n), received(n);
  requireNoErrors(runGroup(n, [&](Communicator& c) {
    if (c.rank() == 0) {
      c.send(1, 1, std::vector<uint8_t>(10));
      c.send(1, 1, std::vector<uint8_t>{});
      c.send(0, 1, std::vector<uint8_t>(5));
      c.send(2, 1, std::vector<uint8_t>(1000));
    }
    Message m;
    const int expected_messages = c.rank() == 1 ? 2 : 1;
    for (int i = 0; i < expected_messages; ++i) c.receive(1, m, 10.0);
    std::vector<uint8_t> data(c.rank() == 1 ? 100 : 0);
    c.broadcast(data, 1);
    c.flushSends();
    sent[c.rank()] = c.bytesSent();
    received[c.rank()] = c.bytesReceived();
  }));
  CHECK(sent == std::vector<uint64_t>{1015, 0, 0});
  // The root of a broadcast does not receive it.
  CHECK(received == std::vector<uint64_t>{5 + 100, 10, 1000 + 100});
}

TEST_CASE("bad ranks and tags are reported with the rank that made the call") {
  auto group = makeLocalGroup(3);
  const std::vector<uint8_t> data{1};
  Message m;
  CHECK_THROWS_WITH(group[1]->send(3, 0, data), Catch::Contains("rank 1") &&
                                                    Catch::Contains("send to rank 3") &&
                                                    Catch::Contains("0..2"));
  CHECK_THROWS_WITH(group[0]->send(1, -2, data), Catch::Contains("tags must be >= 0"));
  CHECK_THROWS_WITH(group[2]->receive(0, m, 0.0, 7), Catch::Contains("receive from rank 7"));
  CHECK_THROWS_AS(makeLocalGroup(0), RuntimeError);
}

TEST_CASE("ranks that disagree on a broadcast's root get an error instead of a hang") {
  std::vector<std::string> messages(2);
  auto errors = runGroup(2, [&](Communicator& c) {
    std::vector<uint8_t> data{static_cast<uint8_t>(c.rank())};
    c.broadcast(data, c.rank());  // each rank believes it is the root
  });
  int failures = 0;
  for (auto& e : errors) {
    if (!e) continue;
    ++failures;
    try {
      std::rethrow_exception(e);
    } catch (const RuntimeError& err) {
      CHECK_THAT(err.what(), Catch::Contains("two roots"));
    }
  }
  CHECK(failures == 1);
}
