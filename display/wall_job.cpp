#include "display/wall_job.h"

#include <cmath>

#include "common/base/error.h"
#include "compute/compute_rank.h"
#include "compute/work/work_assignment.h"
#include "display/compositing/direct_send.h"
#include "display/display_rank.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

std::vector<std::vector<WorkUnit>> workTable(const WallJobSpec& spec, int compute_count) {
  if (spec.partition_map.empty())
    return spec.balance == WallJobSpec::Balance::Spread ? spreadWork(spec.partition_cells, compute_count)
                                                        : assignWork(spec.partition_cells, compute_count);
  if (int(spec.partition_map.size()) != compute_count)
    throw InputError("the partition map lists " + std::to_string(spec.partition_map.size()) +
                     " compute ranks, but the job has " + std::to_string(compute_count));
  return wholePartitions(spec.partition_map);
}

WallJobReport runWallRank(Communicator& comm, const WallJobSpec& spec) {
  const wall::RankLayout ranks = wall::RankLayout::forJob(spec.wall, comm.size());
  const wall::RankRoles roles = ranks.rolesOf(wall::Rank{comm.rank()});
  if (roles.master) {
    MasterSpec m;
    m.wall = &spec.wall;
    m.ranks = &ranks;
    m.scene = &spec.scene;
    m.frames = spec.frames.get();
    m.stats_path = spec.stats_path;
    m.poster_strip_rows = spec.poster_strip_rows;
    m.timeout_s = spec.timeout_s;
    m.keep_reports = !spec.live;
    m.progress_bar = spec.progress_bar;
    return runMaster(comm, m);
  }
  if (roles.display()) {
    DisplayRankSpec d;
    d.wall = &spec.wall;
    d.ranks = &ranks;
    d.display_index = roles.display_index;
    d.make_presenter = spec.make_presenter;
    d.hold_s = spec.hold_s;
    d.timeout_s = spec.timeout_s;
    d.frame_wait_s = spec.live ? INFINITY : spec.timeout_s;
    runDisplayRank(comm, d);
    return {};
  }
  const wall::TileLayout layout(spec.wall);
  ComputeRankSpec c;
  c.layout = &layout;
  c.work = workTable(spec, ranks.computeCount())[size_t(roles.compute_index)];
  c.load = [&spec](const WorkUnit& u, const std::string& field) {
    return spec.load_partition(u.partition, u.first_cell, u.cell_count, field);
  };
  c.field = spec.scene.read.field;
  c.threads = spec.threads;
  c.buffer_budget_bytes = spec.compute_buffer_bytes;
  c.cache_bytes = spec.cache_bytes;
  c.timeout_s = spec.live ? INFINITY : spec.timeout_s;
  DirectSendOutput output(comm, spec.wall, ranks, spec.timeout_s);
  runComputeRank(comm, c, output);
  return {};
}

}  // namespace tessera
