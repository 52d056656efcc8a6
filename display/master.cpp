#include "display/master.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>

#include "common/base/error.h"
#include "common/base/progress.h"
#include "common/base/timing.h"
#include "common/model/subpixel_buffer.h"
#include "common/protocol/frame_spec.h"
#include "common/protocol/message_kind.h"
#include "display/presenters/poster.h"
#include "display/presenters/preview.h"
#include "display/stats_csv.h"
#include "wallconfig/tile_layout.h"

namespace tessera {

namespace {

// The union of what the compute ranks loaded.
DataExtent gatherDataSummaries(Communicator& comm, int compute_ranks, double timeout_s,
                               const std::function<void(uint64_t, uint64_t)>& progress) {
  DataExtent extent;
  progress(0, uint64_t(compute_ranks));
  for (int received = 0; received < compute_ranks; ++received) {
    const Message m =
        receiveOrThrow(comm, kTagToMaster, timeout_s, "the compute ranks to load their partitions");
    const MessageKind kind = peekMessageKind(m.payload);
    if (kind != MessageKind::DataSummary)
      throw RuntimeError("the master received an unexpected " + std::string(messageKindName(kind)) +
                         " message from rank " + std::to_string(m.source) + " while the data was loading");
    const DataSummary s = DataSummary::decode(m.payload);
    DataExtent e;
    if (s.lo[0] <= s.hi[0]) e.bounds = Bounds{{s.lo[0], s.lo[1], s.lo[2]}, {s.hi[0], s.hi[1], s.hi[2]}};
    e.smin = s.smin;
    e.smax = s.smax;
    extent.extend(e);
    progress(uint64_t(received + 1), uint64_t(compute_ranks));
  }
  return extent;
}

// Asks every compute rank to load its share again with another field.
void sendDataRequest(Communicator& comm, const wall::RankLayout& ranks, const std::string& field) {
  const std::vector<uint8_t> message = DataRequest{field}.encode();
  for (int c = 0; c < ranks.computeCount(); ++c) comm.send(ranks.computeRank(c).value, kTagFrame, message);
}

// Waits for every display rank's TileDone of `frame_id` and releases the swap; then for every rank's
// statistics (which may arrive before, between or after). Returns them in rank order, the master's own
// included.
std::vector<FrameStats> finishFrame(Communicator& comm, const wall::WallConfig& wall,
                                    const wall::RankLayout& ranks, uint64_t frame_id, double timeout_s,
                                    Image* preview) {
  std::vector<FrameStats> stats;
  int done = 0;
  auto take = [&](const Message& m) {
    const MessageKind kind = peekMessageKind(m.payload);
    if (kind == MessageKind::PreviewRows && preview) {
      const PosterRows rows = PosterRows::decode(m.payload, MessageKind::PreviewRows);
      if (rows.frame_id != frame_id)
        throw RuntimeError("the master received a preview of frame " + std::to_string(rows.frame_id) +
                           " from rank " + std::to_string(m.source) + " during frame " +
                           std::to_string(frame_id));
      placePreview(*preview, rows);
    } else if (kind == MessageKind::FrameStats) {
      stats.push_back(FrameStats::decode(m.payload));
      if (stats.back().frame_id != frame_id)
        throw RuntimeError("the master received the statistics of frame " +
                           std::to_string(stats.back().frame_id) + " from rank " + std::to_string(m.source) +
                           " during frame " + std::to_string(frame_id));
    } else if (kind == MessageKind::TileDone) {
      if (TileDone::decode(m.payload).frame_id != frame_id || ++done > ranks.displayCount())
        throw RuntimeError("the master received an unexpected tile-done message from rank " +
                           std::to_string(m.source) + " during frame " + std::to_string(frame_id));
    } else {
      throw RuntimeError("the master received an unexpected " + std::string(messageKindName(kind)) +
                         " message from rank " + std::to_string(m.source));
    }
  };
  while (done < ranks.displayCount())
    take(receiveOrThrow(comm, kTagToMaster, timeout_s,
                        "every display rank to finish frame " + std::to_string(frame_id)));
  if (wall.swap == wall::SwapMode::Barrier) {
    const std::vector<uint8_t> swap = Swap{frame_id}.encode();
    for (int d = 0; d < ranks.displayCount(); ++d)
      comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, swap);
  }
  while (int(stats.size()) < comm.size() - 1)
    take(receiveOrThrow(comm, kTagToMaster, timeout_s,
                        "the statistics of every rank for frame " + std::to_string(frame_id)));
  return stats;
}

}  // namespace

