// What every Communicator user shares: a receive that fails with a message instead of waiting forever.
#include "common/comm/communicator.h"

#include "common/base/error.h"

namespace tessera {

Message receiveOrThrow(Communicator& comm, int tag, double timeout_s, const std::string& waiting_for) {
  Message m;
  if (!comm.receive(tag, m, timeout_s))
    throw RuntimeError("rank " + std::to_string(comm.rank()) + " waited " + std::to_string(int(timeout_s)) +
                       " s for " + waiting_for + "; a rank has stopped or is far too slow (see --timeout)");
  return m;
}

}  // namespace tessera
