// The Communicator over MPI. Every MPI call goes through TESSERA_MPI so that a failure reports the rank,
// the call, what it was doing and MPI_Error_string (OSPRay's MPI_CALL only says that a call failed).
#include "common/mpi/mpi_communicator.h"

// The MPI-2 C++ bindings are deprecated and only add warnings; we use the C API.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <thread>

#include "common/base/error.h"

namespace tessera {
namespace {

using Clock = std::chrono::steady_clock;

// Set as soon as MPI is initialised, so that error messages can name the rank even when the failing
// call is the one that would have told us.
std::atomic<int> g_world_rank{-1};

std::string rankPrefix() {
  const int r = g_world_rank.load();
  return r >= 0 ? "rank " + std::to_string(r) + ": " : std::string("rank ?: ");
}

std::string mpiErrorText(int code) {
  char text[MPI_MAX_ERROR_STRING] = {};
  int length = 0;
  if (MPI_Error_string(code, text, &length) != MPI_SUCCESS)
    return "unknown MPI error code " + std::to_string(code);
  return std::string(text, static_cast<size_t>(std::clamp(length, 0, MPI_MAX_ERROR_STRING)));
}

// `expression` is the stringified call; only the function name is kept, the context says the rest in
// words (which rank, tag, size), which is what a user reading the message needs.
void checkMpi(int code, std::string_view expression, const std::string& context) {
  if (code == MPI_SUCCESS) return;
  const std::string_view name = expression.substr(0, expression.find('('));
  std::string message = rankPrefix() + std::string(name);
  if (!context.empty()) message += " (" + context + ")";
  message += " failed: " + mpiErrorText(code);
  throw RuntimeError(message);
}

#define TESSERA_MPI(call, context) checkMpi((call), #call, (context))

// Timeouts this long mean "wait forever"; converting them to a time_point would overflow.
constexpr double kForeverS = 1e9;
// Receive polling back-off: short at first so that a message already in flight is picked up with
// little latency, growing so that a rank waiting for a long computation does not burn a core.
constexpr std::chrono::microseconds kFirstPollDelay{20};
constexpr std::chrono::microseconds kMaxPollDelay{1000};
// MPI counts are ints; broadcast goes in pieces well below that.
constexpr uint64_t kBroadcastChunkBytes = uint64_t{1} << 30;

// Buffers of sends still in flight when their communicator was destroyed (an error path: the peer may
// never receive them, so waiting could hang). MPI may still read them, so they must not be freed
// before MPI_Finalize; this static's destructor runs after main, when MPI is finalised.
std::vector<std::vector<uint8_t>>& orphanedSendBuffers() {
  static std::vector<std::vector<uint8_t>> buffers;
  return buffers;
}

bool mpiFinalized() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  return finalized != 0;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// MpiSession

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  TESSERA_MPI(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "initialising MPI");
  TESSERA_MPI(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN), "MPI_COMM_WORLD");
  TESSERA_MPI(MPI_Comm_rank(MPI_COMM_WORLD, &world_rank_), "MPI_COMM_WORLD");
  g_world_rank.store(world_rank_);
  TESSERA_MPI(MPI_Comm_size(MPI_COMM_WORLD, &world_size_), "MPI_COMM_WORLD");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw RuntimeError(rankPrefix() + "MPI_Init_thread provided thread level " + std::to_string(provided) +
                       ", expected at least MPI_THREAD_FUNNELED (" + std::to_string(MPI_THREAD_FUNNELED) +
                       ")");
  }
}

MpiSession::~MpiSession() {
  if (mpiFinalized()) return;
  if (std::uncaught_exceptions() > 0) {
    std::fprintf(stderr, "%san error is propagating out of the MPI session; aborting the job\n",
                 rankPrefix().c_str());
    MPI_Abort(MPI_COMM_WORLD, kExitRuntimeError);
  }
  const int code = MPI_Finalize();
  if (code != MPI_SUCCESS) {
    // A destructor must not throw; report and carry on exiting.
    std::fprintf(stderr, "%sMPI_Finalize failed: %s\n", rankPrefix().c_str(), mpiErrorText(code).c_str());
  }
}

// ---------------------------------------------------------------------------------------------------
// MpiCommunicator

