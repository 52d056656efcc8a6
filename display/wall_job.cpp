// The three roles of the distributed wall pipeline; the protocol is docs/PROTOCOL.md.
#include "display/wall_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include <sys/resource.h>

#include "common/base/error.h"
#include "common/protocol/frame_spec.h"
#include "common/protocol/message_kind.h"
#include "common/io/png_strip_writer.h"
#include "common/protocol/tile_runs.h"
#include "compute/model/optical_depth_table.h"
#include "compute/sampling/particle_generator.h"
#include "compute/projection/tile_router.h"
#include "display/local_renderer.h"
#include "compute/work/work_assignment.h"
#include "display/compositing/pixel_accumulator.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

uint64_t peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return uint64_t(u.ru_maxrss) * 1024;  // ru_maxrss is in KiB on Linux
}

// Receives one message or fails with a message saying who waited for what.
Message receiveOrFail(Communicator& comm, int tag, double timeout_s, const std::string& waiting_for) {
  Message m;
  if (!comm.receive(tag, m, timeout_s))
    throw RuntimeError("rank " + std::to_string(comm.rank()) + " waited " + std::to_string(int(timeout_s)) +
                       " s for " + waiting_for + "; a rank has stopped or is far too slow (see --timeout)");
  return m;
}

std::vector<std::vector<WorkUnit>> workTable(const WallJobSpec& spec, int compute_count) {
  if (spec.partition_map.empty()) return assignWork(spec.partition_cells, compute_count);
  if (int(spec.partition_map.size()) != compute_count)
    throw InputError("the partition map lists " + std::to_string(spec.partition_map.size()) +
                     " compute ranks, but the job has " + std::to_string(compute_count));
  return wholePartitions(spec.partition_map);
}

// ----------------------------------------------------------------------------------------------------
// Compute rank.

