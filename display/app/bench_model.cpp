#include "display/app/bench_model.h"

#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"
#include "common/base/progress.h"
#include "common/base/timing.h"
#include "common/comm/local_job.h"
#include "common/scene/scene.h"
#include "compute/work/work_assignment.h"
#include "display/app/bench.h"
#include "display/app/gnuplot.h"
#include "display/app/scene_options.h"
#include "display/wall_job.h"
#include "wallconfig/tile_layout.h"

namespace tessera::cli {

namespace fs = std::filesystem;

namespace {

// ------------------------------------------------------------------------------------------------
// Least squares.

struct Fit {
  std::vector<double> coef;  // one per regressor, then the intercept (if fitted)
  double rms = 0;            // root mean square residual, in the units of y
  double nrms = 0;           // rms / (root mean square of y): the residual relative to the data's size
  double rel_rms = 0;        // root mean square of residual / y (rows with y > 0)
  double max_rel = 0;        // largest |residual| / y
  double r2 = 0;
  size_t rows = 0;
};

// y = sum_k coef_k x_k (+ intercept). Normal equations, Gaussian elimination with partial pivoting;
// a regressor that is all zero gets coefficient 0.
Fit leastSquaresAll(const std::vector<std::vector<double>>& x, const std::vector<double>& y, bool intercept) {
  const size_t n = y.size(), k = (x.empty() ? 0 : x.front().size()) + (intercept ? 1 : 0);
  Fit f;
  f.rows = n;
  f.coef.assign(k, 0.0);
  if (n == 0 || k == 0) return f;
  auto row = [&](size_t i, size_t j) { return j < x[i].size() ? x[i][j] : 1.0; };
  // Scale the columns so the system is well conditioned (counts are 1e6, intercepts 1).
  std::vector<double> scale(k, 0.0);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < k; ++j) scale[j] = std::max(scale[j], std::abs(row(i, j)));
  std::vector<std::vector<double>> a(k, std::vector<double>(k + 1, 0.0));
  for (size_t i = 0; i < n; ++i)
    for (size_t p = 0; p < k; ++p) {
      if (scale[p] == 0) continue;
      const double xp = row(i, p) / scale[p];
      for (size_t q = 0; q < k; ++q)
        if (scale[q] > 0) a[p][q] += xp * row(i, q) / scale[q];
      a[p][k] += xp * y[i];
    }
  for (size_t p = 0; p < k; ++p)
    if (scale[p] == 0) a[p][p] = 1, a[p][k] = 0;
  for (size_t c = 0; c < k; ++c) {
    size_t piv = c;
    for (size_t r = c + 1; r < k; ++r)
      if (std::abs(a[r][c]) > std::abs(a[piv][c])) piv = r;
    std::swap(a[c], a[piv]);
    if (std::abs(a[c][c]) < 1e-300) continue;
    for (size_t r = 0; r < k; ++r) {
      if (r == c) continue;
      const double m = a[r][c] / a[c][c];
      for (size_t q = c; q <= k; ++q) a[r][q] -= m * a[c][q];
    }
  }
  for (size_t p = 0; p < k; ++p)
    f.coef[p] = (std::abs(a[p][p]) < 1e-300 || scale[p] == 0) ? 0 : a[p][k] / a[p][p] / scale[p];
  double ss = 0, rel = 0, mean = 0, tot = 0, yy = 0;
  size_t nrel = 0;
  for (const double v : y) mean += v / double(n);
  for (size_t i = 0; i < n; ++i) {
    double pred = 0;
    for (size_t j = 0; j < k; ++j) pred += f.coef[j] * row(i, j);
    const double r = y[i] - pred;
    ss += r * r, tot += (y[i] - mean) * (y[i] - mean), yy += y[i] * y[i];
    if (y[i] > 0) rel += (r / y[i]) * (r / y[i]), ++nrel, f.max_rel = std::max(f.max_rel, std::abs(r / y[i]));
  }
  f.rms = std::sqrt(ss / double(n));
  f.nrms = yy > 0 ? std::sqrt(ss / yy) : 0;
  f.rel_rms = nrel ? std::sqrt(rel / double(nrel)) : 0;
  f.r2 = tot > 0 ? 1 - ss / tot : 1;
  return f;
}

// The same with every coefficient >= 0 (a cost per unit or per rank cannot be negative; noise in a small
// stage can make the unconstrained fit say so): a regressor whose coefficient comes out negative is
// dropped (its coefficient 0) and the rest refitted, until none is (Lawson-Hanson's active set, simply).
Fit leastSquares(const std::vector<std::vector<double>>& x, const std::vector<double>& y, bool intercept,
                 bool nonnegative = true) {
  Fit f = leastSquaresAll(x, y, intercept);
  if (!nonnegative || x.empty()) return f;
  const size_t k = f.coef.size(), cols = x.front().size();
  std::vector<bool> dropped(k, false);
  for (size_t round = 0; round < k; ++round) {
    size_t worst = k;
    for (size_t j = 0; j < k; ++j)
      if (!dropped[j] && f.coef[j] < 0 && (worst == k || f.coef[j] < f.coef[worst])) worst = j;
    if (worst == k) break;
    dropped[worst] = true;
    // Refit with the dropped columns zeroed (a zero column gets coefficient 0).
    std::vector<std::vector<double>> xz = x;
    bool with_intercept = intercept && !(worst == cols || (cols < k && dropped[cols]));
    for (auto& row : xz)
      for (size_t j = 0; j < cols; ++j)
        if (dropped[j]) row[j] = 0;
    f = leastSquaresAll(xz, y, with_intercept);
    if (!with_intercept && intercept) f.coef.push_back(0);
  }
  return f;
}

// ------------------------------------------------------------------------------------------------
// Walls at a reduced scale: every pixel size divided by `scale` (counts scale with the canvas area,
// since the particles per sub-pixel, eq. 6, do not depend on the resolution).

struct ModelWall {
  std::string name, path;
  int scale = 1;
  wall::WallConfig full, scaled;
};

int scaled(double v, int s) {
  return int(std::lround(v / s));
}

ModelWall loadModelWall(const std::string& path, int scale_option, const std::string& out_dir) {
  ModelWall w;
  w.path = path;
  w.full = wall::loadWallConfig(path);
  w.name = w.full.name.empty() ? fs::path(path).stem().string() : w.full.name;
  int s = scale_option;
  if (s == 0) {
    s = 1;
    while (double(w.full.canvas_width) / s * double(w.full.canvas_height) / s > double(1 << 20)) s *= 2;
  }
  w.scale = s;
  nlohmann::json j = parseJsonText(readTextFile(path, "wall configuration"), path);
  if (j.contains("grid")) {
    auto& g = j["grid"];
    for (const char* key : {"tile_width", "tile_height"})
      if (g.contains(key) && g[key].is_number()) g[key] = std::max(1, scaled(g[key].get<double>(), s));
    for (const char* key : {"bezel_x", "bezel_y"})
      if (g.contains(key) && g[key].is_number()) g[key] = scaled(g[key].get<double>(), s);
  }
  if (j.contains("tiles") && j["tiles"].is_array())
    for (auto& t : j["tiles"]) {
      for (const char* key : {"x", "y"})
        if (t.contains(key)) t[key] = scaled(t[key].get<double>(), s);
      for (const char* key : {"width", "height"})
        if (t.contains(key)) t[key] = std::max(1, scaled(t[key].get<double>(), s));
      t.erase("window");
    }
  j["windows"] = nlohmann::json{{"mode", "none"}};
  j.erase("physical");
  j["name"] = w.name + "-scale" + std::to_string(s);
  fs::create_directories(out_dir + "/walls");
  const std::string scaled_path = out_dir + "/walls/" + w.name + "-scale" + std::to_string(s) + ".json";
  std::ofstream(scaled_path) << j.dump(2) << "\n";
  w.scaled = wall::loadWallConfig(scaled_path);
  return w;
}

// ------------------------------------------------------------------------------------------------
// Measurement: one in-process job per (wall, compute ranks), one frame per (L, run) after a warm-up
// frame. Every rank's thread CPU time is read at the start and end of each frame (the master calls
// the frame source between frames, when every rank waits), so the work of a rank is measured without
// the time it waited for a core: the machine has 2 cores and the job has 1 + D + n threads.

double threadSeconds(clockid_t clock) {
  timespec ts{};
  if (clock_gettime(clock, &ts) != 0) return NAN;
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct RankRecord {
  int rank = 0;
  RankRole role = RankRole::Compute;
  double cpu_s = 0;
  StageSeconds stage;      // wall-clock stage seconds as the rank reported them
  StageSeconds stage_cpu;  // the same scaled by cpu / (sum of stages) when that is below 1
  uint64_t cells = 0, particles = 0, active = 0, bytes_sent = 0, bytes_received = 0, pixels = 0;
};

struct FrameRecord {
  std::string wall;
  int scale = 1, computes = 0, displays = 0, level = 1, run = 0;
  double frame_s = 0;      // the master's clock, spec to the last statistics
  double cpu_total_s = 0;  // all ranks
  std::vector<RankRecord> ranks;
};

class ModelFrames final : public FrameSource {
 public:
  ModelFrames(std::vector<int> levels, int runs, std::vector<clockid_t>* clocks,
              std::vector<std::atomic<bool>>* ready)
      : clocks_(clocks), ready_(ready) {
    items_.push_back({levels.front(), -1});
    for (const int l : levels)
      for (int r = 0; r < runs; ++r) items_.push_back({l, r});
  }
  bool done() const override { return next_ >= items_.size(); }
  std::optional<uint64_t> frameCount() const override { return items_.size(); }
  std::optional<FrameRequest> next(uint64_t id) override {
    if (id >= items_.size()) return std::nullopt;
    next_ = id + 1;
    start_ = readAll();
    FrameRequest r;
    r.level = items_[id].first;
    r.repetitions = 1;
    r.track_noise = false;
    return r;
  }
  void finished(const FrameReport& report) override {
    const std::vector<double> end = readAll();
    std::vector<double> cpu(end.size());
    for (size_t i = 0; i < end.size(); ++i) cpu[i] = end[i] - start_[i];
    results.push_back({items_[report.frame_id].first, items_[report.frame_id].second, report, cpu});
  }
  struct Result {
    int level, run;
    FrameReport report;
    std::vector<double> cpu;
  };
  std::vector<Result> results;

 private:
  std::vector<double> readAll() const {
    std::vector<double> v(clocks_->size(), NAN);
    for (size_t i = 0; i < v.size(); ++i)
      if ((*ready_)[i].load()) v[i] = threadSeconds((*clocks_)[i]);
    return v;
  }
  std::vector<std::pair<int, int>> items_;  // (level, run); run -1 is the warm-up
  uint64_t next_ = 0;
  std::vector<double> start_;
  std::vector<clockid_t>* clocks_;
  std::vector<std::atomic<bool>>* ready_;
};

double stageSum(const StageSeconds& s) {
  return s.generate + s.project + s.encode + s.send + s.composite + s.resolve + s.present;
}

StageSeconds scaledStages(const StageSeconds& s, double f) {
  StageSeconds o = s;
  o.generate *= f, o.project *= f, o.encode *= f, o.send *= f, o.composite *= f, o.resolve *= f,
      o.present *= f;
  return o;
}

std::vector<FrameRecord> measureWall(const ModelWall& w, int computes, const std::vector<int>& levels,
                                     int runs, const SceneRequest& request,
                                     const std::vector<Partition>& parts) {
  WallJobSpec spec;
  spec.wall = w.scaled;
  for (const Partition& p : parts) spec.partition_cells.push_back(p.cellCount());
  spec.load_partition = [&parts](uint32_t i, uint64_t first, uint64_t count, const std::string&) {
    return extractCells(parts[i], first, count);
  };
  spec.scene = request;
  spec.threads = 1;
  spec.timeout_s = 3600;
  spec.progress_bar = false;
  const int displays = spec.wall.displayCount(), world = 1 + displays + computes;
  std::vector<clockid_t> clocks(static_cast<size_t>(world));
  std::vector<std::atomic<bool>> ready(static_cast<size_t>(world));
  auto frames = std::make_shared<ModelFrames>(levels, runs, &clocks, &ready);
  spec.frames = frames;
  runLocalJob(world, [&](Communicator& comm, int r) {
    clockid_t c;
    if (pthread_getcpuclockid(pthread_self(), &c) == 0) clocks[size_t(r)] = c, ready[size_t(r)] = true;
    runWallRank(comm, spec);
  });

  const auto work = workTable(spec, computes);  // what the job dealt out (spread by default)
  const wall::TileLayout layout(spec.wall);
  std::vector<FrameRecord> out;
  for (const ModelFrames::Result& res : frames->results) {
    if (res.run < 0) continue;  // the warm-up
    FrameRecord f;
    f.wall = w.name, f.scale = w.scale, f.computes = computes, f.displays = displays, f.level = res.level;
    f.run = res.run;
    f.frame_s = res.report.seconds;
    for (const FrameStats& st : res.report.stats) {
      RankRecord r;
      r.rank = st.rank, r.role = st.role;
      r.cpu_s = res.cpu[size_t(st.rank)];
      f.cpu_total_s += r.cpu_s;
      r.stage = st.seconds;
      r.stage.load = 0;
      const double sum = stageSum(r.stage);
      r.stage_cpu = scaledStages(r.stage, sum > 0 ? std::min(1.0, r.cpu_s / sum) : 1.0);
      r.particles = st.particles, r.active = st.active_subpixels;
      r.bytes_sent = st.bytes_sent, r.bytes_received = st.bytes_received;
      if (st.role == RankRole::Compute) {
        for (const WorkUnit& u : work[size_t(st.rank - 1 - displays)]) r.cells += u.cell_count;
      } else if (st.role == RankRole::Display) {
        for (const wall::TileId t : spec.wall.displays.tilesOf(wall::DisplayIndex{st.rank - 1})) {
          const wall::PixelRect& rect = layout.tileRect(t);
          r.pixels += uint64_t(rect.width) * uint64_t(rect.height);
        }
      }
      f.ranks.push_back(r);
    }
    out.push_back(f);
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// The model.

// Per-unit costs, each a least-squares fit of one stage's CPU seconds summed over the ranks of its role
// in a frame (so the fits do not depend on how cells that are culled or transparent fall to ranks)
// against the frame's counts, with a constant per rank (the stage's fixed cost, eq. 24's T_check):
//   generate  = t_cell C + t_gen P + k n         project = t_proj P + k n
//   encode    = t_enc A + T_check n              send    = t_trans B + k n
//   composite = t_update U + k D                 resolve = t_res X + t_add U + k D
// C cells, P particles, A encoded (active) sub-pixels, B bytes sent, U received sub-pixels, X tile
// pixels, n compute ranks, D display ranks.
struct UnitCosts {
  Fit gen, proj, enc, send, comp, res;
  double t_cell() const { return gen.coef[0]; }
  double t_gen() const { return gen.coef[1]; }
  double t_proj() const { return proj.coef[0]; }
  double t_enc() const { return enc.coef[0]; }
  double t_trans() const { return send.coef[0]; }
  double t_update() const { return comp.coef[0]; }
  double t_res() const { return res.coef[0]; }
  double t_add() const { return res.coef[1]; }
  double computeFixed() const { return gen.coef[2] + proj.coef[1] + enc.coef[1] + send.coef[1]; }
  double displayFixed() const { return comp.coef[1] + res.coef[2]; }
  double computeWork(const RankRecord& r) const {
    return t_cell() * double(r.cells) + (t_gen() + t_proj()) * double(r.particles) +
           t_enc() * double(r.active) + t_trans() * double(r.bytes_sent) + computeFixed();
  }
  double displayWork(const RankRecord& r) const {
    return (t_update() + t_add()) * double(r.active) + t_res() * double(r.pixels) + displayFixed();
  }
};

struct FrameTotals {
  double cells = 0, particles = 0, active = 0, bytes = 0, received = 0, pixels = 0;
  StageSeconds cpu;  // summed over the ranks
  double compute_cpu = 0, display_cpu = 0, master_cpu = 0;
  double computes = 0, displays = 0;
};
FrameTotals totals(const FrameRecord& f) {
  FrameTotals t;
  t.computes = f.computes, t.displays = f.displays;
  for (const RankRecord& r : f.ranks) {
    if (r.role == RankRole::Compute) {
      t.cells += double(r.cells), t.particles += double(r.particles), t.active += double(r.active);
      t.bytes += double(r.bytes_sent), t.compute_cpu += r.cpu_s;
    } else if (r.role == RankRole::Display) {
      t.received += double(r.active), t.pixels += double(r.pixels), t.display_cpu += r.cpu_s;
    } else {
      t.master_cpu += r.cpu_s;
    }
    t.cpu.generate += r.stage_cpu.generate, t.cpu.project += r.stage_cpu.project;
    t.cpu.encode += r.stage_cpu.encode, t.cpu.send += r.stage_cpu.send;
    t.cpu.composite += r.stage_cpu.composite, t.cpu.resolve += r.stage_cpu.resolve;
  }
  return t;
}

// One row of the fits per measured configuration (wall, n, L): its counts, which are the same in every
// run, and each stage's median CPU seconds over the runs. The machine's noise only adds time, and a
// stage whose per-unit work is small next to its fixed cost (encoding a small scene) is otherwise
// pulled to a zero or negative slope by one slow frame.
std::vector<FrameTotals> medianTotals(const std::vector<FrameRecord>& frames) {
  std::map<std::tuple<std::string, int, int>, std::vector<FrameTotals>> by_config;
  for (const FrameRecord& f : frames)
    by_config[std::make_tuple(f.wall, f.computes, f.level)].push_back(totals(f));
  std::vector<FrameTotals> out;
  for (const auto& config : by_config) {
    // Not a structured binding: clang 14 cannot capture one in the lambda below.
    const std::vector<FrameTotals>& runs = config.second;
    FrameTotals t = runs.front();
    auto med = [&](double StageSeconds::*stage) {
      std::vector<double> v;
      for (const FrameTotals& r : runs) v.push_back(r.cpu.*stage);
      return median(v);
    };
    for (double StageSeconds::*s : {&StageSeconds::generate, &StageSeconds::project, &StageSeconds::encode,
                                    &StageSeconds::send, &StageSeconds::composite, &StageSeconds::resolve})
      t.cpu.*s = med(s);
    out.push_back(t);
  }
  return out;
}

UnitCosts fitUnitCosts(const std::vector<FrameRecord>& frames) {
  std::vector<std::vector<double>> xg, xp, xe, xs, xc, xr;
  std::vector<double> yg, yp, ye, ys, yc, yr;
  for (const FrameTotals& t : medianTotals(frames)) {
    const double n = t.computes, d = t.displays;
    xg.push_back({t.cells, t.particles, n}), yg.push_back(t.cpu.generate);
    xp.push_back({t.particles, n}), yp.push_back(t.cpu.project);
    xe.push_back({t.active, n}), ye.push_back(t.cpu.encode);
    xs.push_back({t.bytes, n}), ys.push_back(t.cpu.send);
    xc.push_back({t.received, d}), yc.push_back(t.cpu.composite);
    xr.push_back({t.pixels, t.received, d}), yr.push_back(t.cpu.resolve);
  }
  UnitCosts u;
  u.gen = leastSquares(xg, yg, false);
  u.proj = leastSquares(xp, yp, false);
  u.enc = leastSquares(xe, ye, false);
  u.send = leastSquares(xs, ys, false);
  u.comp = leastSquares(xc, yc, false);
  u.res = leastSquares(xr, yr, false);
  return u;
}

// A prediction against measurements: rms, rms relative to the data, rms of the relative residuals.
Fit compare(const std::vector<double>& predicted, const std::vector<double>& measured) {
  Fit f;
  double ss = 0, yy = 0, rel = 0;
  size_t nrel = 0;
  for (size_t i = 0; i < measured.size(); ++i) {
    const double r = measured[i] - predicted[i];
    ss += r * r, yy += measured[i] * measured[i];
    if (measured[i] > 0) {
      rel += (r / measured[i]) * (r / measured[i]), ++nrel;
      f.max_rel = std::max(f.max_rel, std::abs(r / measured[i]));
    }
  }
  f.rows = measured.size();
  f.rms = std::sqrt(ss / double(std::max<size_t>(1, f.rows)));
  f.nrms = yy > 0 ? std::sqrt(ss / yy) : 0;
  f.rel_rms = nrel ? std::sqrt(rel / double(nrel)) : 0;
  return f;
}

// The frame on dedicated cores (one per rank): the slowest compute rank, then the busiest display rank
// (at R = 1 a compute rank sends its tiles when its repetition is done, so the display work follows),
// plus the master's T_0. On 2 cores the ranks take turns: the frame takes at least the total / 2.
struct FramePrediction {
  double critical = 0, total = 0;
};
FramePrediction predictFrame(const UnitCosts& u, const FrameRecord& f, double t0) {
  FramePrediction p;
  double c = 0, d = 0;
  for (const RankRecord& r : f.ranks) {
    if (r.role == RankRole::Compute) c = std::max(c, u.computeWork(r)), p.total += u.computeWork(r);
    if (r.role == RankRole::Display) d = std::max(d, u.displayWork(r)), p.total += u.displayWork(r);
  }
  p.critical = c + d + t0;
  p.total += t0;
  return p;
}

// Counts of a wall as functions of n, at full scale (the measured counts times scale^2).
struct WallCounts {
  std::string name;
  int displays = 0, scale = 1, level = 1;
  double particles = 0;   // P, the same for every n (checked)
  double u0 = 0, u1 = 0;  // received sub-pixels u(n) = u0 + u1 n (eq. 30's form)
  Fit u_fit;
  double beta_particles = 1;      // busiest compute rank's particles / (P / n), at the largest n
  double beta_display = 1;        // busiest display rank's received sub-pixels / (u / D), mean over n
  double bytes_per_subpixel = 0;  // at the largest n
  double pixels_max = 0;          // tile pixels of the display rank with the most (full scale)
  double pixels_total = 0;        // of all tiles
  std::vector<std::pair<int, double>> u_measured;  // (n, u) at full scale
};

WallCounts wallCounts(const ModelWall& w, const std::vector<FrameRecord>& frames, int level) {
  WallCounts c;
  c.name = w.name, c.displays = w.scaled.displayCount(), c.scale = w.scale, c.level = level;
  const double s2 = double(w.scale) * double(w.scale);
  std::map<int, const FrameRecord*> by_n;
  for (const FrameRecord& f : frames)
    if (f.wall == w.name && f.level == level && f.run == 0) by_n[f.computes] = &f;
  TESSERA_CHECK(!by_n.empty());
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  double p_ref = -1, beta_d = 0;
  for (const auto& [n, f] : by_n) {
    double u = 0, p = 0, pmax = 0, umax = 0, bytes = 0, active = 0, pxmax = 0, pxtotal = 0;
    for (const RankRecord& r : f->ranks) {
      if (r.role == RankRole::Compute) {
        p += double(r.particles), pmax = std::max(pmax, double(r.particles));
        bytes += double(r.bytes_sent), active += double(r.active);
      } else if (r.role == RankRole::Display) {
        u += double(r.active), umax = std::max(umax, double(r.active));
        pxmax = std::max(pxmax, double(r.pixels)), pxtotal += double(r.pixels);
      }
    }
    if (p_ref < 0) p_ref = p;
    // The particles are the same for any rank count (the images are bit-identical).
    if (p != p_ref)
      throw RuntimeError("wall " + w.name + ": " + std::to_string(n) + " compute ranks generated " +
                         std::to_string(uint64_t(p)) + " particles, " + std::to_string(by_n.begin()->first) +
                         " ranks " + std::to_string(uint64_t(p_ref)) +
                         ": the particles depend on the rank count");
    if (active != u)
      throw RuntimeError("wall " + w.name + ", " + std::to_string(n) +
                         " compute ranks: " + std::to_string(uint64_t(active)) + " sub-pixels sent but " +
                         std::to_string(uint64_t(u)) + " received");
    if (u > p) throw RuntimeError("wall " + w.name + ": more sub-pixels received than particles generated");
    c.u_measured.push_back({n, u * s2});
    x.push_back({double(n)}), y.push_back(u * s2);
    c.particles = p * s2;
    c.beta_particles = pmax / (p / n);
    beta_d += umax / (u / c.displays) / double(by_n.size());
    c.bytes_per_subpixel = bytes / std::max(1.0, active);
    c.pixels_max = pxmax * s2, c.pixels_total = pxtotal * s2;
  }
  c.beta_display = beta_d;
  c.u_fit = leastSquares(x, y, true, false);
  c.u1 = c.u_fit.coef[0], c.u0 = c.u_fit.coef[1];
  return c;
}

// T(n, D) on dedicated cores for a wall (full scale, compute ranks balanced as the paper assumes):
//   compute: [T_A(1)] / n + t_cell C / n + (t_gen + t_proj) P / n + (t_enc + t_trans b) u(n) / n + fixed
//   display (busiest rank): (t_update + t_add) beta_D u(n) / D + t_res X_D + fixed
//   + T_0 (the master)
// with u(n) = min(u0 + u1 n, P) the received sub-pixels: every encoded sub-pixel is received once and no
// rank sends more sub-pixels than it has particles, so u cannot pass P (the paper's D(n) = D0 + d1 n has
// no such bound). While u grows, T = K / n + M n + C0; once u = P, T = K' / n + C0'.
struct ModelCurve {
  double compute_per_n = 0;  // [T_A(1)] + t_cell C + t_part P
  double t_sub = 0, t_disp = 0;
  double u0 = 0, u1 = 0, P = 0;
  double beta_display = 1;
  int displays = 1;
  double fixed = 0;
  double u(double n) const { return std::min(u0 + u1 * n, P); }
  double operator()(double n) const {
    return compute_per_n / n + t_sub * u(n) / n + t_disp * beta_display * u(n) / displays + fixed;
  }
  double K() const { return compute_per_n + t_sub * u0; }
  double M() const { return t_disp * beta_display * u1 / displays; }
  double C0() const { return t_sub * u1 + t_disp * beta_display * u0 / displays + fixed; }
  double nSaturated() const { return u1 > 0 ? std::max(1.0, (P - u0) / u1) : INFINITY; }
  // The first n beyond which adding ranks slows the frame (dT/dn = 0 while u grows); infinity when T
  // only falls (u reaches P first, or does not grow).
  double crossover() const {
    if (M() <= 0) return INFINITY;
    const double n = std::sqrt(K() / M());
    return n < nSaturated() ? n : INFINITY;
  }
  // The smallest n whose frame is within `frac` of the fastest any n gives (n up to 10^7): where adding
  // ranks stops paying, whether or not T rises again later.
  double nearBest(double frac) const {
    double best = INFINITY;
    for (double n = 1; n <= 1e7; n *= 1.01) best = std::min(best, (*this)(n));
    for (double n = 1; n <= 1e7; n *= 1.01)
      if ((*this)(n) <= (1 + frac) * best) return n;
    return INFINITY;
  }
  // T for n -> infinity: the busiest display rank merging its share of every particle.
  double asymptote() const { return t_disp * beta_display * P / displays + fixed; }
};

ModelCurve modelCurve(const UnitCosts& u, const WallCounts& c, double cells, double t0, bool one_display,
                      double load_1) {
  ModelCurve m;
  m.compute_per_n = load_1 + u.t_cell() * cells + (u.t_gen() + u.t_proj()) * c.particles;
  m.t_sub = u.t_enc() + u.t_trans() * c.bytes_per_subpixel;
  m.t_disp = u.t_update() + u.t_add();
  m.u0 = std::max(0.0, c.u0), m.u1 = std::max(0.0, c.u1), m.P = c.particles;
  m.displays = one_display ? 1 : c.displays;
  m.beta_display = one_display ? 1.0 : c.beta_display;
  m.fixed =
      u.t_res() * (one_display ? c.pixels_total : c.pixels_max) + u.computeFixed() + u.displayFixed() + t0;
  return m;
}

std::string g3(double v) {
  if (std::isinf(v)) return "inf";
  char b[64];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

const char* kPalette[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e",
                          "#e6ab02", "#a6761d", "#1f78b4", "#666666"};

}  // namespace

int runBenchModel(const Args& args) {
  const std::vector<std::string> walls = args.getAll("wall");
  const std::vector<int> ranks =
      parseIntList("ranks", args.has("ranks") ? args.get("ranks") : "1,2,4,8,16,32", 1, 4096);
  const std::vector<int> levels =
      parseIntList("levels", args.has("levels") ? args.get("levels") : "1,2,4", 1, kMaxLevel);
  if (walls.empty())
    throw InputError("--model needs at least one '--wall' (e.g. --wall wallconfig/examples/wall-2x2.json)");
  if (args.has("repeats"))
    throw InputError(
        "option '--repeats' is not used with '--model': it measures R = 1 (every count and stage "
        "time scales with R)");
  for (const char* o : {"size", "timeout", "supersample", "step"})
    if (args.has(o)) throw InputError(std::string("option '--") + o + "' is not used with '--model'");
  const long long runs = args.getInt("runs");
  if (runs < 1 || runs > 100)
    throw InputError("option '--runs' expects an integer in [1, 100], found '" + args.get("runs") + "'");
  const long long scale = args.getInt("scale");
  if (scale < 0 || scale > 1024)
    throw InputError("option '--scale' expects an integer in [0, 1024] (0: automatic), found '" +
                     args.get("scale") + "'");
  const std::string out = args.get("out");
  if (out.empty()) throw InputError("option '--out DIR' is required");
  const bool quiet = args.has("quiet"), plot = !args.has("no-plot");
  if (plot && !gnuplotAvailable())
    throw InputError("gnuplot is not installed (Debian: apt-get install gnuplot-nox); or pass --no-plot");
  fs::create_directories(out);

  const SceneRequest request = validateScene(sceneOptions(args));
  std::vector<ModelWall> model_walls;
  for (const std::string& w : walls) {
    model_walls.push_back(loadModelWall(w, int(scale), out));
    // The name keys the fit's rows, the report and the scaled configuration's file.
    for (size_t i = 0; i + 1 < model_walls.size(); ++i)
      if (model_walls[i].name == model_walls.back().name)
        throw InputError("option '--wall': " + model_walls[i].path + " and " + w + " are both named '" +
                         model_walls.back().name + "' (give each wall its own \"name\")");
  }

  // T_A(1): reading the whole dataset in one process.
  const auto t_load = Clock::now();
  const std::vector<Partition> parts = loadPartitions(request);
  const double load_1 = secondsSince(t_load);
  double cells = 0;
  for (const Partition& p : parts) cells += double(p.cellCount());

  std::vector<FrameRecord> frames;
  {
    ProgressBar bar(!quiet);
    size_t job = 0;
    const size_t jobs = model_walls.size() * ranks.size();
    for (const ModelWall& w : model_walls)
      for (const int n : ranks) {
        bar.update("model " + w.name + " n=" + std::to_string(n), job++, jobs);
        auto f = measureWall(w, n, levels, int(runs), request, parts);
        frames.insert(frames.end(), f.begin(), f.end());
      }
    bar.update("model", jobs, jobs);
  }

  {
    std::ofstream csv(out + "/model_runs.csv");
    csv << "wall,scale,compute_ranks,display_ranks,level,run,frame_s,cpu_total_s,rank,role,cpu_s,generate_s,"
           "project_s,encode_s,send_s,composite_s,resolve_s,generate_cpu_s,project_cpu_s,encode_cpu_s,send_"
           "cpu_s,"
           "composite_cpu_s,resolve_cpu_s,cells,particles,active_subpixels,bytes_sent,bytes_received,"
           "pixels\n";
    for (const FrameRecord& f : frames)
      for (const RankRecord& r : f.ranks)
        csv << f.wall << "," << f.scale << "," << f.computes << "," << f.displays << "," << f.level << ","
            << f.run << "," << f.frame_s << "," << f.cpu_total_s << "," << r.rank << ","
            << (r.role == RankRole::Compute   ? "compute"
                : r.role == RankRole::Display ? "display"
                                              : "master")
            << "," << r.cpu_s << "," << r.stage.generate << "," << r.stage.project << "," << r.stage.encode
            << "," << r.stage.send << "," << r.stage.composite << "," << r.stage.resolve << ","
            << r.stage_cpu.generate << "," << r.stage_cpu.project << "," << r.stage_cpu.encode << ","
            << r.stage_cpu.send << "," << r.stage_cpu.composite << "," << r.stage_cpu.resolve << ","
            << r.cells << "," << r.particles << "," << r.active << "," << r.bytes_sent << ","
            << r.bytes_received << "," << r.pixels << "\n";
  }

  const UnitCosts u = fitUnitCosts(frames);
  std::vector<double> master;
  for (const FrameRecord& f : frames) master.push_back(totals(f).master_cpu);
  const double t0 = median(master);  // the master's CPU per frame

  // Residuals of the whole model: predicted work of every rank and of every frame against the measured
  // CPU time (which waiting for a core does not inflate), and the frame time on these 2 cores against
  // the master's clock (which it does: other users' load is in it).
  std::vector<double> pw, mw, pf, mf, pt, mt, share;
  for (const FrameRecord& f : frames) {
    for (const RankRecord& r : f.ranks)
      if (r.role != RankRole::Master)
        pw.push_back(r.role == RankRole::Compute ? u.computeWork(r) : u.displayWork(r)),
            mw.push_back(r.cpu_s);
    const FramePrediction p = predictFrame(u, f, t0);
    pt.push_back(p.total), mt.push_back(f.cpu_total_s);
    pf.push_back(std::max(p.critical, p.total / 2)), mf.push_back(f.frame_s);
    share.push_back(f.cpu_total_s / f.frame_s);
  }
  const Fit rank_res = compare(pw, mw), work_res = compare(pt, mt), frame_res = compare(pf, mf);

  std::ostringstream rep;
  char b[1024];
  auto line = [&](const std::string& s) { rep << s << "\n"; };
  line("# tessera bench --model");
  std::snprintf(b, sizeof b,
                "dataset: %zu partitions, %.0f cells; T_A(1) = %.3f s (this process read it all)",
                parts.size(), cells, load_1);
  line(b);
  for (const ModelWall& w : model_walls) {
    std::snprintf(b, sizeof b,
                  "wall %s: %dx%d canvas, %d tiles, D = %d display ranks; measured at 1/%d scale (%dx%d)",
                  w.name.c_str(), w.full.canvas_width, w.full.canvas_height, w.full.tileCount(),
                  w.full.displayCount(), w.scale, w.scaled.canvas_width, w.scaled.canvas_height);
    line(b);
  }
  std::string rs, ls;
  for (const int n : ranks) {
    if (!rs.empty()) rs += ",";
    rs += std::to_string(n);
  }
  for (const int l : levels) {
    if (!ls.empty()) ls += ",";
    ls += std::to_string(l);
  }
  std::snprintf(b, sizeof b,
                "measured: n = %s compute ranks (1 thread each), L = %s, R = 1, %lld run(s): %zu frames",
                rs.c_str(), ls.c_str(), runs, frames.size());
  line(b);
  line("");
  line(
      "## Per-unit costs (least squares of each stage's median CPU seconds per frame over the runs against "
      "its counts)");
  auto fitLine = [&](const char* what, const Fit& f, const std::string& coefs) {
    std::snprintf(
        b, sizeof b,
        "%-10s %s   [%zu configurations, rms residual %.3g s = %.1f %% of the stage's rms, R^2 %.4f]", what,
        coefs.c_str(), f.rows, f.rms, 100 * f.nrms, f.r2);
    line(b);
  };
  fitLine("generate", u.gen,
          "t_cell = " + g3(u.t_cell()) + " s/cell, t_gen = " + g3(u.t_gen()) + " s/particle, per rank " +
              g3(u.gen.coef[2]) + " s");
  fitLine("project", u.proj,
          "t_proj = " + g3(u.t_proj()) + " s/particle, per rank " + g3(u.proj.coef[1]) + " s");
  fitLine("encode", u.enc,
          "t_enc = " + g3(u.t_enc()) + " s/active sub-pixel, T_check = " + g3(u.enc.coef[1]) + " s per rank");
  fitLine(
      "send", u.send,
      "t_trans = " + g3(u.t_trans()) + " s/byte (in-process group), per rank " + g3(u.send.coef[1]) + " s");
  fitLine("composite", u.comp,
          "t_update = " + g3(u.t_update()) + " s/received sub-pixel, per display rank " + g3(u.comp.coef[1]) +
              " s");
  fitLine("resolve", u.res,
          "t_res = " + g3(u.t_res()) + " s/tile pixel, t_add = " + g3(u.t_add()) +
              " s/received sub-pixel, per display rank " + g3(u.res.coef[2]) + " s");
  std::snprintf(b, sizeof b, "master     T_0 = %.3g s per frame (its median CPU time)", t0);
  line(b);
  line("");
  line("## Residuals of the whole model");
  std::snprintf(
      b, sizeof b,
      "work of each rank, predicted from its counts, against its CPU time: %zu ranks, rms %.3g s = %.1f %% "
      "of the rms",
      rank_res.rows, rank_res.rms, 100 * rank_res.nrms);
  line(b);
  std::snprintf(
      b, sizeof b,
      "work of each frame (all ranks) against the job's CPU time: %zu frames, rms %.3g s = %.1f %% of the "
      "rms; per frame: rms relative %.1f %%, largest %.1f %%",
      work_res.rows, work_res.rms, 100 * work_res.nrms, 100 * work_res.rel_rms, 100 * work_res.max_rel);
  line(b);
  std::snprintf(
      b, sizeof b,
      "frame time predicted for 2 free cores, max(critical path, total / 2), against the master's clock: "
      "rms relative %.1f %%, largest %.1f %%; the job got %.2f cores (median CPU / frame time: the "
      "machine is shared)",
      100 * frame_res.rel_rms, 100 * frame_res.max_rel, median(share));
  line(b);
  line("");

  const int level = levels.back();
  line("## The model at full scale (L = " + std::to_string(level) +
       ", R = 1, balanced compute ranks) and its optimal compute-rank count n*");
  line("paper (one viewer PC, Gigabit Ethernet): T(n) = 458.24/n + 7.35e-3 n + C, n* = 249");
  std::vector<std::pair<std::string, ModelCurve>> curves;
  std::ofstream params(out + "/model_params.csv");
  params << "name,value\n";
  auto param = [&](const std::string& name, double v) { params << name << "," << v << "\n"; };
  param("T_A1_s", load_1), param("cells", cells), param("t_cell_s", u.t_cell()), param("t_gen_s", u.t_gen());
  param("t_proj_s", u.t_proj()), param("t_enc_s", u.t_enc()), param("t_trans_s", u.t_trans());
  param("t_update_s", u.t_update()), param("t_res_s", u.t_res()), param("t_add_s", u.t_add()),
      param("T_0_s", t0);
  param("rank_work_nrms", rank_res.nrms), param("frame_work_rel_rms", work_res.rel_rms);
  param("frame_work_nrms", work_res.nrms);
  param("frame_time_rel_rms", frame_res.rel_rms), param("cores_available", median(share));
  for (const ModelWall& w : model_walls) {
    const WallCounts c = wallCounts(w, frames, level);
    {
      const ModelCurve tiled = modelCurve(u, c, cells, t0, false, 0),
                       single = modelCurve(u, c, cells, t0, true, 0);
      param(c.name + ".P", c.particles), param(c.name + ".u0", c.u0), param(c.name + ".u1", c.u1);
      param(c.name + ".n_star", tiled.crossover()), param(c.name + ".T_inf_s", tiled.asymptote());
      param(c.name + ".n_within_10pct", tiled.nearBest(0.1));
      param(c.name + ".n_within_10pct_one_display", single.nearBest(0.1));
      param(c.name + ".n_star_one_display", single.crossover());
      param(c.name + ".T_inf_one_display_s", single.asymptote());
      const ModelCurve big = modelCurve(u, c, 71e6, t0, false, 0);
      param(c.name + ".n_star_71M_cells", big.crossover()),
          param(c.name + ".T_inf_71M_cells_s", big.asymptote());
      param(c.name + ".n_within_10pct_71M_cells", big.nearBest(0.1));
    }
    std::string um;
    for (const auto& [n, uu] : c.u_measured) {
      if (!um.empty()) um += ", ";
      um += std::to_string(n);
      um += ": ";
      um += g3(uu);
    }
    std::snprintf(
        b, sizeof b,
        "%s: P = %s particles; received sub-pixels u(n) = %s + %s n (fit, rms relative %.1f %%; measured "
        "%s), at most P; %.1f bytes per sub-pixel; measured imbalance (busiest / mean): particles %.2f at "
        "n = %d, display %.2f",
        c.name.c_str(), g3(c.particles).c_str(), g3(c.u0).c_str(), g3(c.u1).c_str(), 100 * c.u_fit.rel_rms,
        um.c_str(), c.bytes_per_subpixel, c.beta_particles, ranks.back(), c.beta_display);
    line(b);
    for (const double cells_factor : {1.0, 71e6 / cells})
      for (const bool with_load : {false, true}) {
        const double load = with_load ? load_1 * cells_factor : 0;
        const ModelCurve tiled = modelCurve(u, c, cells * cells_factor, t0, false, load);
        const ModelCurve single = modelCurve(u, c, cells * cells_factor, t0, true, load);
        std::snprintf(
            b, sizeof b,
            "  %s, %s: T(n, %d) = %s/n + %s n + %s up to n = %s (u = P), n* = %s, within 10 %% of the best "
            "from n = %s, T(inf) = %s s | one display rank: T = %s/n + %s n + %s, n* = %s, within 10 %% "
            "from n = %s, T(inf) = %s s",
            cells_factor == 1.0 ? "this mesh" : "71 M cells (the paper's), same image",
            with_load ? "load every frame (the paper)" : "frame loop", tiled.displays, g3(tiled.K()).c_str(),
            g3(tiled.M()).c_str(), g3(tiled.C0()).c_str(), g3(tiled.nSaturated()).c_str(),
            g3(tiled.crossover()).c_str(), g3(tiled.nearBest(0.1)).c_str(), g3(tiled.asymptote()).c_str(),
            g3(single.K()).c_str(), g3(single.M()).c_str(), g3(single.C0()).c_str(),
            g3(single.crossover()).c_str(), g3(single.nearBest(0.1)).c_str(), g3(single.asymptote()).c_str());
        line(b);
        if (!with_load && cells_factor == 1.0)
          curves.push_back({c.name, tiled}), curves.push_back({c.name + " on one display rank", single});
      }
  }
  const std::string report = rep.str();
  std::ofstream(out + "/model_fit.txt") << report;
  if (!quiet) std::fputs(report.c_str(), stdout);

  if (plot) {
    // Measured against predicted, one point per frame: colour = wall, symbol = L. Left the work (CPU
    // seconds of all ranks: what the fit models), right the frame time on these 2 shared cores.
    std::ofstream d(out + "/model_fit.dat");
    d << "# predicted_work_s cpu_total_s predicted_2core_s frame_s predicted_dedicated_s n\n";
    int blocks = 0;
    std::vector<std::pair<size_t, size_t>> block_style;  // (wall index, level index)
    for (size_t wi = 0; wi < model_walls.size(); ++wi)
      for (size_t li = 0; li < levels.size(); ++li) {
        if (blocks++) d << "\n\n";
        block_style.push_back({wi, li});
        d << "# " << model_walls[wi].name << ", L = " << levels[li] << "\n";
        for (const FrameRecord& f : frames) {
          if (f.wall != model_walls[wi].name || f.level != levels[li]) continue;
          const FramePrediction p = predictFrame(u, f, t0);
          d << p.total << " " << f.cpu_total_s << " " << std::max(p.critical, p.total / 2) << " " << f.frame_s
            << " " << p.critical << " " << f.computes << "\n";
        }
      }
    d.close();
    double lo = INFINITY, hi = 0;
    for (const FrameRecord& f : frames) {
      const FramePrediction p = predictFrame(u, f, t0);
      for (const double v : {p.total, f.cpu_total_s, std::max(p.critical, p.total / 2), f.frame_s})
        if (v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    lo /= 1.5, hi *= 1.5;
    const int points[] = {7, 5, 9, 11, 13, 15};
    std::ostringstream g;
    g << "set terminal pngcairo size " << kPlotWidth << "," << kPlotHeight
      << " enhanced font 'DejaVu Sans,11'\n"
      << "set output 'model_fit.png'\n"
      << "set multiplot layout 1,2 title \"The fitted model against the measurements, one point per frame (n "
         "= "
      << rs << " compute ranks)\\n{/*0.85 colour: wall, symbol: L; the grey band is +-25 %}\" font ',12'\n"
      << "set logscale xy\nset grid xtics ytics lc rgb '#e0e0e0'\nset size ratio -1\n"
      << "set xrange [" << lo << ":" << hi << "]\nset yrange [" << lo << ":" << hi << "]\n"
      << "set key inside left top Left reverse font ',9' box opaque\n";
    auto panel = [&](int xcol, int ycol, const std::string& xl, const std::string& yl,
                     const std::string& title, bool key) {
      g << "set title '" << title << "'\nset xlabel '" << xl << "'\nset ylabel '" << yl << "'\n"
        << (key ? "set key\n" : "unset key\n")
        << "plot x*1.25 with lines lc rgb '#cccccc' notitle, x/1.25 with lines "
        << "lc rgb '#cccccc' notitle, x with lines lc rgb '#777777' notitle";
      for (int k = 0; k < blocks; ++k) {
        const auto [wi, li] = block_style[size_t(k)];
        g << ", \\\n  'model_fit.dat' index " << k << " using " << xcol << ":" << ycol << " with points pt "
          << points[li % 6] << " ps 1.1 lc rgb '" << kPalette[wi % 9] << "' title '" << model_walls[wi].name
          << ", L = " << levels[li] << "'";
      }
      g << "\n";
    };
    panel(1, 2, "predicted work (s)", "measured CPU seconds, all ranks",
          "work: rms " + g3(100 * work_res.nrms) + " % of the rms", true);
    panel(3, 4, "predicted frame on 2 free cores (s)", "measured frame time (s)",
          "frame time: the job got " + g3(median(share)) + " of 2 cores", false);
    g << "unset multiplot\n";
    std::ofstream(out + "/model_fit.gp") << g.str();
    runGnuplot(out, "model_fit.gp");

    std::ofstream pred(out + "/model_prediction.dat");
    pred << "# n, T(n) per curve (dedicated cores), the paper's eq. 31 without C\n";
    for (double n = 1; n <= 1e5 * 1.001; n *= std::pow(10.0, 0.05)) {
      pred << n;
      for (const auto& [name, curve] : curves) pred << " " << curve(n);
      pred << " " << 458.24 / n + 7.35e-3 * n << "\n";
    }
    pred.close();
    std::ostringstream e;
    e << "set terminal pngcairo size " << kPlotWidth << "," << kPlotHeight
      << " enhanced font 'DejaVu Sans,12'\n"
      << "set output 'model_extrapolation.png'\nset logscale xy\nset grid xtics ytics mytics lc rgb "
         "'#e0e0e0'\n"
      << "set xlabel 'compute ranks n (log scale)'\nset ylabel 'predicted seconds per frame (log scale)'\n"
      << "set title \"The fitted model extrapolated: full-size walls, L = " << level
      << ", R = 1, one core per rank\\n{/*0.8 solid: the wall's D display ranks own its tiles; dashed: all "
         "tiles on "
         "one display rank; grey: the paper's eq. 31 (without C)}\"\n"
      << "set key inside left bottom Left reverse font ',10' box opaque\nset xrange [1:1e5]\nset format x "
         "'10^{%L}'\n"
      << "plot ";
    for (size_t i = 0; i < curves.size(); ++i) {
      const char* c = kPalette[(i / 2) % 9];
      e << (i ? ", \\\n  " : "") << "'model_prediction.dat' using 1:" << i + 2 << " with lines lw 2 "
        << (i % 2 ? "dt 2 " : "") << "lc rgb '" << c << "' title '" << curves[i].first
        << (i % 2 ? "" : " (D = " + std::to_string(curves[i].second.displays) + ")") << "'";
    }
    e << ", \\\n  '' using 1:" << curves.size() + 2
      << " with lines lw 2 lc rgb '#999999' title 'paper, eq. 31: 458.24/n + 7.35e-3 n'\n";
    std::ofstream(out + "/model_extrapolation.gp") << e.str();
    runGnuplot(out, "model_extrapolation.gp");
    if (!quiet)
      std::printf("wrote %s/model_fit.txt, model_runs.csv, model_fit.png, model_extrapolation.png\n",
                  out.c_str());
  }
  return 0;
}

}  // namespace tessera::cli
