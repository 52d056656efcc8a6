// The compute role of the wall pipeline (docs/PROTOCOL.md): load this rank's share of the dataset once,
// tell the master what it holds, then render frame after frame until the master says quit. Per frame:
// generate and project every repetition's particles on all cores (compute/work/particle_pipeline.h) and
// hand the tile buffers to the compute side of the compositing strategy (a ComputeOutput).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "common/comm/communicator.h"
#include "common/model/mesh.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/frame_spec.h"
#include "compute/work/particle_pipeline.h"
#include "compute/work/work_assignment.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

// Where a compute rank's sub-pixels go: the compute side of a compositing strategy (the direct send by
// tile, display/compositing/direct_send.h). The pipeline hands it tile buffers (TileSink::take, from
// worker threads) and lets it send on the rank's own thread (TileSink::poll).
class ComputeOutput : public TileSink {
 public:
  // Before the first repetition of a frame.
  virtual void beginFrame(const FrameSpec& frame) = 0;
  // Before each repetition: may wait until the repetitions before it are far enough along downstream
  // (flow control: a bound on the repetitions in flight).
  virtual void beginRepetition(uint32_t repetition) = 0;
  // After every buffer of the repetition went to take() and poll() ran.
  virtual void endRepetition(uint32_t repetition, uint64_t particles) = 0;
  // Adds the output's share of the frame's statistics (encode and send seconds, active sub-pixels).
  virtual void addStats(FrameStats& stats) const = 0;
};

struct ComputeRankSpec {
  const wall::TileLayout* layout = nullptr;  // the canvas and its tiles
  std::vector<WorkUnit> work;                // this rank's share of the dataset
  // Loads one unit with one field (the master may ask for another field between frames).
  std::function<Partition(const WorkUnit&, const std::string& field)> load;
  std::string field;                              // the field loaded first
  int threads = 0;                                // worker threads (0: one per core)
  size_t buffer_budget_bytes = size_t(64) << 20;  // tile buffers held before they are sent
  size_t cache_bytes = kDefaultCacheBytes;        // cell summaries kept across frames (0: none)
  double timeout_s = 1800;  // longest wait for the next frame spec (infinite for the live service)
};

// Runs the compute role until the master's quit: frame specs render a frame, data requests reload
// the share with another field. Throws on errors (the caller ends the job).
void runComputeRank(Communicator& comm, const ComputeRankSpec& spec, ComputeOutput& output);

}  // namespace tessera