void runCompute(Communicator& comm, const WallJobSpec& spec, const wall::RankLayout& ranks,
                int compute_index) {
  const wall::TileLayout layout(spec.wall);
  FrameStats stats;
  stats.rank = comm.rank();
  stats.role = RankRole::Compute;

  // Load this rank's share (the mapping table), and tell the master what it holds.
  const auto t_load = Clock::now();
  const auto table = workTable(spec, ranks.computeCount());
  std::vector<Partition> parts;
  DataSummary summary;
  summary.rank = comm.rank();
  Bounds bounds;
  summary.smin = INFINITY;
  summary.smax = -INFINITY;
  for (const WorkUnit& unit : table[size_t(compute_index)]) {
    parts.push_back(spec.load_partition(unit.partition, unit.first_cell, unit.cell_count));
    const Partition& p = parts.back();
    bounds.extend(p.bounds());
    summary.cells += p.cellCount();
    summary.memory_bytes += p.memoryBytes();
    for (float v : p.scalars)
      if (std::isfinite(v))
        summary.smin = std::min(summary.smin, double(v)), summary.smax = std::max(summary.smax, double(v));
  }
  summary.partitions = parts.size();
  for (int a = 0; a < 3; ++a) summary.lo[a] = bounds.lo[a], summary.hi[a] = bounds.hi[a];
  summary.load_seconds = since(t_load);
  stats.seconds.load = summary.load_seconds;
  comm.send(0, kTagToMaster, summary.encode());

  std::vector<uint8_t> bytes;
  comm.broadcast(bytes, 0);
  const FrameSpec frame = decodeFrameSpec(bytes);

  const View view(frame.camera, layout.canvasWidth(), layout.canvasHeight(), Bounds{});
  const OpticalDepthTable tau(frame.tf);
  GeneratorSettings gs;
  gs.level = frame.level;
  gs.dt = frame.dt;
  gs.seed = frame.seed;
  const ParticleGenerator generator(tau, view, gs);
  TileRouter router(view, frame.level, frame.tf, layout);

  uint64_t active = 0;
  auto flush = [&](uint32_t rep) {
    router.drain([&](int tile, const SubpixelBuffer& buffer) {
      auto t0 = Clock::now();
      active += buffer.activeCount();
      auto messages = encodeTileRuns(buffer, frame.frame_id, rep, uint32_t(tile));
      stats.seconds.encode += since(t0);
      t0 = Clock::now();
      const int dest = ranks.displayRank(spec.wall.displays.ownerOf(wall::TileId{tile})).value;
      for (const auto& m : messages) comm.send(dest, kTagTileData, m);
      stats.seconds.send += since(t0);
    });
  };

  // Particles are generated in batches and then routed, so the two stages can be timed apart
  // without a clock read per particle; the batch bounds the memory.
  constexpr size_t kBatch = 8192;
  std::vector<Particle> batch;
  batch.reserve(kBatch);
  auto route_batch = [&] {
    const auto t0 = Clock::now();
    for (const Particle& p : batch) router.route(p);
    stats.seconds.project += since(t0);
    batch.clear();
  };
  GenerationStats gen_stats;
  for (int rep = 0; rep < frame.repetitions; ++rep) {
    for (const Partition& part : parts) {
      for (size_t c = 0; c < part.cellCount(); ++c) {
        const auto t0 = Clock::now();
        generator.generate(part, c, uint32_t(rep), gen_stats, [&](const Particle& p) {
          batch.push_back(p);
          if (batch.size() == kBatch) {
            stats.seconds.generate += since(t0);
            route_batch();
          }
        });
        stats.seconds.generate += since(t0);
        if (batch.size() >= kBatch / 2) route_batch();
        if (router.memoryBytes() > spec.compute_buffer_bytes) flush(uint32_t(rep));
      }
    }
    route_batch();
    flush(uint32_t(rep));
    // Every display rank learns that this rank is done with the repetition, with or without runs.
    EndOfRepetition end;
    end.frame_id = frame.frame_id;
    end.repetition = uint32_t(rep);
    end.compute_rank = comm.rank();
    end.particles = gen_stats.particles;
    const auto message = end.encode();
    for (int d = 0; d < ranks.displayCount(); ++d)
      comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagTileData, message);
  }
  // generate was timed around whole cells and includes the routed batches: take those out.
  stats.seconds.generate = std::max(0.0, stats.seconds.generate - stats.seconds.project);
  stats.frame_id = frame.frame_id;
  stats.particles = gen_stats.particles;
  stats.active_subpixels = active;
  comm.flushSends();
  stats.bytes_sent = comm.bytesSent();
  stats.bytes_received = comm.bytesReceived();
  stats.peak_rss_bytes = peakRssBytes();
  comm.send(0, kTagToMaster, stats.encode());
  comm.flushSends();
}

// ----------------------------------------------------------------------------------------------------
// Display rank.

