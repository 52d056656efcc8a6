// The distributed wall pipeline (DESIGN.md section 3, docs/PROTOCOL.md), run by every rank of a job
// over a Communicator (MPI across processes, or an in-process group of threads). This is the
// dispatcher: each rank plays its role until the master's quit.
//
//   master (rank 0)      display/master.h          the frame loop: scene, frame specs, swap, stats, poster
//   display (1..D)       display/display_rank.h    merge, resolve, present, poster strips
//   compute (the rest)   compute/compute_rank.h    load once; per frame generate, project, route, send
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/comm/communicator.h"
#include "common/model/mesh.h"
#include "common/scene/scene.h"
#include "compute/sampling/plan_cache.h"
#include "compute/work/work_assignment.h"
#include "display/frame_source.h"
#include "display/master.h"
#include "display/presenters/tile_presenter.h"
#include "wallconfig/wall_config.h"

namespace tessera {

struct WallJobSpec {
  wall::WallConfig wall;

  // The dataset: how many partitions, their cell counts (for the mapping table) and how a compute
  // rank loads cells [first_cell, first_cell + cell_count) of one with a field (readPartition with a
  // cell range in production, extractCells of an in-memory mesh in tests).
  std::vector<uint64_t> partition_cells;
  std::function<Partition(uint32_t partition, uint64_t first_cell, uint64_t cell_count,
                          const std::string& field)>
      load_partition;
  // Explicit mapping table (per compute rank, its whole partitions); empty: `balance` decides.
  std::vector<std::vector<uint32_t>> partition_map;
  // spread: pieces of every partition dealt to all ranks in turn (compute/work/work_assignment.h);
  // cells: whole partitions balanced by cell count (split only when fewer than the ranks).
  enum class Balance { Spread, Cells } balance = Balance::Spread;

  // The scene (validated; its TF is resolved by the master over the loaded field's range) and the
  // master's frames (only rank 0 uses them).
  SceneRequest scene;
  std::shared_ptr<FrameSource> frames;

  std::string stats_path;  // empty: no CSV
  // Per display rank: how to show its tiles (null: no windows). Called on the display rank's thread.
  std::function<std::unique_ptr<TilePresenter>(int display_index)> make_presenter;
  double hold_s = 0;  // display ranks keep their windows up this long after the last frame

  bool live = false;                        // a service: ranks wait for the next frame without a time limit
  bool progress_bar = true;                 // the master's progress bar on the terminal
  int threads = 0;                          // worker threads per compute rank (0: one per core)
  double timeout_s = 300;                   // longest wait for any message before the job gives up
  size_t compute_buffer_bytes = 64u << 20;  // a compute rank sends its tile buffers beyond this
  size_t cache_bytes = kDefaultCacheBytes;  // per compute rank: cell summaries kept across frames (0: none)
  int poster_strip_rows = 0;                // 0: as many rows as fit in 64 MB
};

// Runs this rank's role until the master's quit. Every rank of the communicator must call it with the
// same spec. Returns the report on the master (empty elsewhere). Throws on errors: the caller prints
// the message and aborts the communicator, which ends every rank.
WallJobReport runWallRank(Communicator& comm, const WallJobSpec& spec);

// The work of each of `compute_count` compute ranks under `spec` (its partition map, or its balance):
// what runWallRank deals out, for tools that account per rank (tessera bench --model).
std::vector<std::vector<WorkUnit>> workTable(const WallJobSpec& spec, int compute_count);

}  // namespace tessera