WallJobReport runMaster(Communicator& comm, const MasterSpec& spec) {
  TESSERA_CHECK(spec.wall && spec.ranks && spec.scene && spec.frames);
  const wall::WallConfig& wall = *spec.wall;
  const wall::RankLayout& ranks = *spec.ranks;
  const auto t_start = Clock::now();
  WallJobReport report;
  ProgressBar bar(spec.progress_bar);
  auto loading = [&](uint64_t done, uint64_t total) {
    bar.update("loading (compute ranks)", done, total);
    spec.frames->progress("loading", done, total);
  };
  DataExtent extent = gatherDataSummaries(comm, ranks.computeCount(), spec.timeout_s, loading);
  bar.finish();
  report.load_seconds = secondsSince(t_start);
  std::unique_ptr<StatsCsv> csv;
  if (!spec.stats_path.empty()) csv = std::make_unique<StatsCsv>(spec.stats_path);
  const glm::dvec3 wall_background(wall.background[0], wall.background[1], wall.background[2]);

  SceneRequest scene_request = *spec.scene;  // what frames change of it (field, TF, L, R) sticks
  uint64_t id = 0;                           // the next frame's number
  while (!spec.frames->done()) {
    std::vector<UiKey> keys;
    for (Message m; comm.receive(kTagKeys, m, 0.0);) keys.push_back(KeyPress::decode(m.payload).key);
    if (!keys.empty()) spec.frames->keys(keys);
    const std::optional<FrameRequest> request = spec.frames->next(id);
    if (!request) continue;  // nothing to render yet
    const auto t0 = Clock::now();
    const uint64_t sent_before = comm.bytesSent(), received_before = comm.bytesReceived();
    if (request->field && *request->field != scene_request.read.field) {
      // Another field: every compute rank reloads its share, and its range resolves the TF anew.
      scene_request.read.field = *request->field;
      sendDataRequest(comm, ranks, *request->field);
      extent = gatherDataSummaries(comm, ranks.computeCount(), spec.timeout_s, loading);
      bar.finish();
    }
    if (request->tf) scene_request.tf = *request->tf;
    if (request->level) scene_request.level = *request->level;
    SceneRequest frame_request = scene_request;
    if (request->camera) frame_request.camera = *request->camera;
    const Scene scene = resolveScene(frame_request, extent, wall.canvas_width, wall.canvas_height,
                                     wall_background, request->framing);
    FrameSpec frame;
    frame.frame_id = id;
    frame.camera = scene.camera;
    frame.tf = scene.tf;
    frame.field = scene_request.read.field;
    frame.level = scene.level;
    frame.repetitions = request->repetitions ? *request->repetitions : scene.repetitions;
    frame.first_repetition = request->first_repetition;
    frame.accumulate = request->accumulate;
    frame.seed = scene.seed;
    frame.count = scene.count;
    frame.dt = scene.dt;
    frame.background = scene.background;
    frame.tiles_dir = request->tiles_dir;
    frame.preview_scale = request->preview_scale;
    frame.track_noise = request->track_noise.value_or(frame.first_repetition + frame.repetitions >= 2);
    sendFrameSpec(comm, frame);

    FrameReport fr;
    fr.frame_id = id;
    fr.camera = scene.camera;
    fr.field = frame.field;
    fr.level = frame.level;
    fr.first_repetition = frame.first_repetition;
    fr.repetitions = frame.repetitions;
    fr.dt = scene.dt;
    fr.background = scene.background;
    fr.poster_path = request->poster_path;
    fr.tiles_dir = request->tiles_dir;
    if (frame.preview_scale > 0) {
      fr.preview = Image(previewSide(wall.canvas_width, frame.preview_scale),
                         previewSide(wall.canvas_height, frame.preview_scale));
      const uint32_t bg = packRgb(scene.background);
      for (size_t i = 0; i < fr.preview->rgb.size(); i += 3)
        fr.preview->rgb[i] = uint8_t(bg >> 16), fr.preview->rgb[i + 1] = uint8_t(bg >> 8),
        fr.preview->rgb[i + 2] = uint8_t(bg);
    }
    fr.stats = finishFrame(comm, wall, ranks, id, spec.timeout_s, fr.preview ? &*fr.preview : nullptr);
    fr.seconds = secondsSince(t0);
    const auto t_poster = Clock::now();
    // A poster of many strips gets its own bar; a sequence of frames one bar for all of them.
    const std::optional<uint64_t> frames = spec.frames->frameCount();
    assemblePoster(comm, wall, ranks, request->poster_path, scene.background, id, spec.poster_strip_rows,
                   spec.timeout_s, [&](uint64_t done, uint64_t total) {
                     if (!frames || *frames == 1) bar.update("poster (rows)", done, total);
                     spec.frames->progress("poster", done, total);
                   });
    if (frames && *frames > 1) bar.update("frames", id + 1, *frames);
    fr.poster_seconds = secondsSince(t_poster);

    FrameStats own;
    own.frame_id = id;
    own.rank = comm.rank();
    own.role = RankRole::Master;
    own.seconds.present = fr.poster_seconds;
    comm.flushSends();
    own.bytes_sent = comm.bytesSent() - sent_before;
    own.bytes_received = comm.bytesReceived() - received_before;
    own.peak_rss_bytes = peakRssBytes();
    fr.stats.push_back(own);
    std::sort(fr.stats.begin(), fr.stats.end(),
              [](const FrameStats& a, const FrameStats& b) { return a.rank < b.rank; });
    double noise = 0;
    uint64_t samples = 0;
    for (const FrameStats& s : fr.stats) {
      if (s.role == RankRole::Compute) {
        fr.particles += s.particles;
        fr.cells_clamped += s.cells_clamped;
        fr.expected_particles += s.expected_particles;
        fr.expected_particles_clamped += s.expected_particles_clamped;
        fr.level_unclamped = std::max(fr.level_unclamped, s.level_unclamped);
      }
      if (s.role == RankRole::Display) noise += s.noise_sum_squared, samples += s.noise_samples;
    }
    fr.error_estimate = samples ? std::sqrt(noise / double(samples)) : NAN;
    // The master's row of the CSV carries the whole frame's estimate.
    for (FrameStats& s : fr.stats)
      if (s.role == RankRole::Master) s.noise_sum_squared = noise, s.noise_samples = samples;
    if (csv) csv->write(fr.stats);
    spec.frames->finished(fr);
    if (spec.keep_reports) report.frames.push_back(std::move(fr));
    ++id;
  }
  bar.finish();
  FrameSpec quit;
  quit.frame_id = id;
  quit.quit = true;
  sendFrameSpec(comm, quit);
  comm.flushSends();
  report.seconds = secondsSince(t_start);
  return report;
}

}  // namespace tessera