void runDisplay(Communicator& comm, const WallJobSpec& spec, const wall::RankLayout& ranks,
                int display_index) {
  const wall::TileLayout layout(spec.wall);
  FrameStats stats;
  stats.rank = comm.rank();
  stats.role = RankRole::Display;
  std::unique_ptr<TilePresenter> presenter;
  if (spec.make_presenter) presenter = spec.make_presenter(display_index);

  std::vector<uint8_t> bytes;
  comm.broadcast(bytes, 0);
  const FrameSpec frame = decodeFrameSpec(bytes);
  stats.frame_id = frame.frame_id;
  const int L = frame.level;

  const auto my_tiles = spec.wall.displays.tilesOf(wall::DisplayIndex{display_index});
  std::map<int, size_t> slot;  // tile id -> position in my_tiles
  std::vector<PixelAccumulator> acc;
  for (size_t i = 0; i < my_tiles.size(); ++i) {
    const wall::PixelRect& r = layout.tileRect(my_tiles[i]);
    slot[my_tiles[i].value] = i;
    acc.emplace_back(r.x, r.y, r.width, r.height, L);
  }

  // Per repetition in flight: one buffer per tile (created when runs arrive) and how many compute
  // ranks have finished it.
  struct Pending {
    std::vector<std::unique_ptr<SubpixelBuffer>> tiles;
    int ends = 0;
  };
  std::map<uint32_t, Pending> pending;
  const int computes = ranks.computeCount();
  int resolved_reps = 0;
  while (resolved_reps < frame.repetitions) {
    const Message m = receiveOrFail(comm, kTagTileData, spec.timeout_s,
                                    "tile data of frame " + std::to_string(frame.frame_id) + " (" +
                                        std::to_string(resolved_reps) + " of " +
                                        std::to_string(frame.repetitions) + " repetitions complete)");
    const auto t0 = Clock::now();
    const MessageKind kind = peekMessageKind(m.payload);
    if (kind == MessageKind::TileRuns) {
      const TileRunsHeader h = peekTileRunsHeader(m.payload);
      const auto it = slot.find(int(h.tile));
      if (it == slot.end() || h.frame_id != frame.frame_id || h.repetition >= uint32_t(frame.repetitions))
        throw RuntimeError("display rank " + std::to_string(comm.rank()) + " received runs for tile " +
                           std::to_string(h.tile) + ", frame " + std::to_string(h.frame_id) +
                           ", repetition " + std::to_string(h.repetition) + " from rank " +
                           std::to_string(m.source) + ", which it does not own or expect");
      Pending& p = pending[h.repetition];
      if (p.tiles.empty()) p.tiles.resize(my_tiles.size());
      auto& buf = p.tiles[it->second];
      if (!buf) buf = std::make_unique<SubpixelBuffer>(makeTileBuffer(layout, int(h.tile), L));
      stats.active_subpixels += mergeTileRuns(m.payload, *buf);
      stats.seconds.composite += since(t0);
    } else if (kind == MessageKind::EndOfRepetition) {
      const EndOfRepetition e = EndOfRepetition::decode(m.payload);
      if (e.frame_id != frame.frame_id || e.repetition >= uint32_t(frame.repetitions))
        throw RuntimeError("display rank " + std::to_string(comm.rank()) +
                           " received the end of repetition " + std::to_string(e.repetition) + " of frame " +
                           std::to_string(e.frame_id) + " from rank " + std::to_string(m.source) +
                           " while rendering frame " + std::to_string(frame.frame_id) + " with " +
                           std::to_string(frame.repetitions) + " repetitions");
      Pending& p = pending[e.repetition];
      if (++p.ends == computes) {
        const auto t1 = Clock::now();
        if (p.tiles.empty()) p.tiles.resize(my_tiles.size());
        for (size_t i = 0; i < my_tiles.size(); ++i) {
          if (p.tiles[i])
            acc[i].add(*p.tiles[i]);
          else
            acc[i].add(makeTileBuffer(layout, my_tiles[i].value, L));  // nothing landed: all background
        }
        pending.erase(e.repetition);
        ++resolved_reps;
        stats.seconds.resolve += since(t1);
      }
    } else {
      throw RuntimeError("display rank " + std::to_string(comm.rank()) + " received an unexpected " +
                         messageKindName(kind) + " message from rank " + std::to_string(m.source));
    }
  }

  auto t0 = Clock::now();
  const uint32_t bg = backgroundRgb(frame.background);
  std::vector<Image> images;
  for (auto& a : acc) images.push_back(a.resolve(bg));
  stats.seconds.resolve += since(t0);
  if (presenter)
    for (size_t i = 0; i < my_tiles.size(); ++i) presenter->upload(my_tiles[i].value, images[i]);

  TileDone done;
  done.frame_id = frame.frame_id;
  done.display_rank = comm.rank();
  done.tiles = uint32_t(my_tiles.size());
  comm.send(0, kTagToMaster, done.encode());
  if (spec.wall.swap == wall::SwapMode::Barrier) {
    const Message m = receiveOrFail(comm, kTagToDisplay, spec.timeout_s,
                                    "the swap of frame " + std::to_string(frame.frame_id));
    const Swap swap = Swap::decode(m.payload);
    if (swap.frame_id != frame.frame_id)
      throw RuntimeError("display rank " + std::to_string(comm.rank()) + " got the swap of frame " +
                         std::to_string(swap.frame_id) + " while showing frame " +
                         std::to_string(frame.frame_id));
  }
  t0 = Clock::now();
  if (presenter) presenter->present();
  if (!spec.tiles_dir.empty()) {
    std::filesystem::create_directories(spec.tiles_dir);
    for (size_t i = 0; i < my_tiles.size(); ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "/tile_%03d.png", my_tiles[i].value);
      writePng(spec.tiles_dir + name, images[i]);
    }
  }
  stats.seconds.present = since(t0);
  comm.flushSends();
  stats.bytes_sent = comm.bytesSent();
  stats.bytes_received = comm.bytesReceived();
  stats.peak_rss_bytes = peakRssBytes();
  comm.send(0, kTagToMaster, stats.encode());

  // Serve poster strips until the master's end marker.
  const wall::PosterLayout poster = wall::posterLayout(layout, spec.wall.poster_bezels);
  for (;;) {
    const Message m = receiveOrFail(comm, kTagToDisplay, spec.timeout_s, "poster requests");
    const PosterRequest req = PosterRequest::decode(m.payload);
    if (req.isEnd()) break;
    for (const wall::PosterPiece& piece : poster.pieces) {
      const auto it = slot.find(piece.tile.value);
      if (it == slot.end()) continue;
      const int y0 = std::max(req.y0, piece.dest_y),
                y1 = std::min(req.y1, piece.dest_y + piece.source.height);
      if (y0 >= y1) continue;
      const Image& img = images[it->second];
      PosterRows rows;
      rows.frame_id = frame.frame_id;
      rows.tile = uint32_t(piece.tile.value);
      rows.x = piece.dest_x;
      rows.y0 = y0;
      rows.width = piece.source.width;
      rows.rows = y1 - y0;
      rows.rgb.resize(size_t(rows.width) * size_t(rows.rows) * 3);
      for (int y = y0; y < y1; ++y) {
        // piece.source is in tile-local pixels.
        const int ty = piece.source.y + (y - piece.dest_y), tx = piece.source.x;
        std::copy_n(img.pixel(tx, ty), size_t(rows.width) * 3,
                    rows.rgb.data() + size_t(y - y0) * size_t(rows.width) * 3);
      }
      comm.send(0, kTagToMaster, rows.encode());
    }
  }
  comm.flushSends();
  if (presenter && spec.hold_s > 0) presenter->hold(spec.hold_s);
}

