#include "display/app/wall_render.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/io/dataset.h"
#include "common/base/error.h"
#include "common/base/json_input.h"
#include "common/mpi/mpi_communicator.h"
#include "display/app/scene_setup.h"
#include "common/comm/local_job.h"
#include "display/wall_job.h"
#include "display/presenters/window/window_presenter.h"
#include "wallconfig/rank_assignment.h"

namespace tessera::cli {

namespace {

// True when started by mpirun / mpiexec (Open MPI or a PMI-based launcher).
bool underMpiLauncher() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

const char* roleName(const wall::RankLayout& ranks, int rank) {
  const wall::RankRoles r = ranks.rolesOf(wall::Rank{rank});
  return r.master ? "master" : r.display() ? "display" : "compute";
}

// --map FILE: {"ranks": [[0, 3], [1, 2]]}: the partitions of each compute rank, in order.
std::vector<std::vector<uint32_t>> loadPartitionMap(const std::string& path, size_t partitions) {
  const nlohmann::json j = parseJsonText(readTextFile(path, "partition map"), path);
  if (!j.is_object() || !j.contains("ranks") || !j["ranks"].is_array() || j.size() != 1)
    throw InputError(FileLoc{path, -1, -1, "ranks"},
                     "expected {\"ranks\": [[partition, ...], ...]}, one list per compute rank");
  std::vector<std::vector<uint32_t>> map;
  std::vector<int> seen(partitions, 0);
  for (size_t r = 0; r < j["ranks"].size(); ++r) {
    const auto& list = j["ranks"][r];
    FileLoc loc{path, -1, -1, "ranks[" + std::to_string(r) + "]"};
    if (!list.is_array()) throw InputError(loc, "expected a list of partition indices");
    map.emplace_back();
    for (const auto& v : list) {
      if (!v.is_number_unsigned() || v.get<uint64_t>() >= partitions)
        throw InputError(loc, "partition indices must be integers in [0, " + std::to_string(partitions) +
                                  "), found " + v.dump());
      map.back().push_back(v.get<uint32_t>());
      ++seen[v.get<uint32_t>()];
    }
  }
  for (size_t p = 0; p < partitions; ++p)
    if (seen[p] != 1)
      throw InputError(FileLoc{path, -1, -1, "ranks"}, "partition " + std::to_string(p) + " is listed " +
                                                           std::to_string(seen[p]) + " times; expected once");
  return map;
}

}  // namespace

void addWallOptions(Args& args) {
  args.option("wall", "FILE",
              "wall configuration (JSON, docs/WALLCONFIG.md): render through the distributed pipeline")
      .option("poster", "FILE",
              "with --wall: the assembled poster PNG of the whole canvas (written in strips)")
      .option("tiles-dir", "DIR", "with --wall: one PNG per tile (tile_000.png, ...)")
      .option("stats", "FILE", "with --wall: per-frame, per-rank statistics CSV")
      .option("timeout", "S",
              "with --wall: longest wait for any message before the job gives up (raise it for frames whose "
              "repetitions take longer)",
              "1800")
      .option("ranks", "N", "with --wall in one process: compute threads (0: one per core)", "0")
      .option("map", "FILE",
              "with --wall: explicit partition-to-compute-rank table {\"ranks\": [[0, 3], [1, 2]]}")
      .option("windows", "auto|on|off",
              "with --wall: open the config's tile windows (auto: when a display is present and the config "
              "has windows)",
              "auto")
      .option("hold", "S",
              "with --wall and windows: keep the windows up S seconds after the frame (Escape closes)", "0");
}

int runWallRender(const Args& args, int argc, char** argv) {
  std::unique_ptr<MpiSession> session;
  if (underMpiLauncher()) session = std::make_unique<MpiSession>(argc, argv);
  const int rank = session ? session->worldRank() : 0;
  const int world = session ? session->worldSize() : 0;

  // Set-up that every rank does alike: an error here is the same everywhere, so rank 0 reports it.
  WallJobSpec spec;
  std::vector<PartitionSource> sources;
  ReadOptions read;
  bool open_windows = false;
  try {
    spec.wall = wall::loadWallConfig(args.get("wall"));
    if (world > 1) wall::checkRankCount(spec.wall, world);
    const std::vector<std::string> data = args.getAll("data");
    if (data.empty()) throw InputError("option '--data' is required: give a dataset file or directory");
    sources = resolveDataset(data);
    read.field = args.has("field") ? args.get("field") : "";
    if (read.field.empty()) {
      const PartitionInfo info = describePartition(sources.front());
      for (const FieldInfo& f : info.fields)
        if (read.field.empty() && f.point_data) read.field = f.name;
      if (read.field.empty() && !info.fields.empty()) read.field = info.fields.front().name;
    }
    spec.field = read.field;
    spec.tf = TransferFunction::load(args.get("tf"));
    if (args.has("camera")) spec.camera = Camera::load(args.get("camera"));
    spec.azimuth = args.getDouble("azimuth");
    spec.elevation = args.getDouble("elevation");
    spec.zoom = args.getDouble("zoom");
    spec.orthographic = args.has("ortho");
    if (args.has("dt")) spec.dt = args.getDouble("dt");
    spec.background = backgroundOption(args);
    spec.level = int(args.getInt("level"));
    spec.repetitions = int(args.getInt("repeat"));
    spec.seed = uint64_t(args.getInt("seed"));
    spec.poster_path = args.get("poster");
    spec.tiles_dir = args.get("tiles-dir");
    spec.stats_path = args.get("stats");
    spec.timeout_s = args.getDouble("timeout");
    if (!(spec.timeout_s > 0)) throw InputError("option '--timeout' expects a positive number of seconds");
    if (args.has("map")) spec.partition_map = loadPartitionMap(args.get("map"), sources.size());
    const std::string windows = args.get("windows");
    if (windows != "auto" && windows != "on" && windows != "off")
      throw InputError("option '--windows' must be auto, on or off, found '" + windows + "'");
    const bool config_has_windows = spec.wall.windows.mode != wall::WindowMode::None;
    if (windows == "on" && !config_has_windows)
      throw InputError(FileLoc{spec.wall.source, -1, -1, "windows.mode"},
                       "'--windows on' needs a wall configuration whose windows.mode is not \"none\"");
    open_windows = config_has_windows && (windows == "on" || (windows == "auto" && displayAvailable()));
    spec.hold_s = args.getDouble("hold");
  } catch (const InputError& e) {
    if (rank == 0) std::fprintf(stderr, "tessera: error: %s\n", e.what());
    return kExitInputError;
  }
  spec.load_partition = [&sources, &read](uint32_t i, uint64_t first, uint64_t count) {
    ReadOptions range = read;
    range.first_cell = first;
    range.cell_count = count;
    return readPartition(sources[i], range);
  };
  // SDL windows belong to one thread: in one process only a single display thread may open them.
  if (open_windows && !session && spec.wall.displayCount() > 1) {
    if (args.get("windows") == "on")
      throw InputError("'--windows on' in one process needs a wall with one display rank; this one has " +
                       std::to_string(spec.wall.displayCount()) +
                       " (run it under mpirun to open its windows)");
    open_windows = false;
  }
  if (open_windows)
    spec.make_presenter = [&spec](int display) -> std::unique_ptr<TilePresenter> {
      return std::make_unique<WindowPresenter>(spec.wall, display);
    };
  spec.partition_cells.resize(sources.size());

  // Only compute ranks need the cell counts (for the balanced mapping table).
  auto count_cells = [&] {
    if (spec.partition_map.empty())
      for (size_t i = 0; i < sources.size(); ++i) spec.partition_cells[i] = countCells(sources[i]);
  };
  auto report = [&](const WallJobReport& r) {
    if (args.has("quiet")) return;
    std::printf("frame 0: %llu particles, %zu ranks, %.3f s", (unsigned long long)r.particles, r.stats.size(),
                r.seconds);
    if (!spec.poster_path.empty()) std::printf(", poster %s", spec.poster_path.c_str());
    if (!spec.tiles_dir.empty()) std::printf(", tiles in %s", spec.tiles_dir.c_str());
    if (!spec.stats_path.empty()) std::printf(", stats %s", spec.stats_path.c_str());
    std::printf("\n");
  };

  if (session) {
    MpiCommunicator comm;
    const wall::RankLayout ranks = wall::RankLayout::forJob(spec.wall, comm.size());
    try {
      if (ranks.rolesOf(wall::Rank{comm.rank()}).compute) count_cells();
      const WallJobReport r = runWallRank(comm, spec);
      if (comm.rank() == 0) report(r);
    } catch (const std::exception& e) {
      // One message naming the rank and the cause, then the whole job ends.
      std::fprintf(stderr, "tessera: rank %d (%s): error: %s\n", comm.rank(), roleName(ranks, comm.rank()),
                   e.what());
      std::fflush(stderr);
      comm.abort(dynamic_cast<const InputError*>(&e) ? kExitInputError : kExitRuntimeError);
    }
    return 0;
  }

  // One process: master, display ranks and compute threads of an in-process group.
  int computes = int(args.getInt("ranks"));
  if (computes <= 0) computes = std::max(1, int(std::thread::hardware_concurrency()));
  const int size = 1 + spec.wall.displayCount() + computes;
  const wall::RankLayout ranks = wall::RankLayout::forJob(spec.wall, size);
  try {
    count_cells();
  } catch (const InputError& e) {
    std::fprintf(stderr, "tessera: error: %s\n", e.what());
    return kExitInputError;
  }
  WallJobReport master_report;
  int failed = -1;
  try {
    runLocalJob(
        size,
        [&](Communicator& comm, int r) {
          WallJobReport rep = runWallRank(comm, spec);
          if (r == 0) master_report = std::move(rep);
        },
        &failed);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera: rank %d (%s): error: %s\n", failed, roleName(ranks, failed), e.what());
    return dynamic_cast<const InputError*>(&e) ? kExitInputError : kExitRuntimeError;
  }
  report(master_report);
  return 0;
}

}  // namespace tessera::cli
