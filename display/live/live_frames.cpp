#include "display/live/live_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <type_traits>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "display/frame_source.h"

namespace tessera {

namespace {

std::string fixed(double v, int digits) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

// A value of the stats line is one word: spaces in names become '_'.
std::string word(std::string s) {
  for (char& c : s)
    if (c == ' ' || c == '\t') c = '_';
  return s.empty() ? "-" : s;
}

std::string vec(const glm::dvec3& v) {
  return fixed(v.x, 6) + "," + fixed(v.y, 6) + "," + fixed(v.z, 6);
}

// Whether a file can be created at `path` (a snapshot must not end the service with a failed write).
bool writable(const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::app);
  return bool(out);
}

}  // namespace

LiveFrames::LiveFrames(const SceneRequest& scene, const LiveOptions& options,
                       std::unique_ptr<control::CommandServer> server, SurfaceFactory make_surface)
    : scene_(scene),
      options_(options),
      server_(std::move(server)),
      make_surface_(std::move(make_surface)),
      camera_(scene.framing, scene.camera),
      moving_level_(scene.level) {
  for (const FieldInfo& f : describePartition(scene.sources.front()).fields) fields_.push_back(f.name);
  tf_names_ = TransferFunction::presetNames();
  const auto it = std::find(tf_names_.begin(), tf_names_.end(), scene.tf.name);
  tf_index_ = it == tf_names_.end() ? tf_names_.size() - 1 : size_t(it - tf_names_.begin());
}

LiveFrames::~LiveFrames() = default;

void LiveFrames::reply(const std::optional<control::ReplyTo>& to, const std::string& line) {
  if (to && server_) server_->reply(*to, line);
}

std::string LiveFrames::setField(const std::string& name) {
  if (std::find(fields_.begin(), fields_.end(), name) == fields_.end()) {
    std::string list;
    for (const std::string& f : fields_) list += (list.empty() ? "" : ", ") + f;
    return "no field named '" + name + "' in " + scene_.sources.front().path + "; fields: " + list;
  }
  if (name != scene_.read.field) {
    scene_.read.field = name;
    ++scene_version_;
  }
  return "";
}

std::string LiveFrames::setTransferFunction(const std::string& name_or_file) {
  try {
    scene_.tf = TransferFunction::load(name_or_file);
  } catch (const InputError& e) {
    return e.what();
  }
  ++scene_version_;
  return "";
}

std::string LiveFrames::setQuality(int level, int repetitions) {
  if (level < 1 || level > kMaxLevel || repetitions < 1 || repetitions > kMaxRepetitions ||
      uint64_t(level) * uint64_t(level) * uint64_t(repetitions) > kMaxSamplesPerPixel)
    return "quality " + std::to_string(level) + " " + std::to_string(repetitions) + " is out of range";
  if (level != scene_.level) {
    scene_.level = level;
    moving_level_ = std::min(moving_level_, level);
    if (moving_level_ < 1) moving_level_ = 1;
    ++scene_version_;
  }
  // Fewer repetitions than the image already holds cannot be taken out of it: start the view again.
  if (repetitions < shown_.repetitions) ++scene_version_;
  scene_.repetitions = repetitions;
  return "";
}

std::string LiveFrames::statsLine() const {
  const Camera& c = shown_.camera;
  return "ok frame=" + std::to_string(shown_.frame_id) + " camera=eye:" + vec(c.eye) +
         ";center:" + vec(c.center) + ";up:" + vec(c.up) + ";fovy:" + fixed(c.fovy_deg, 6) +
         " field=" + word(scene_.read.field) + " tf=" + word(scene_.tf.name) +
         " L=" + std::to_string(shown_.level) + " R=" + std::to_string(shown_.repetitions) +
         " R_requested=" + std::to_string(scene_.repetitions) +
         " particles=" + std::to_string(shown_.particles) + " frame_s=" + fixed(shown_.seconds, 4) +
         " error_estimate=" +
         (std::isnan(shown_.error_estimate) ? std::string("nan") : fixed(shown_.error_estimate, 4));
}