// ----------------------------------------------------------------------------------------------------
// Master.

void writeStatsCsv(const std::string& path, const std::vector<FrameStats>& stats) {
  std::ofstream out(path);
  if (!out) throw RuntimeError("cannot write the statistics file " + path);
  out << "frame,rank,role,load_s,generate_s,project_s,encode_s,send_s,composite_s,resolve_s,present_s,"
         "particles,active_subpixels,bytes_sent,bytes_received,peak_rss_mb\n";
  for (const FrameStats& s : stats) {
    const StageSeconds& t = s.seconds;
    out << s.frame_id << ',' << s.rank << ',' << rankRoleName(s.role) << ',' << t.load << ',' << t.generate
        << ',' << t.project << ',' << t.encode << ',' << t.send << ',' << t.composite << ',' << t.resolve
        << ',' << t.present << ',' << s.particles << ',' << s.active_subpixels << ',' << s.bytes_sent << ','
        << s.bytes_received << ',' << double(s.peak_rss_bytes) / (1 << 20) << '\n';
  }
  if (!out.flush()) throw RuntimeError("cannot write the statistics file " + path);
}

WallJobReport runMaster(Communicator& comm, const WallJobSpec& spec, const wall::RankLayout& ranks) {
  const auto t_start = Clock::now();
  const wall::TileLayout layout(spec.wall);
  WallJobReport report;
  FrameStats own;
  own.role = RankRole::Master;
  own.rank = comm.rank();

  // What the compute ranks loaded: bounds for the camera, the range for the transfer function.
  Bounds bounds;
  double smin = INFINITY, smax = -INFINITY;
  std::vector<Message> early;  // messages for a later phase that arrived first
  for (int received = 0; received < ranks.computeCount();) {
    Message m =
        receiveOrFail(comm, kTagToMaster, spec.timeout_s, "the compute ranks to load their partitions");
    if (peekMessageKind(m.payload) != MessageKind::DataSummary) {
      early.push_back(std::move(m));
      continue;
    }
    const DataSummary s = DataSummary::decode(m.payload);
    if (s.lo[0] <= s.hi[0]) bounds.extend(Bounds{{s.lo[0], s.lo[1], s.lo[2]}, {s.hi[0], s.hi[1], s.hi[2]}});
    smin = std::min(smin, s.smin);
    smax = std::max(smax, s.smax);
    ++received;
  }
  if (bounds.empty()) throw InputError("the dataset has no cells to render");
  if (!(smin <= smax)) smin = smax = 0;  // no finite value anywhere: nothing will be visible

  FrameSpec frame;
  frame.tf = spec.tf;
  frame.tf.resolveRange(smin, smax);
  const double aspect = double(layout.canvasWidth()) / double(layout.canvasHeight());
  frame.camera = spec.camera ? *spec.camera
                             : Camera::framing(bounds, aspect, spec.azimuth, spec.elevation, spec.zoom,
                                               spec.orthographic);
  // Every rank must use the same near plane; View derives it from the scene, which only the master knows.
  if (frame.camera.near_dist == 0 && !frame.camera.orthographic)
    frame.camera.near_dist =
        View(frame.camera, layout.canvasWidth(), layout.canvasHeight(), bounds).nearDistance();
  frame.field = spec.field;
  frame.level = spec.level;
  frame.repetitions = spec.repetitions;
  frame.seed = spec.seed;
  frame.dt = spec.dt > 0 ? spec.dt : frame.tf.dt > 0 ? frame.tf.dt : bounds.diagonal() / 100.0;
  if (!(frame.dt > 0)) frame.dt = 1.0;
  frame.background = spec.background       ? *spec.background
                     : frame.tf.background ? *frame.tf.background
                                           : glm::dvec3(spec.wall.background[0], spec.wall.background[1],
                                                        spec.wall.background[2]);
  std::vector<uint8_t> bytes = encodeFrameSpec(frame);
  comm.broadcast(bytes, 0);
  report.camera = frame.camera;
  report.dt = frame.dt;
  report.background = frame.background;

  // Every display rank resolved its tiles: release the swap barrier. Statistics arrive meanwhile.
  std::vector<FrameStats> stats;
  auto take = [&](const Message& m) {
    const MessageKind kind = peekMessageKind(m.payload);
    if (kind == MessageKind::FrameStats) {
      stats.push_back(FrameStats::decode(m.payload));
      return false;
    }
    if (kind == MessageKind::TileDone) return true;
    throw RuntimeError("the master received an unexpected " + std::string(messageKindName(kind)) +
                       " message from rank " + std::to_string(m.source));
  };
  int done = 0;
  for (const Message& m : early) done += take(m);
  while (done < ranks.displayCount())
    done += take(receiveOrFail(comm, kTagToMaster, spec.timeout_s,
                               "every display rank to finish frame " + std::to_string(frame.frame_id)));
  if (spec.wall.swap == wall::SwapMode::Barrier) {
    Swap swap;
    swap.frame_id = frame.frame_id;
    const auto message = swap.encode();
    for (int d = 0; d < ranks.displayCount(); ++d)
      comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, message);
  }
  while (int(stats.size()) < comm.size() - 1)
    if (take(receiveOrFail(comm, kTagToMaster, spec.timeout_s, "the statistics of every rank")))
      throw RuntimeError("the master received a second tile-done message");

  // The poster, strip by strip: no process holds the whole image.
  if (!spec.poster_path.empty()) {
    const auto t0 = Clock::now();
    const wall::PosterLayout poster = wall::posterLayout(layout, spec.wall.poster_bezels);
    const int strip = spec.poster_strip_rows > 0 ? spec.poster_strip_rows
                                                 : std::max(1, int((64u << 20) / (size_t(poster.width) * 3)));
    PngStripWriter writer(spec.poster_path, poster.width, poster.height);
    const uint8_t bg[3] = {uint8_t((backgroundRgb(frame.background) >> 16) & 0xff),
                           uint8_t((backgroundRgb(frame.background) >> 8) & 0xff),
                           uint8_t(backgroundRgb(frame.background) & 0xff)};
    std::vector<uint8_t> rows;
    for (int y0 = 0; y0 < poster.height; y0 += strip) {
      const int y1 = std::min(poster.height, y0 + strip);
      rows.resize(size_t(poster.width) * size_t(y1 - y0) * 3);
      for (size_t i = 0; i < rows.size(); i += 3) std::copy_n(bg, 3, rows.data() + i);
      int expected = 0;
      std::vector<bool> asked(size_t(ranks.displayCount()), false);
      for (const wall::PosterPiece& piece : poster.pieces) {
        if (std::max(y0, piece.dest_y) >= std::min(y1, piece.dest_y + piece.source.height)) continue;
        ++expected;
        asked[size_t(spec.wall.displays.ownerOf(piece.tile).value)] = true;
      }
      PosterRequest req{frame.frame_id, y0, y1};
      for (int d = 0; d < ranks.displayCount(); ++d)
        if (asked[size_t(d)])
          comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, req.encode());
      for (int got = 0; got < expected; ++got) {
        const Message m = receiveOrFail(comm, kTagToMaster, spec.timeout_s, "poster rows");
        const PosterRows r = PosterRows::decode(m.payload);
        if (r.y0 < y0 || r.y0 + r.rows > y1 || r.x < 0 || r.x + r.width > poster.width)
          throw RuntimeError("poster rows from rank " + std::to_string(m.source) + " fall outside the strip");
        for (int y = 0; y < r.rows; ++y)
          std::copy_n(r.rgb.data() + size_t(y) * size_t(r.width) * 3, size_t(r.width) * 3,
                      rows.data() + (size_t(r.y0 - y0 + y) * size_t(poster.width) + size_t(r.x)) * 3);
      }
      writer.writeRows(rows.data(), y1 - y0);
    }
    writer.finish();
    own.seconds.present = since(t0);
  }
  const auto end = PosterRequest::end(frame.frame_id).encode();
  for (int d = 0; d < ranks.displayCount(); ++d)
    comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, end);
  comm.flushSends();

  own.frame_id = frame.frame_id;
  own.bytes_sent = comm.bytesSent();
  own.bytes_received = comm.bytesReceived();
  own.peak_rss_bytes = peakRssBytes();
  stats.push_back(own);
  std::sort(stats.begin(), stats.end(),
            [](const FrameStats& a, const FrameStats& b) { return a.rank < b.rank; });
  for (const FrameStats& s : stats)
    if (s.role == RankRole::Compute) report.particles += s.particles;
  if (!spec.stats_path.empty()) writeStatsCsv(spec.stats_path, stats);
  report.stats = std::move(stats);
  report.seconds = since(t_start);
  return report;
}

}  // namespace

WallJobReport runWallRank(Communicator& comm, const WallJobSpec& spec) {
  const wall::RankLayout ranks = wall::RankLayout::forJob(spec.wall, comm.size());
  if (ranks.singleProcess())
    throw InputError("a wall job needs a master, " + std::to_string(spec.wall.displayCount()) +
                     " display rank(s) and at least one compute rank");
  const wall::RankRoles roles = ranks.rolesOf(wall::Rank{comm.rank()});
  if (roles.master) return runMaster(comm, spec, ranks);
  if (roles.display())
    runDisplay(comm, spec, ranks, roles.displays.front().value);
  else
    runCompute(comm, spec, ranks, roles.compute_index);
  return {};
}

}  // namespace tessera