struct MpiCommunicator::State {
  MPI_Comm comm = MPI_COMM_NULL;
  int rank = -1;
  int size = 0;
  // requests[i] is reading from buffers[i]; both are compacted together when requests complete. The
  // vectors' heap blocks do not move when the vectors themselves are moved, so MPI's pointers stay valid.
  std::vector<MPI_Request> requests;
  std::vector<std::vector<uint8_t>> buffers;
  std::vector<int> completed;        // scratch for MPI_Testsome
  std::vector<MPI_Status> statuses;  // scratch for MPI_Testsome / MPI_Waitall
  std::atomic<uint64_t> bytes_sent{0};
  std::atomic<uint64_t> bytes_received{0};

  // Releases the buffers of completed sends; called on every send and receive so that memory held by
  // finished sends does not pile up between flushes.
  void reapSends() {
    if (requests.empty()) return;
    const int n = static_cast<int>(requests.size());
    completed.resize(requests.size());
    statuses.resize(requests.size());
    int done = 0;
    const int code = MPI_Testsome(n, requests.data(), &done, completed.data(), statuses.data());
    if (code == MPI_ERR_IN_STATUS) {
      for (int i = 0; i < done; ++i) {
        if (statuses[i].MPI_ERROR != MPI_SUCCESS) {
          checkMpi(statuses[i].MPI_ERROR, "MPI_Testsome", "completion of a pending send");
        }
      }
    }
    TESSERA_MPI(code, "testing " + std::to_string(n) + " pending sends");
    if (done == MPI_UNDEFINED || done == 0) return;
    compact();
  }

  // MPI sets completed requests to MPI_REQUEST_NULL; drop them with their buffers.
  void compact() {
    size_t kept = 0;
    for (size_t i = 0; i < requests.size(); ++i) {
      if (requests[i] == MPI_REQUEST_NULL) continue;
      if (kept != i) {
        requests[kept] = requests[i];
        buffers[kept] = std::move(buffers[i]);
      }
      ++kept;
    }
    requests.resize(kept);
    buffers.resize(kept);
  }

  void checkTag(int tag, const char* what) const {
    // MPI_ANY_TAG is negative in Open MPI: a negative tag must not silently become a wildcard.
    if (tag < 0) {
      throw RuntimeError(rankPrefix() + what + " with tag " + std::to_string(tag) +
                         ", but tags must be >= 0");
    }
  }
};

MpiCommunicator::MpiCommunicator() : state_(std::make_unique<State>()) {
  State& s = *state_;
  TESSERA_MPI(MPI_Comm_dup(MPI_COMM_WORLD, &s.comm), "duplicating MPI_COMM_WORLD");
  TESSERA_MPI(MPI_Comm_set_errhandler(s.comm, MPI_ERRORS_RETURN), "the duplicated world communicator");
  TESSERA_MPI(MPI_Comm_rank(s.comm, &s.rank), "");
  TESSERA_MPI(MPI_Comm_size(s.comm, &s.size), "");
  int world_rank = -1;
  TESSERA_MPI(MPI_Comm_rank(MPI_COMM_WORLD, &world_rank), "MPI_COMM_WORLD");
  g_world_rank.store(world_rank);
}

MpiCommunicator::~MpiCommunicator() {
  if (!state_ || mpiFinalized()) return;
  State& s = *state_;
  try {
    s.reapSends();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
  }
  // Do not wait for the rest: if we are here because of an error, their receivers may never come.
  for (auto& buffer : s.buffers) orphanedSendBuffers().push_back(std::move(buffer));
  for (MPI_Request& request : s.requests) MPI_Request_free(&request);
  if (s.comm != MPI_COMM_NULL) MPI_Comm_free(&s.comm);
}

int MpiCommunicator::rank() const {
  return state_->rank;
}
int MpiCommunicator::size() const {
  return state_->size;
}

void MpiCommunicator::send(int dest, int tag, std::vector<uint8_t> data) {
  State& s = *state_;
  s.checkTag(tag, "send");
  s.reapSends();
  if (data.size() > static_cast<size_t>(INT_MAX)) {
    throw RuntimeError(rankPrefix() + "send of " + std::to_string(data.size()) + " bytes to rank " +
                       std::to_string(dest) + " exceeds MPI's limit of " + std::to_string(INT_MAX) +
                       " bytes per message; split the payload");
  }
  MPI_Request request = MPI_REQUEST_NULL;
  const int count = static_cast<int>(data.size());
  TESSERA_MPI(MPI_Isend(data.data(), count, MPI_BYTE, dest, tag, s.comm, &request),
              "send of " + std::to_string(count) + " bytes to rank " + std::to_string(dest) + " with tag " +
                  std::to_string(tag));
  s.requests.push_back(request);
  s.buffers.push_back(std::move(data));
  s.bytes_sent += uint64_t(count);
}

