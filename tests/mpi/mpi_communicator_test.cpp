// The MPI communicator's wiring, run under mpirun by CTest (not Catch: every rank is its own process).
// Usage: mpi_communicator_test <expected number of ranks>. Each rank prints what failed, prefixed with its
// rank, and exits non-zero if anything did; mpirun then exits non-zero. Receives carry timeouts so a
// failure on one rank shows up as failures, not as a hang, on the others.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "common/base/error.h"
#include "common/mpi/mpi_communicator.h"

#define OMPI_SKIP_MPICXX 1
#include <mpi.h>  // only for MPI_Error_string of the error the bad-send test expects

using namespace tessera;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kReceiveTimeoutS = 20.0;

struct Checker {
  int rank = -1;
  int failures = 0;
  int checks = 0;
  void check(bool ok, const std::string& what) {
    ++checks;
    if (ok) return;
    ++failures;
    std::fprintf(stderr, "rank %d: FAILED: %s\n", rank, what.c_str());
  }
};

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::vector<uint8_t> pattern(size_t n, int seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>((i * 131 + static_cast<size_t>(seed) * 7) >> 3);
  return v;
}

// Every rank sends to every rank (itself included) three messages with tag 100 and one with tag 101;
// taking tag 101 first skips the queued tag-100 messages, which must then come in sending order.
void testPointToPoint(MpiCommunicator& c, Checker& k) {
  const int n = c.size();
  for (int dest = 0; dest < n; ++dest) {
    for (int i = 0; i < 3; ++i) {
      const std::vector<uint8_t> data{static_cast<uint8_t>(c.rank()), static_cast<uint8_t>(dest),
                                      static_cast<uint8_t>(i)};
      c.send(dest, 100, data);
    }
    c.send(dest, 101, std::vector<uint8_t>{static_cast<uint8_t>(c.rank()), 0xab});
  }
  Message m;
  for (int source = 0; source < n; ++source) {
    const std::string from = " from rank " + std::to_string(source);
    if (!c.receive(101, m, kReceiveTimeoutS, source)) {
      k.check(false, "point-to-point: tag 101" + from + " arrived");
      continue;
    }
    k.check(m.source == source && m.tag == 101, "point-to-point: tag 101 message has its source and tag");
    k.check(m.payload == std::vector<uint8_t>{static_cast<uint8_t>(source), 0xab},
            "point-to-point: tag 101 payload" + from);
  }
  for (int source = 0; source < n; ++source) {
    for (int i = 0; i < 3; ++i) {
      const bool got = c.receive(100, m, kReceiveTimeoutS, source);
      k.check(got, "point-to-point: tag 100 message " + std::to_string(i) + " from rank " +
                       std::to_string(source));
      if (!got) continue;
      const std::vector<uint8_t> expected{static_cast<uint8_t>(source), static_cast<uint8_t>(c.rank()),
                                          static_cast<uint8_t>(i)};
      k.check(m.payload == expected, "point-to-point: messages from rank " + std::to_string(source) +
                                         " with one tag arrive in sending order (message " +
                                         std::to_string(i) + ")");
    }
  }
}

void testAnySource(MpiCommunicator& c, Checker& k) {
  const int root = c.size() - 1;
  c.send(root, 200, std::vector<uint8_t>{static_cast<uint8_t>(c.rank()), 0x5a});
  if (c.rank() != root) return;
  std::vector<int> sources;
  Message m;
  for (int i = 0; i < c.size(); ++i) {
    if (!c.receive(200, m, kReceiveTimeoutS)) break;
    sources.push_back(m.source);
    k.check(m.payload == std::vector<uint8_t>{static_cast<uint8_t>(m.source), 0x5a},
            "any-source: payload matches its source " + std::to_string(m.source));
  }
  std::sort(sources.begin(), sources.end());
  std::vector<int> all(c.size());
  for (int r = 0; r < c.size(); ++r) all[r] = r;
  k.check(sources == all, "any-source: one message from every rank, the receiver included");
}

void testTimeouts(MpiCommunicator& c, Checker& k) {
  Message m;
  auto start = Clock::now();
  const bool got = c.receive(300, m, 0.2);
  const double elapsed = secondsSince(start);
  k.check(!got, "timeout: a receive with nothing to match returns false");
  k.check(elapsed >= 0.2 && elapsed < 1.5,
          "timeout: a 0.2 s receive returns after 0.2..1.5 s, took " + std::to_string(elapsed) + " s");
  start = Clock::now();
  k.check(!c.receive(300, m, 0.0), "timeout: a zero-timeout receive with nothing to match returns false");
  k.check(secondsSince(start) < 0.5, "timeout: a zero-timeout receive returns at once");

  // A message that arrives during a long wait ends it promptly (the back-off is capped).
  if (c.rank() == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    c.send(1, 301, std::vector<uint8_t>{1, 2, 3});
  } else if (c.rank() == 1) {
    start = Clock::now();
    const bool woke = c.receive(301, m, kReceiveTimeoutS, 0);
    const double waited = secondsSince(start);
    k.check(woke && m.payload == std::vector<uint8_t>{1, 2, 3},
            "timeout: a message during a wait is received");
    k.check(waited < 2.0,
            "timeout: the wait ends soon after the message arrives, took " + std::to_string(waited) + " s");
  }
}

void testLargeMessages(MpiCommunicator& c, Checker& k) {
  constexpr size_t kBytes = 10u << 20;
  const int next = (c.rank() + 1) % c.size();
  const int prev = (c.rank() + c.size() - 1) % c.size();
  c.send(next, 400, pattern(kBytes, c.rank()));
  Message m;
  const bool got = c.receive(400, m, kReceiveTimeoutS, prev);
  k.check(got && m.payload == pattern(kBytes, prev),
          "large: 10 MB from rank " + std::to_string(prev) + " intact");
  c.flushSends();
  k.check(c.pendingSends() == 0, "large: flushSends leaves no pending send");
}

