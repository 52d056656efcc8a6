#include "display/live/path_frames.h"

#include <thread>

#include "common/base/error.h"
#include "common/io/dataset.h"

namespace tessera {

PathPlayer::PathPlayer(CameraPath path, double fps, int laps)
    : path_(std::move(path)), fps_(fps), laps_(laps), start_(Clock::now()) {
  times_ = fps > 0 ? path_.frameTimes(fps) : path_.frameTimes();
  TESSERA_CHECK(!times_.empty());
}

bool PathPlayer::done() const {
  if (!path_.options().loop) return index_ >= times_.size();
  return laps_ > 0 && lap_ >= laps_;
}

std::optional<uint64_t> PathPlayer::frameCount() const {
  if (!path_.options().loop) return times_.size();
  if (laps_ == 0) return std::nullopt;
  return times_.size() * uint64_t(laps_);
}

double PathPlayer::time() const {
  return last_t_;
}

FrameRequest PathPlayer::next() {
  TESSERA_CHECK(!done());
  const double t = times_[index_];
  if (fps_ > 0) {
    if (frames_ == 0) start_ = Clock::now();
    const auto due = start_ + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(double(frames_) / fps_));
    std::this_thread::sleep_until(due);
  }
  FrameRequest r;
  r.camera = path_.cameraAt(t);
  const SceneChanges scene = path_.sceneAt(t);
  r.field = scene.field;
  if (scene.tf) {
    if (!tf_ || tf_->first != *scene.tf) tf_.emplace(*scene.tf, TransferFunction::load(*scene.tf));
    r.tf = tf_->second;
  }
  r.level = scene.level;
  r.repetitions = scene.repetitions;
  last_t_ = t;
  ++frames_;
  if (++index_ == times_.size() && path_.options().loop) {
    index_ = 0;
    ++lap_;
  }
  return r;
}

void checkPathAgainstScene(const CameraPath& path, const SceneRequest& scene, const std::string& path_file) {
  const PartitionInfo info = describePartition(scene.sources.front());
  for (const std::string& field : path.fields()) {
    bool found = false;
    for (const FieldInfo& f : info.fields) found = found || f.name == field;
    if (!found)
      throw InputError(
          FileLoc{path_file, -1, -1, "keyframes"},
          "the path asks for field '" + field + "', which " + scene.sources.front().path + " does not have");
  }
  for (size_t k = 0; k < path.keyframes().size(); ++k) {
    const SceneChanges s = path.sceneAt(path.keyframes()[k].t);
    const uint64_t level = uint64_t(s.level.value_or(scene.level)),
                   reps = uint64_t(s.repetitions.value_or(scene.repetitions));
    if (level * level * reps > kMaxSamplesPerPixel)
      throw InputError(FileLoc{path_file, -1, -1, "keyframes[" + std::to_string(k) + "]"},
                       "L = " + std::to_string(level) + " with R = " + std::to_string(reps) + " averages " +
                           std::to_string(level * level * reps) + " samples per pixel; at most " +
                           std::to_string(kMaxSamplesPerPixel) + " are supported");
  }
}

PathFrames::PathFrames(CameraPath path, double fps, int laps, std::string poster_pattern,
                       std::string tiles_pattern)
    : player_(std::move(path), fps, laps),
      poster_pattern_(std::move(poster_pattern)),
      tiles_pattern_(std::move(tiles_pattern)) {}

std::optional<FrameRequest> PathFrames::next(uint64_t frame_id) {
  FrameRequest r = player_.next();
  if (!poster_pattern_.empty()) r.poster_path = framePath(poster_pattern_, frame_id);
  if (!tiles_pattern_.empty()) r.tiles_dir = framePath(tiles_pattern_, frame_id);
  return r;
}

void PathFrames::keys(const std::vector<UiKey>& keys) {
  for (UiKey k : keys) quit_ = quit_ || k == UiKey::Quit;
}

}  // namespace tessera