bool MpiCommunicator::receive(int tag, Message& out, double timeout_s, int source) {
  State& s = *state_;
  s.checkTag(tag, "receive");
  const int mpi_source = source == kAnySource ? MPI_ANY_SOURCE : source;
  const bool forever = !(timeout_s < kForeverS);
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(forever ? 0.0 : std::max(timeout_s, 0.0)));
  const std::string context =
      "receive with tag " + std::to_string(tag) + " from " +
      (source == kAnySource ? std::string("any rank") : "rank " + std::to_string(source));
  auto delay = kFirstPollDelay;
  MPI_Status status;
  while (true) {
    s.reapSends();
    int found = 0;
    TESSERA_MPI(MPI_Iprobe(mpi_source, tag, s.comm, &found, &status), context);
    if (found) break;
    const auto now = Clock::now();
    if (!forever && now >= deadline) return false;
    const auto nap = forever ? Clock::duration(delay) : std::min<Clock::duration>(delay, deadline - now);
    std::this_thread::sleep_for(nap);
    delay = std::min(delay * 2, kMaxPollDelay);
  }
  int count = 0;
  TESSERA_MPI(MPI_Get_count(&status, MPI_BYTE, &count), context);
  out.payload.resize(static_cast<size_t>(count));
  // FUNNELED: no other thread receives on this communicator, so the probed message is the one that
  // this receive (from the probed source, with the probed tag) matches.
  TESSERA_MPI(
      MPI_Recv(out.payload.data(), count, MPI_BYTE, status.MPI_SOURCE, tag, s.comm, MPI_STATUS_IGNORE),
      context);
  out.source = status.MPI_SOURCE;
  out.tag = tag;
  s.bytes_received += static_cast<uint64_t>(count);
  return true;
}

void MpiCommunicator::broadcast(std::vector<uint8_t>& data, int root) {
  State& s = *state_;
  uint64_t total = data.size();
  const std::string context = "broadcast from rank " + std::to_string(root);
  TESSERA_MPI(MPI_Bcast(&total, 1, MPI_UINT64_T, root, s.comm), context + ", size");
  if (s.rank != root) data.resize(total);
  for (uint64_t offset = 0; offset < total; offset += kBroadcastChunkBytes) {
    const int chunk = static_cast<int>(std::min(kBroadcastChunkBytes, total - offset));
    TESSERA_MPI(MPI_Bcast(data.data() + offset, chunk, MPI_BYTE, root, s.comm),
                context + ", " + std::to_string(chunk) + " bytes at offset " + std::to_string(offset));
  }
  if (s.rank != root) s.bytes_received += total;
}

void MpiCommunicator::barrier() {
  TESSERA_MPI(MPI_Barrier(state_->comm), "");
}

void MpiCommunicator::flushSends() {
  State& s = *state_;
  if (s.requests.empty()) return;
  s.statuses.resize(s.requests.size());
  const int code = MPI_Waitall(static_cast<int>(s.requests.size()), s.requests.data(), s.statuses.data());
  if (code == MPI_ERR_IN_STATUS) {
    for (const MPI_Status& st : s.statuses) {
      if (st.MPI_ERROR != MPI_SUCCESS && st.MPI_ERROR != MPI_ERR_PENDING) {
        checkMpi(st.MPI_ERROR, "MPI_Waitall", "completion of a pending send");
      }
    }
  }
  TESSERA_MPI(code, "waiting for " + std::to_string(s.requests.size()) + " pending sends");
  s.requests.clear();
  s.buffers.clear();
}

void MpiCommunicator::abort(int exit_code) {
  MPI_Abort(MPI_COMM_WORLD, exit_code);
  // MPI_Abort does not return in practice; if it ever does, still end this process as promised.
  std::_Exit(exit_code);
}

uint64_t MpiCommunicator::bytesSent() const {
  return state_->bytes_sent.load();
}
uint64_t MpiCommunicator::bytesReceived() const {
  return state_->bytes_received.load();
}
size_t MpiCommunicator::pendingSends() const {
  return state_->requests.size();
}

}  // namespace tessera