void testBroadcast(MpiCommunicator& c, Checker& k) {
  std::vector<uint8_t> empty = c.rank() == 1 ? std::vector<uint8_t>{} : std::vector<uint8_t>(17, 0xee);
  c.broadcast(empty, 1);
  k.check(empty.empty(), "broadcast: a 0-byte broadcast empties every rank's buffer");

  const int root = c.size() - 1;
  std::vector<uint8_t> big = c.rank() == root ? pattern(10u << 20, 99) : std::vector<uint8_t>(3, 0);
  c.broadcast(big, root);
  k.check(big == pattern(10u << 20, 99), "broadcast: 10 MB from the last rank arrives intact");

  bool all_small_ok = true;
  for (int round = 0; round < 50; ++round) {
    const int r = round % c.size();
    std::vector<uint8_t> data =
        c.rank() == r ? pattern(static_cast<size_t>(round % 5), round) : std::vector<uint8_t>{};
    c.broadcast(data, r);
    all_small_ok = all_small_ok && data == pattern(static_cast<size_t>(round % 5), round);
  }
  k.check(all_small_ok, "broadcast: 50 small broadcasts with rotating roots");
}

void testBarrier(MpiCommunicator& c, Checker& k) {
  for (int i = 0; i < 100; ++i) c.barrier();
  // Rank 0 arrives late; nobody may leave before it arrives.
  const auto start = Clock::now();
  if (c.rank() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(300));
  c.barrier();
  const double waited = secondsSince(start);
  k.check(waited >= 0.25,
          "barrier: every rank waits for the late rank 0, waited " + std::to_string(waited) + " s");
}

void testByteCounters(MpiCommunicator& c, Checker& k) {
  c.flushSends();
  c.barrier();
  const uint64_t sent0 = c.bytesSent();
  const uint64_t received0 = c.bytesReceived();
  const int next = (c.rank() + 1) % c.size();
  const int prev = (c.rank() + c.size() - 1) % c.size();
  c.send(next, 500, std::vector<uint8_t>(static_cast<size_t>(100 * (c.rank() + 1))));
  c.send(next, 500, std::vector<uint8_t>{});
  Message m;
  c.receive(500, m, kReceiveTimeoutS, prev);
  c.receive(500, m, kReceiveTimeoutS, prev);
  std::vector<uint8_t> data(c.rank() == 0 ? 1000 : 0);
  c.broadcast(data, 0);
  const uint64_t sent = c.bytesSent() - sent0;
  const uint64_t received = c.bytesReceived() - received0;
  const uint64_t expected_received = static_cast<uint64_t>(100 * (prev + 1)) + (c.rank() == 0 ? 0 : 1000);
  k.check(sent == static_cast<uint64_t>(100 * (c.rank() + 1)),
          "bytes: sent " + std::to_string(sent) + ", expected " + std::to_string(100 * (c.rank() + 1)));
  k.check(received == expected_received,
          "bytes: received " + std::to_string(received) + ", expected " + std::to_string(expected_received));
}

void testErrors(MpiCommunicator& c, Checker& k) {
  char text[MPI_MAX_ERROR_STRING] = {};
  int length = 0;
  MPI_Error_string(MPI_ERR_RANK, text, &length);
  const std::string mpi_text(text, static_cast<size_t>(length));
  try {
    c.send(99, 600, std::vector<uint8_t>{1});
    k.check(false, "errors: a send to rank 99 throws");
  } catch (const RuntimeError& e) {
    const std::string what = e.what();
    const std::string me = "rank " + std::to_string(c.rank()) + ": ";
    k.check(what.find("MPI_Isend") != std::string::npos, "errors: the message names MPI_Isend: " + what);
    k.check(what.find(mpi_text) != std::string::npos,
            "errors: the message contains '" + mpi_text + "': " + what);
    k.check(what.rfind(me, 0) == 0, "errors: the message starts with '" + me + "': " + what);
    k.check(what.find("rank 99") != std::string::npos, "errors: the message names the destination: " + what);
  }
  try {
    c.send(0, -1, std::vector<uint8_t>{1});
    k.check(false, "errors: a send with a negative tag throws");
  } catch (const RuntimeError& e) {
    k.check(std::string(e.what()).find("tags must be >= 0") != std::string::npos,
            std::string("errors: a negative tag is explained: ") + e.what());
  }
  // The communicator is still usable after a failed call.
  c.barrier();
  k.check(c.pendingSends() == 0, "errors: a failed send leaves nothing pending");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    MpiSession session(argc, argv);
    Checker k;
    {
      MpiCommunicator comm;
      k.rank = comm.rank();
      if (argc > 1) {
        const int expected = std::atoi(argv[1]);
        k.check(comm.size() == expected,
                "size: " + std::to_string(comm.size()) + " ranks, expected " + std::to_string(expected));
      }
      k.check(comm.rank() == session.worldRank() && comm.size() == session.worldSize(),
              "size: the communicator spans the world");
      using Test = void (*)(MpiCommunicator&, Checker&);
      for (Test test : {testPointToPoint, testAnySource, testTimeouts, testLargeMessages, testBroadcast,
                        testBarrier, testByteCounters, testErrors}) {
        test(comm, k);
        comm.barrier();  // keep tests apart: nothing of one is still in flight when the next starts
      }
      comm.flushSends();
    }
    if (k.failures == 0) std::printf("rank %d: all %d checks passed\n", k.rank, k.checks);
    return k.failures == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uncaught: %s\n", e.what());
    return 1;
  }
}
