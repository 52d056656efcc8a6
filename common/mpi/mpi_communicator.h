// The Communicator over MPI, and the RAII session that initialises and finalises MPI. mpi.h stays in
// mpi_communicator.cpp (the state is behind an opaque pointer), so no other file of ours sees MPI.
#pragma once

#include <memory>

#include "common/comm/communicator.h"

namespace tessera {

// MPI_Init_thread (MPI_THREAD_FUNNELED: only the thread that created the session calls MPI) on
// construction and MPI_Finalize on destruction. Errors on MPI_COMM_WORLD return codes instead of
// aborting, so every failing call becomes a RuntimeError naming the call, the rank and MPI's message.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  // If an exception is propagating, finalising could wait forever for ranks blocked on this one, so
  // the destructor calls MPI_Abort instead (exit code kExitRuntimeError).
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int worldRank() const { return world_rank_; }
  int worldSize() const { return world_size_; }

 private:
  int world_rank_ = -1;
  int world_size_ = 0;
};

// A Communicator on a duplicate of MPI_COMM_WORLD (a private context, so our tags never match messages
// of another library using the world communicator). Create it after the MpiSession, on every rank
// (the duplication is collective), and destroy it before the session ends. Use it from one thread.
//
// Limits of MPI's int counts: one send() carries at most 2^31 - 1 bytes (larger sends throw; split
// the payload); broadcast() has no such limit (it goes in chunks of at most 1 GiB).
class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator();
  ~MpiCommunicator() override;
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;

  int rank() const override;
  int size() const override;
  void send(int dest, int tag, std::vector<uint8_t> data) override;
  bool receive(int tag, Message& out, double timeout_s, int source = kAnySource) override;
  void broadcast(std::vector<uint8_t>& data, int root) override;
  void barrier() override;
  void flushSends() override;
  // MPI_Abort(MPI_COMM_WORLD, exit_code): mpirun ends every rank of the job.
  [[noreturn]] void abort(int exit_code) override;
  uint64_t bytesSent() const override;
  uint64_t bytesReceived() const override;

  // Sends started but not yet known to be complete (for tests and statistics).
  size_t pendingSends() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tessera
