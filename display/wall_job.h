// The distributed wall pipeline (DESIGN.md section 3, docs/PROTOCOL.md): one function per role, run
// by every rank of a job over a Communicator (MPI across processes, or an in-process group of threads).
//
//   master (rank 0)      collects what the compute ranks loaded, frames the camera, resolves the
//                        transfer function, broadcasts each frame, releases the swap barrier, gathers
//                        statistics and assembles the poster in strips;
//   display (1..D)       depth-merge tile runs from every compute rank, resolve their tiles, swap together,
//                        write tile PNGs and answer poster requests;
//   compute (the rest)   load their partitions, generate and project particles, route them by tile and
//                        send run-length encoded sub-pixels to the tiles' owners.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/camera.h"
#include "common/comm/communicator.h"
#include "common/protocol/control_messages.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"
#include "display/presenters/tile_presenter.h"
#include "wallconfig/wall_config.h"

namespace tessera {

struct WallJobSpec {
  wall::WallConfig wall;

  // The dataset: how many partitions, their cell counts (for the mapping table) and how a compute
  // rank loads cells [first_cell, first_cell + cell_count) of one (readPartition with a cell range in
  // production, extractCells of an in-memory mesh in tests).
  std::vector<uint64_t> partition_cells;
  std::function<Partition(uint32_t partition, uint64_t first_cell, uint64_t cell_count)> load_partition;
  // Explicit mapping table (per compute rank, its whole partitions); empty: balanced by cell count,
  // splitting partitions into cell ranges when there are fewer than compute ranks.
  std::vector<std::vector<uint32_t>> partition_map;

  TransferFunction tf;  // resolved over the field's range at the master unless already in data units
  std::string field;
  // The camera; if absent the master frames the data's bounds with these.
  std::optional<Camera> camera;
  double azimuth = 0, elevation = 0, zoom = 1;
  bool orthographic = false;
  double dt = 0;                         // 0: the TF's dt, else bounding-box diagonal / 100
  std::optional<glm::dvec3> background;  // default: the TF's, else the wall config's

  int level = 1, repetitions = 1;
  uint64_t seed = 1;

  std::string poster_path;  // empty: no poster
  std::string tiles_dir;    // empty: no tile PNGs
  std::string stats_path;   // empty: no CSV
  // Per display rank: how to show its tiles (null: no windows). Called on the display rank's thread.
  std::function<std::unique_ptr<TilePresenter>(int display_index)> make_presenter;
  double hold_s = 0;  // display ranks keep their windows up this long after the last frame

  double timeout_s = 300;                   // longest wait for any message before the job gives up
  size_t compute_buffer_bytes = 64u << 20;  // a compute rank flushes its tile buffers beyond this
  int poster_strip_rows = 0;                // 0: as many rows as fit in 64 MB
};

// What the master knows at the end (for the command line and tests).
struct WallJobReport {
  std::vector<FrameStats> stats;  // every rank's, in rank order
  Camera camera;
  double dt = 0;
  glm::dvec3 background{0, 0, 0};
  uint64_t particles = 0;
  double seconds = 0;
};

// Runs this rank's role(s) for one frame. Every rank of the communicator must call it with the same
// spec. Returns the report on the master (empty elsewhere). Throws on errors: the caller prints the
// message and aborts the communicator, which ends every rank.
WallJobReport runWallRank(Communicator& comm, const WallJobSpec& spec);

}  // namespace tessera