std::vector<std::string> LiveFrames::hud() const {
  const bool refined = shown_.view == viewVersion() && shown_.level == scene_.level &&
                       shown_.repetitions >= scene_.repetitions;
  return {"frame " + std::to_string(shown_.frame_id) + "   " + fixed(shown_.seconds, 3) + " s   " +
              fixed(double(shown_.particles) * 1e-6, 2) + " M particles",
          "L " + std::to_string(shown_.level) + " of " + std::to_string(scene_.level) + "   R " +
              std::to_string(shown_.repetitions) + " of " + std::to_string(scene_.repetitions) +
              (refined ? "   done" : "   refining"),
          "field " + scene_.read.field + "   tf " + scene_.tf.name + "   error ~ " +
              (std::isnan(shown_.error_estimate) ? std::string("-") : fixed(shown_.error_estimate, 2)) +
              " (8-bit RMSE)",
          "keys: drag rotate, right-drag pan, wheel zoom, f field, t tf, up/down L, left/right R, r reset, "
          "p poster, q quit"};
}

void LiveFrames::apply(UiKey key) {
  switch (key) {
    case UiKey::Quit:
      quit_ = true;
      break;
    case UiKey::NextField:
      if (!fields_.empty()) {
        const auto it = std::find(fields_.begin(), fields_.end(), scene_.read.field);
        const size_t i = it == fields_.end() ? 0 : size_t(it - fields_.begin() + 1) % fields_.size();
        setField(fields_[i]);
      }
      break;
    case UiKey::NextTf:
      tf_index_ = (tf_index_ + 1) % tf_names_.size();
      setTransferFunction(tf_names_[tf_index_]);
      break;
    case UiKey::LevelUp:
      setQuality(scene_.level + 1, scene_.repetitions);
      break;
    case UiKey::LevelDown:
      setQuality(std::max(1, scene_.level - 1), scene_.repetitions);
      break;
    case UiKey::RepeatUp:
      setQuality(scene_.level, scene_.repetitions * 2);
      break;
    case UiKey::RepeatDown:
      setQuality(scene_.level, std::max(1, scene_.repetitions / 2));
      break;
    case UiKey::ResetCamera:
      camera_.reset();
      break;
    case UiKey::SavePoster:
      snapshots_.push_back({framePath(options_.snapshot_pattern, shown_.frame_id), std::nullopt});
      break;
  }
}

void LiveFrames::keys(const std::vector<UiKey>& keys) {
  for (UiKey k : keys) apply(k);
}

