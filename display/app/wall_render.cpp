#include "display/app/wall_render.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"
#include "common/comm/local_job.h"
#include "common/io/dataset.h"
#include "common/mpi/mpi_communicator.h"
#include "display/app/cache_options.h"
#include "display/app/frame_options.h"
#include "display/app/scene_options.h"
#include "display/clamp_warning.h"
#include "display/frame_source.h"
#include "display/presenters/window/window_presenter.h"
#include "display/wall_job.h"
#include "wallconfig/rank_assignment.h"

namespace tessera::cli {

namespace {

// True when started by mpirun / mpiexec (Open MPI or a PMI-based launcher).
bool underMpiLauncher() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

const char* roleName(const wall::RankLayout& ranks, int rank) {
  if (rank < 0 || rank >= ranks.worldSize()) return "unknown";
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
              "with --wall: the assembled poster PNG of the whole canvas (written in strips); with --frames "
              "N > 1 a pattern such as out/p%04d.png")
      .option("tiles-dir", "DIR",
              "with --wall: one PNG per tile (tile_000.png, ...); with --frames N > 1 in DIR/0000/, "
              "DIR/0001/, ...")
      .option("stats", "FILE", "with --wall: per-frame, per-rank statistics CSV")
      .option("timeout", "S",
              "with --wall: longest wait for any message before the job gives up (raise it for frames whose "
              "repetitions take longer)",
              "1800")
      .option("ranks", "N",
              "with --wall in one process: compute ranks (threads of the process; 0: one per core)", "0")
      .option("map", "FILE",
              "with --wall: explicit partition-to-compute-rank table {\"ranks\": [[0, 3], [1, 2]]}")
      .option(
          "balance", "spread|cells",
          "with --wall: pieces of every partition dealt to all compute ranks (spread), or whole partitions "
          "balanced by cell count (cells)",
          "spread")
      .option("windows", "auto|on|off",
              "with --wall: open the config's tile windows (auto: when a display is present and the config "
              "has windows)",
              "auto")
      .option("hold", "S",
              "with --wall and windows: keep the windows up S seconds after the last frame (Escape closes)",
              "0");
}

int runWallRender(const Args& args, int argc, char** argv) {
  return runWallJob(args, argc, argv, false, [&](WallJobContext& job) -> std::shared_ptr<FrameSource> {
    const FrameOptions frames = frameOptions(args, job.spec.scene);
    return std::make_shared<OrbitFrames>(job.spec.scene.framing, frames.frames, frames.orbit_deg,
                                         outputPattern(args, "poster", frames.frames, false),
                                         outputPattern(args, "tiles-dir", frames.frames, true));
  });
}

int runWallJob(const Args& args, int argc, char** argv, bool live, const FramesFactory& make_frames) {
  std::unique_ptr<MpiSession> session;
  if (underMpiLauncher()) session = std::make_unique<MpiSession>(argc, argv);
  const int rank = session ? session->worldRank() : 0;
  const int world = session ? session->worldSize() : 0;

  // Set-up that every rank does alike (the scene rules read only the first file's header): an error
  // here is the same everywhere, so rank 0 reports it and every rank exits with its status.
  WallJobSpec spec;
  bool open_windows = false;
  int computes = 0;
  try {
    spec.wall = wall::loadWallConfig(args.get("wall"));
    if (world > 1) wall::checkRankCount(spec.wall, world);
    spec.scene = validateScene(sceneOptions(args));
    spec.live = live;
    spec.progress_bar = !args.has("quiet");
    spec.stats_path = args.get("stats");
    spec.timeout_s = args.getDouble("timeout");
    if (!(spec.timeout_s > 0)) throw InputError("option '--timeout' expects a positive number of seconds");
    const long long threads = args.getInt("threads"), ranks = args.getInt("ranks");
    if (threads < 0)
      throw InputError("option '--threads' expects an integer >= 0, found " + args.get("threads"));
    if (ranks < 0) throw InputError("option '--ranks' expects an integer >= 0, found " + args.get("ranks"));
    if (args.has("map")) spec.partition_map = loadPartitionMap(args.get("map"), spec.scene.sources.size());
    const std::string balance = args.get("balance");
    if (balance != "spread" && balance != "cells")
      throw InputError("option '--balance' must be spread or cells, found '" + balance + "'");
    spec.balance = balance == "spread" ? WallJobSpec::Balance::Spread : WallJobSpec::Balance::Cells;
    spec.cache_bytes = cacheBytes(args);
    const std::string windows = args.get("windows");
    if (windows != "auto" && windows != "on" && windows != "off")
      throw InputError("option '--windows' must be auto, on or off, found '" + windows + "'");
    const bool config_has_windows = spec.wall.windows.mode != wall::WindowMode::None;
    if (windows == "on" && !config_has_windows)
      throw InputError(FileLoc{spec.wall.source, -1, -1, "windows.mode"},
                       "'--windows on' needs a wall configuration whose windows.mode is not \"none\"");
    open_windows = config_has_windows && (windows == "on" || (windows == "auto" && displayAvailable()));
    // SDL windows belong to one thread: in one process only a single display thread may open them.
    if (open_windows && !session && spec.wall.displayCount() > 1) {
      if (windows == "on")
        throw InputError("'--windows on' in one process needs a wall with one display rank; this one has " +
                         std::to_string(spec.wall.displayCount()) +
                         " (run it under mpirun to open its windows)");
      open_windows = false;
    }
    spec.hold_s = args.getDouble("hold");
    const int cores = std::max(1, int(std::thread::hardware_concurrency()));
    computes = session ? world - 1 - spec.wall.displayCount() : ranks > 0 ? int(ranks) : cores;
    // In one process the compute ranks share the cores: by default each gets its part of them.
    spec.threads = threads > 0 ? int(threads) : session ? 0 : std::max(1, cores / computes);
    // Every rank checks the frames' options alike; only the master keeps its source.
    WallJobContext job{spec, rank == 0, !session, open_windows};
    std::shared_ptr<FrameSource> frames = make_frames(job);
    if (rank == 0) spec.frames = std::move(frames);
  } catch (const InputError& e) {
    if (rank == 0) std::fprintf(stderr, "tessera: error: %s\n", e.what());
    return kExitInputError;
  }
  const std::vector<PartitionSource>& sources = spec.scene.sources;
  const ReadOptions read = spec.scene.read;
  spec.load_partition = [&sources, read](uint32_t i, uint64_t first, uint64_t count,
                                         const std::string& field) {
    ReadOptions range = read;
    range.field = field;
    range.first_cell = first;
    range.cell_count = count;
    return readPartition(sources[i], range);
  };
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
  const bool quiet = args.has("quiet");
  auto report = [&](const WallJobReport& r) {
    if (quiet) return;
    for (const FrameReport& f : r.frames) {
      std::printf("frame %llu: %llu particles, %zu ranks, %.3f s", (unsigned long long)f.frame_id,
                  (unsigned long long)f.particles, f.stats.size(), f.seconds);
      if (!std::isnan(f.error_estimate)) std::printf(", error estimate %.3f", f.error_estimate);
      if (!f.poster_path.empty()) std::printf(", poster %s", f.poster_path.c_str());
      if (!f.tiles_dir.empty()) std::printf(", tiles in %s", f.tiles_dir.c_str());
      std::printf("\n");
    }
    for (const FrameReport& f : r.frames) {
      const std::string clamp = clampWarning(f.cells_clamped, f.expected_particles_clamped,
                                             f.expected_particles, f.level, f.level_unclamped);
      if (!clamp.empty()) {
        std::fprintf(stderr, "tessera: frame %llu: %s\n", (unsigned long long)f.frame_id, clamp.c_str());
        break;  // once: the frames of a run share their scene
      }
    }
    std::printf("total %.3f s (load %.3f s)", r.seconds, r.load_seconds);
    if (!spec.stats_path.empty()) std::printf(", stats %s", spec.stats_path.c_str());
    std::printf("\n");
  };

  if (session) {
    MpiCommunicator comm;
    const wall::RankLayout ranks = wall::RankLayout::forJob(spec.wall, comm.size());
    try {
      if (ranks.rolesOf(wall::Rank{comm.rank()}).compute()) count_cells();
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

  // One process: master, display ranks and compute ranks as threads of an in-process group.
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