bool LiveFrames::handle(const control::Incoming& in) {
  using namespace control;
  const ReplyTo& to = in.reply_to;
  return std::visit(
      [&](const auto& c) -> bool {
        using T = std::decay_t<decltype(c)>;
        std::string error;
        // A camera command takes the camera back from a path being played.
        if constexpr (std::is_same_v<T, CameraAzimuth> || std::is_same_v<T, CameraElevation> ||
                      std::is_same_v<T, CameraZoom> || std::is_same_v<T, CameraOrbit> ||
                      std::is_same_v<T, CameraTilt> || std::is_same_v<T, CameraReset> ||
                      std::is_same_v<T, CameraSet>)
          player_.reset();
        if constexpr (std::is_same_v<T, CameraAzimuth>) {
          camera_.setAzimuth(c.deg);
        } else if constexpr (std::is_same_v<T, CameraElevation>) {
          camera_.setElevation(c.deg);
        } else if constexpr (std::is_same_v<T, CameraZoom>) {
          camera_.setZoom(c.factor);
        } else if constexpr (std::is_same_v<T, CameraOrbit>) {
          camera_.orbit(c.deg);
        } else if constexpr (std::is_same_v<T, CameraTilt>) {
          camera_.tilt(c.deg);
        } else if constexpr (std::is_same_v<T, CameraReset>) {
          camera_.reset();
        } else if constexpr (std::is_same_v<T, CameraSet>) {
          camera_.set(c.camera());
        } else if constexpr (std::is_same_v<T, SetField>) {
          error = setField(c.name);
        } else if constexpr (std::is_same_v<T, SetTransferFunction>) {
          error = setTransferFunction(c.name_or_file);
        } else if constexpr (std::is_same_v<T, SetQuality>) {
          error = setQuality(c.level, c.repetitions);
        } else if constexpr (std::is_same_v<T, control::Snapshot>) {
          if (!writable(c.path)) {
            error = "cannot write " + c.path;
          } else {
            snapshots_.push_back({c.path, to});
            return true;  // answered when written
          }
        } else if constexpr (std::is_same_v<T, Stats>) {
          reply(to, statsLine());
          return true;
        } else if constexpr (std::is_same_v<T, Play>) {
          try {
            CameraPath path = CameraPath::load(c.path);
            checkPathAgainstScene(path, scene_, c.path);
            const double fps = path.options().fps;
            player_.emplace(std::move(path), fps, 1);
          } catch (const InputError& e) {
            error = e.what();
          }
        } else if constexpr (std::is_same_v<T, Stop>) {
          player_.reset();
        } else if constexpr (std::is_same_v<T, Quit>) {
          quit_ = true;
          quit_reply_ = to;
          return true;
        }
        reply(to, error.empty() ? "ok" : "error " + error);
        return true;
      },
      in.command);
}

void LiveFrames::pollInput(double wait_s) {
  if (surface_) {
    std::vector<UiKey> keys;
    PointerInput pointer;
    surface_->poll(keys, pointer);
    for (UiKey k : keys) apply(k);
    if (pointer.rotate_dx || pointer.rotate_dy)
      camera_.rotate(pointer.rotate_dx, pointer.rotate_dy, shown_.camera);
    if (pointer.pan_dx || pointer.pan_dy)
      camera_.pan(pointer.pan_dx, pointer.pan_dy, shown_.camera,
                  double(options_.canvas_width) / double(options_.canvas_height));
    if (pointer.zoom != 1) camera_.zoomBy(pointer.zoom);
  }
  if (!server_) return;
  if (wait_s > 0 && pending_.empty()) server_->wait(wait_s);
  for (control::Incoming& in : server_->take()) pending_.push_back(std::move(in));
  // In order; a snapshot holds the rest back until it is written.
  while (!pending_.empty() && snapshots_.empty() && !quit_) {
    handle(pending_.front());
    pending_.pop_front();
  }
}

void LiveFrames::progress(const std::string& what, uint64_t done, uint64_t total) {
  if (make_surface_) {  // the window opens at the first sign of life, on the master's thread
    surface_ = make_surface_();
    make_surface_ = nullptr;
  }
  if (!surface_) return;
  std::vector<std::string> lines = hud();
  lines.insert(lines.begin(), what + ": " + std::to_string(done) + " of " + std::to_string(total));
  surface_->show(preview_, lines);
}

std::optional<FrameRequest> LiveFrames::next(uint64_t) {
  if (make_surface_) {
    surface_ = make_surface_();
    make_surface_ = nullptr;
  }
  const bool idle = shown_.view == viewVersion() && shown_.level == scene_.level &&
                    shown_.repetitions >= scene_.repetitions && snapshots_.empty() && !player_;
  pollInput(idle ? 0.03 : 0.0);
  if (quit_) {
    // Unanswered commands get an answer before the service ends.
    for (const control::Incoming& in : pending_) reply(in.reply_to, "error the service is quitting");
    pending_.clear();
    for (const Snapshot& s : snapshots_) reply(s.reply_to, "error the service is quitting");
    snapshots_.clear();
    reply(quit_reply_, "ok");
    quit_reply_.reset();
    return std::nullopt;
  }

  if (player_ && !player_->done()) {
    // A camera path: each frame is final (its whole R); the path's scene changes stay afterwards, and
    // when it ends the view rests at its last camera and refines from there.
    FrameRequest p = player_->next();
    camera_.set(*p.camera);
    if (p.field) setField(*p.field);
    if (p.tf) scene_.tf = *p.tf, ++scene_version_;
    if (p.level || p.repetitions)
      setQuality(p.level.value_or(scene_.level), p.repetitions.value_or(scene_.repetitions));
    if (player_->done()) player_.reset();
    p.field = scene_.read.field;
    p.tf = scene_.tf;
    p.level = scene_.level;
    p.repetitions = scene_.repetitions;
    p.preview_scale = options_.preview_scale;
    frame_view_ = viewVersion();
    frame_snapshot_.reset();
    waiting_frame_ = true;
    return p;
  }
  FrameRequest r;
  if (camera_.isFree())
    r.camera = camera_.camera();
  else
    r.framing = camera_.framing();
  r.field = scene_.read.field;
  r.tf = scene_.tf;
  r.preview_scale = options_.preview_scale;
  r.track_noise = scene_.repetitions >= 2;
  frame_view_ = viewVersion();
  frame_snapshot_.reset();
  const bool same_view = shown_.view == frame_view_;
  if (!same_view || shown_.level != scene_.level) {
    // A new view, or resting after moving at a lower L: one repetition, fast.
    r.level = same_view ? scene_.level : moving_level_;
    r.first_repetition = 0;
    r.repetitions = 1;
  } else if (shown_.repetitions < scene_.repetitions) {
    // At rest: add repetitions, about one frame budget's worth, at most doubling what is shown.
    const int remaining = scene_.repetitions - shown_.repetitions;
    int step = seconds_per_rep_ > 0 ? int(options_.frame_budget_s / seconds_per_rep_) : 1;
    step = std::clamp(step, 1, std::min(remaining, shown_.repetitions));
    r.level = scene_.level;
    r.first_repetition = shown_.repetitions;
    r.repetitions = step;
    r.accumulate = true;
  } else if (!snapshots_.empty()) {
    // The view has its R: write the poster of the image on the wall (no repetitions).
    frame_snapshot_ = snapshots_.front();
    snapshots_.pop_front();
    r.level = scene_.level;
    r.first_repetition = shown_.repetitions;
    r.repetitions = 0;
    r.accumulate = true;
    r.poster_path = frame_snapshot_->path;
  } else {
    return std::nullopt;  // nothing to do: wait for input
  }
  waiting_frame_ = true;
  return r;
}

void LiveFrames::finished(const FrameReport& report) {
  waiting_frame_ = false;
  const bool fresh = report.first_repetition == 0;
  shown_.view = frame_view_;
  shown_.level = report.level;
  shown_.repetitions = report.first_repetition + report.repetitions;
  shown_.frame_id = report.frame_id;
  shown_.camera = report.camera;
  shown_.error_estimate = report.error_estimate;
  if (report.repetitions > 0) {
    shown_.seconds = report.seconds;
    shown_.particles = fresh ? report.particles : shown_.particles + report.particles;
  }
  // Keep new views within the frame budget: L^2 sets the cost of a repetition.
  if (fresh && report.level == moving_level_) {
    if (report.seconds > options_.frame_budget_s && moving_level_ > 1)
      moving_level_ = std::max(1, int(moving_level_ * std::sqrt(options_.frame_budget_s / report.seconds)));
    else if (report.seconds < options_.frame_budget_s / 4 && moving_level_ < scene_.level)
      ++moving_level_;
  }
  if (report.level == scene_.level && report.repetitions > 0)
    seconds_per_rep_ = report.seconds / report.repetitions;
  if (frame_snapshot_) {
    reply(frame_snapshot_->reply_to, "ok " + frame_snapshot_->path);
    frame_snapshot_.reset();
  }
  if (surface_) {
    if (report.preview) preview_ = *report.preview;
    surface_->show(preview_, hud());
  }
}

}  // namespace tessera
