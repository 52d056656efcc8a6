#include "display/app/bench.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "common/base/error.h"
#include "common/base/progress.h"
#include "common/base/timing.h"
#include "common/io/dataset.h"
#include "compute/reference/reference_raycaster.h"
#include "display/app/cache_options.h"
#include "display/app/gnuplot.h"
#include "display/app/scene_options.h"
#include "display/app/wall_render.h"
#include "display/frame_source.h"
#include "display/local_renderer.h"
#include "wallconfig/tile_layout.h"

namespace tessera::cli {

namespace fs = std::filesystem;

std::vector<int> parseIntList(const std::string& option, const std::string& text, int lo, int hi) {
  const std::string expected = "option '--" + option + "' expects a comma-separated list of integers in [" +
                               std::to_string(lo) + ", " + std::to_string(hi) + "] such as 1,2,4, found '" +
                               text + "'";
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long long v = item.empty() ? 0 : std::strtoll(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < lo || v > hi) throw InputError(expected);
    if (std::find(out.begin(), out.end(), int(v)) != out.end())
      throw InputError("option '--" + option + "' lists " + item + " twice");
    out.push_back(int(v));
  }
  if (out.empty() || text.back() == ',') throw InputError(expected);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool resetPeakRss() {
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5";
  f.flush();
  return bool(f);
}

double peakRssMiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::strtod(line.c_str() + 6, nullptr) / 1024.0;
  return double(peakRssBytes()) / (1024.0 * 1024.0);
}

void fitBiasFloors(std::vector<BenchRow>& rows) {
  std::map<int, std::vector<BenchRow*>> by_level;
  for (BenchRow& r : rows) by_level[r.level].push_back(&r);
  for (auto& [level, group] : by_level) {
    // Weighted least squares of y = rmse^2 on x = 1/R with weights 1/y^2: minimise sum ((y - b2 - c x)/y)^2.
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    int distinct = 0;
    std::vector<int> seen;
    for (const BenchRow* r : group) {
      const double y = r->rmse * r->rmse, x = 1.0 / r->repetitions;
      if (!(y > 0)) continue;
      if (std::find(seen.begin(), seen.end(), r->repetitions) == seen.end())
        seen.push_back(r->repetitions), ++distinct;
      const double w = 1.0 / (y * y);
      sw += w, sx += w * x, sy += w * y, sxx += w * x * x, sxy += w * x * y;
    }
    double floor = NAN;
    const double det = sw * sxx - sx * sx;
    if (distinct >= 2 && det > 0) {
      const double intercept = (sy * sxx - sx * sxy) / det;
      floor = std::sqrt(std::max(0.0, intercept));
    }
    for (BenchRow* r : group) r->bias_floor = floor;
  }
}

std::vector<std::string> benchCsvColumns() {
  return {"mode",
          "level",
          "repetitions",
          "samples_per_pixel",
          "runs",
          "frame_s",
          "frame_s_min",
          "frame_s_max",
          "load_s",
          "generate_s",
          "project_s",
          "generate_project_s",
          "encode_s",
          "send_s",
          "composite_s",
          "resolve_s",
          "present_s",
          "particles",
          "active_subpixels",
          "bytes_sent",
          "peak_rss_mb_process",
          "peak_rss_mb_master",
          "peak_rss_mb_display",
          "peak_rss_mb_compute",
          "rmse",
          "psnr_db",
          "error_estimate",
          "bias_floor",
          "compute_ranks",
          "display_ranks",
          "threads"};
}

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Text for a gnuplot enhanced-mode string in double quotes: the markup characters taken literally.
std::string enhancedText(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' || c == '~') out += "\\\\";
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

void writeBenchCsv(const std::string& path, const std::vector<BenchRow>& rows) {
  std::ofstream out(path);
  if (!out) throw RuntimeError("cannot write " + path);
  const auto cols = benchCsvColumns();
  for (size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << "\n";
  for (const BenchRow& r : rows) {
    out << r.mode << "," << r.level << "," << r.repetitions << ","
        << uint64_t(r.level) * uint64_t(r.level) * uint64_t(r.repetitions) << "," << r.runs << ","
        << num(r.frame_s) << "," << num(r.frame_s_min) << "," << num(r.frame_s_max) << "," << num(r.load_s)
        << "," << num(r.generate_s) << "," << num(r.project_s) << "," << num(r.generate_project_s) << ","
        << num(r.encode_s) << "," << num(r.send_s) << "," << num(r.composite_s) << "," << num(r.resolve_s)
        << "," << num(r.present_s) << "," << r.particles << "," << r.active_subpixels << "," << r.bytes_sent
        << "," << num(r.rss_process_mb) << "," << num(r.rss_master_mb) << "," << num(r.rss_display_mb) << ","
        << num(r.rss_compute_mb) << "," << num(r.rmse) << "," << num(r.psnr_db) << ","
        << num(r.error_estimate) << "," << num(r.bias_floor) << "," << r.compute_ranks << ","
        << r.display_ranks << "," << r.threads << "\n";
  }
  if (!out) throw RuntimeError("cannot write " + path);
}

void plotErrorVsTime(const std::string& dir, const std::vector<BenchRow>& rows, const PlotLabels& labels) {
  std::vector<int> levels, repeats;
  for (const BenchRow& r : rows) {
    if (std::find(levels.begin(), levels.end(), r.level) == levels.end()) levels.push_back(r.level);
    if (std::find(repeats.begin(), repeats.end(), r.repetitions) == repeats.end())
      repeats.push_back(r.repetitions);
  }
  std::sort(levels.begin(), levels.end());
  std::sort(repeats.begin(), repeats.end());
  auto find = [&](int l, int rep) -> const BenchRow* {
    for (const BenchRow& r : rows)
      if (r.level == l && r.repetitions == rep) return &r;
    return nullptr;
  };
  // Blocks of the data file (gnuplot's `index`): 0 raising L at the smallest R; then one per L, raising R.
  const std::string dat = dir + "/error_vs_plot.dat";
  std::ofstream d(dat);
  if (!d) throw RuntimeError("cannot write " + dat);
  auto line = [&](const BenchRow& r) {
    d << num(r.frame_s) << " " << num(r.rmse) << " " << r.level << " " << r.repetitions << " "
      << uint64_t(r.level) * uint64_t(r.level) * uint64_t(r.repetitions) << " "
      << (std::isnan(r.error_estimate) ? "NaN" : num(r.error_estimate)) << "\n";
  };
  d << "# frame_s rmse level repetitions samples_per_pixel error_estimate\n";
  d << "# raising L at R = " << repeats.front() << "\n";
  for (int l : levels)
    if (const BenchRow* r = find(l, repeats.front())) line(*r);
  std::vector<int> r_curves;  // levels with a curve of R (at least two R values)
  for (int l : levels) {
    int n = 0;
    for (int rep : repeats) n += find(l, rep) != nullptr;
    if (n < 2) continue;
    r_curves.push_back(l);
    d << "\n\n# raising R at L = " << l << "\n";
    for (int rep : repeats)
      if (const BenchRow* r = find(l, rep)) line(*r);
  }
  d.close();

  // The anchor of the slope -1/2 line: the cheapest configuration (the smallest L and R).
  const BenchRow* anchor = find(levels.front(), repeats.front());
  if (!anchor) anchor = &rows.front();
  double ymin = INFINITY, ymax = 0, xmin = INFINITY, xmax = 0, floor_max = 0;
  int floor_level = 0;
  for (const BenchRow& r : rows) {
    ymin = std::min(ymin, r.rmse), ymax = std::max(ymax, r.rmse);
    if (!std::isnan(r.error_estimate)) ymin = std::min(ymin, r.error_estimate);
    xmin = std::min(xmin, r.frame_s), xmax = std::max(xmax, r.frame_s);
    if (r.level == levels.back() && !std::isnan(r.bias_floor))
      floor_max = r.bias_floor, floor_level = r.level;
  }
  if (floor_max > 0) ymin = std::min(ymin, floor_max);
  ymin = std::max(ymin, 1e-3);
  const uint64_t max_samples = uint64_t(levels.back()) * uint64_t(levels.back()) * uint64_t(repeats.back());

  const char* palette[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a",
                           "#66a61e", "#e6ab02", "#a6761d", "#1f78b4"};
  auto script = [&](bool by_time) {
    std::ostringstream g;
    const std::string png = by_time ? "error_vs_time.png" : "error_vs_samples.png";
    g << "# Generated by tessera bench; run `gnuplot "
      << (by_time ? "error_vs_time.gp" : "error_vs_samples.gp") << "` in this directory.\n";
    g << "set terminal pngcairo size " << kPlotWidth << "," << kPlotHeight
      << " enhanced font 'DejaVu Sans,12' linewidth 1\n";
    g << "set output '" << png << "'\n";
    g << "set datafile missing 'NaN'\n";
    g << "set logscale xy\n";
    g << "set title \"" << enhancedText(labels.title) << "\\n{/*0.8 " << enhancedText(labels.subtitle)
      << "}\"\n";
    if (by_time)
      g << "set xlabel 'frame time (s, log scale)'\n";
    else
      g << "set xlabel 'samples per pixel L^2 R (log scale)'\n";
    g << "set ylabel 'RMSE against the reference (8-bit units, log scale)'\n";
    g << "set grid xtics ytics mxtics mytics lc rgb '#e0e0e0' lw 1, lc rgb '#f2f2f2' lw 1\n";
    g << "set key inside right top vertical Left reverse spacing 1.15 box opaque samplen 3 font ',11'\n";
    g << "set format y '%g'\nset format x '%g'\n";
    if (by_time)
      g << "set xrange [" << num(xmin / 1.4) << ":" << num(xmax * 1.4) << "]\n";
    else
      g << "set xrange [0.7:" << num(double(max_samples) * 1.4) << "]\n";
    // Room above the curves for the key (top right, where error is high and time long: nothing is there).
    g << "set yrange [" << num(ymin / 1.5) << ":" << num(ymax * 4.0) << "]\n";
    g << "x0 = "
      << num(by_time ? anchor->frame_s : double(anchor->level * anchor->level * anchor->repetitions))
      << "; e0 = " << num(anchor->rmse) << "\n";
    g << "half(x) = e0 * (x / x0)**(-0.5)\n";
    g << "plot half(x) with lines dt 2 lw 1.5 lc rgb '#555555' title 'slope -1/2: the noise model (eq. 18), "
         "RMSE ∝ 1/sqrt(L^2 R)'";
    const int xcol = by_time ? 1 : 5;
    g << ", \\\n  'error_vs_plot.dat' index 0 using " << xcol
      << ":2 with linespoints lw 3 pt 7 ps 1.4 lc rgb '#000000' title 'raising L at R = " << repeats.front()
      << "'";
    g << ", \\\n  '' index 0 using " << xcol
      << ":2:(sprintf('L=%d', $3)) with labels offset char 0,1.1 font ',10' tc rgb '#000000' notitle";
    for (size_t k = 0; k < r_curves.size(); ++k) {
      const char* c = palette[k % 8];
      g << ", \\\n  '' index " << k + 1 << " using " << xcol
        << ":2 with linespoints lw 2 pt 5 ps 1.0 lc rgb '" << c << "' title 'raising R at L = " << r_curves[k]
        << "'";
      g << ", \\\n  '' index " << k + 1 << " using " << xcol << ":6 with points pt 4 ps 1.3 lw 1.5 lc rgb '"
        << c << "' notitle";
    }
    if (!r_curves.empty()) {
      // Label the R values once, on the curve of the smallest L.
      g << ", \\\n  '' index 1 using " << xcol
        << ":2:(sprintf('R=%d', $4)) with labels offset char 0,-1.1 font ',9' tc rgb '" << palette[0]
        << "' notitle";
      g << ", \\\n  NaN with points pt 4 ps 1.3 lw 1.5 lc rgb '#555555' title 'open squares: error estimate "
           "(no reference)'";
    }
    if (floor_max > 0)
      g << ", \\\n  " << num(floor_max)
        << " with lines dt 3 lw 2 lc rgb '#aa0000' title 'bias floor at L = " << floor_level
        << " (extrapolated in 1/R)'";
    g << "\n";
    const std::string gp = dir + "/" + (by_time ? "error_vs_time.gp" : "error_vs_samples.gp");
    std::ofstream f(gp);
    if (!f) throw RuntimeError("cannot write " + gp);
    f << g.str();
    f.close();
    runGnuplot(dir, fs::path(gp).filename().string());
  };
  script(true);
  script(false);
}

namespace {

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string fileIdentity(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec);
  std::ostringstream o;
  o << p.string();
  if (fs::is_regular_file(p, ec)) {
    o << " size " << fs::file_size(p, ec);
    o << " mtime " << fs::last_write_time(p, ec).time_since_epoch().count();
  }
  return o.str();
}

std::string vec(const glm::dvec3& v) {
  char b[128];
  std::snprintf(b, sizeof b, "%.17g %.17g %.17g", v.x, v.y, v.z);
  return b;
}

}  // namespace

ReferenceImage cachedReference(const std::string& dir, const ReferenceRequest& r) {
  TESSERA_CHECK(r.request && r.parts);
  std::ostringstream key;
  key << "tessera reference cache v1\n";
  for (const PartitionSource& s : r.request->sources)
    key << "data " << s.index << " " << fileIdentity(s.path) << "\n";
  key << "field " << r.request->read.field << "\nallow_nonfinite " << r.request->read.allow_nonfinite << "\n";
  key << "tf " << r.tf_option << "\n";
  {
    std::error_code ec;
    if (fs::is_regular_file(r.tf_option, ec)) {
      std::ifstream f(r.tf_option, std::ios::binary);
      std::stringstream content;
      content << f.rdbuf();
      char h[32];
      std::snprintf(h, sizeof h, "%016" PRIx64, fnv1a(content.str()));
      key << "tf_file " << h << "\n";
    }
  }
  char b[256];
  std::snprintf(b, sizeof b, "range %.17g %.17g\n", r.extent.smin, r.extent.smax);
  key << b;
  const Camera& c = r.scene.camera;
  key << "eye " << vec(c.eye) << "\ncenter " << vec(c.center) << "\nup " << vec(c.up) << "\n";
  std::snprintf(b, sizeof b, "fovy %.17g ortho %d height %.17g near %.17g\ndt %.17g\n", c.fovy_deg,
                int(c.orthographic), c.ortho_height, c.near_dist, r.scene.dt);
  key << b << "background " << vec(r.scene.background) << "\n";
  key << "canvas " << r.width << "x" << r.height << "\nstep " << num(r.step) << "\nsupersample "
      << r.supersample << "\n";
  const std::string text = key.str();
  char name[64];
  std::snprintf(name, sizeof name, "reference-%016" PRIx64, fnv1a(text));
  const std::string png = dir + "/" + name + ".png", txt = dir + "/" + name + ".txt";

  ReferenceImage out;
  out.path = png;
  std::error_code ec;
  if (fs::exists(png, ec) && fs::exists(txt, ec)) {
    std::ifstream f(txt);
    std::stringstream stored;
    stored << f.rdbuf();
    if (stored.str() == text) {
      out.image = readPng(png);
      if (out.image.width == r.width && out.image.height == r.height) return out;
    }
  }
  ReferenceOptions ro;
  ro.step = r.step > 0 ? r.step : defaultReferenceStep(*r.parts);
  ro.supersample = r.supersample;
  ro.threads = r.threads;
  const auto t0 = Clock::now();
  const View view(r.scene.camera, r.width, r.height, r.extent.bounds);
  out.image = renderReference(*r.parts, r.scene.tf, view, r.scene.background, r.scene.dt, ro);
  out.seconds = secondsSince(t0);
  out.computed = true;
  writePng(png, out.image);
  std::ofstream f(txt);
  f << text;
  if (!f) throw RuntimeError("cannot write " + txt);
  return out;
}

ImageDifference compareOnTiles(const Image& poster, const Image& canvas_reference,
                               const wall::WallConfig& wall) {
  const wall::TileLayout layout(wall);
  const wall::PosterLayout pl = wall::posterLayout(layout, wall.poster_bezels);
  if (poster.width != pl.width || poster.height != pl.height)
    throw RuntimeError("poster is " + std::to_string(poster.width) + "x" + std::to_string(poster.height) +
                       ", the wall's poster layout " + std::to_string(pl.width) + "x" +
                       std::to_string(pl.height));
  TESSERA_CHECK_EQ(canvas_reference.width, layout.canvasWidth());
  TESSERA_CHECK_EQ(canvas_reference.height, layout.canvasHeight());
  double sum_sq = 0, sum_abs = 0;
  uint64_t n = 0;
  int max_abs = 0;
  for (const wall::PosterPiece& piece : pl.pieces) {
    const wall::PixelRect& tile = layout.tileRect(piece.tile);
    for (int y = 0; y < piece.source.height; ++y)
      for (int x = 0; x < piece.source.width; ++x) {
        const uint8_t* a = poster.pixel(piece.dest_x + x, piece.dest_y + y);
        const uint8_t* b = canvas_reference.pixel(tile.x + piece.source.x + x, tile.y + piece.source.y + y);
        for (int ch = 0; ch < 3; ++ch) {
          const int dv = int(a[ch]) - int(b[ch]);
          sum_sq += double(dv) * dv, sum_abs += std::abs(dv), max_abs = std::max(max_abs, std::abs(dv));
        }
        n += 3;
      }
  }
  ImageDifference d;
  d.rmse = n ? std::sqrt(sum_sq / double(n)) : 0;
  d.mean_abs = n ? sum_abs / double(n) : 0;
  d.max_abs = max_abs;
  d.psnr = d.rmse > 0 ? 20 * std::log10(255.0 / d.rmse) : INFINITY;
  return d;
}

namespace {

struct SweepSetup {
  std::vector<int> levels, repeats;
  int runs = 1;
  std::string out;
  int threads = 0;
  int supersample = 2;
  double step = 0;
  bool quiet = false;
  bool plot = true;
  std::string title;
};

bool underMpiLauncher() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

std::string datasetName(const Args& args) {
  const auto data = args.getAll("data");
  if (data.empty()) return "?";
  fs::path p(data.front());
  if (p.filename().empty()) p = p.parent_path();
  std::string name = p.stem().string();
  if (data.size() > 1) name += " (+" + std::to_string(data.size() - 1) + ")";
  return name;
}

void printRow(const BenchRow& r) {
  std::printf(
      "L %2d  R %3d  frame %8.3f s  particles %11llu  rmse %7.3f  psnr %5.1f dB  estimate %7s  floor %6s\n",
      r.level, r.repetitions, r.frame_s, (unsigned long long)r.particles, r.rmse, r.psnr_db,
      std::isnan(r.error_estimate) ? "-" : num(r.error_estimate).c_str(),
      std::isnan(r.bias_floor) ? "-" : num(r.bias_floor).c_str());
}

// The sweep's end: bias floors, CSV, plots, the summary. Returns the exit status.
int finishSweep(const SweepSetup& s, std::vector<BenchRow>& rows, const PlotLabels& labels) {
  fitBiasFloors(rows);
  const std::string csv = s.out + "/bench.csv";
  writeBenchCsv(csv, rows);
  if (!s.quiet) {
    for (const BenchRow& r : rows) printRow(r);
    std::printf("wrote %s (%zu rows)\n", csv.c_str(), rows.size());
  }
  if (s.plot) {
    plotErrorVsTime(s.out, rows, labels);
    if (!s.quiet)
      std::printf("wrote %s/error_vs_time.png and %s/error_vs_samples.png (gnuplot scripts beside them)\n",
                  s.out.c_str(), s.out.c_str());
  }
  return 0;
}

// The sweep's reference image of the scene at w x h: from the cache in s.out, or computed and cached.
ReferenceImage sweepReference(const Args& args, const SweepSetup& s, const SceneRequest& request,
                              const std::vector<Partition>& parts, const DataExtent& extent,
                              const Scene& scene, int w, int h) {
  ReferenceRequest rr;
  rr.request = &request;
  rr.tf_option = args.get("tf");
  rr.parts = &parts;
  rr.extent = extent;
  rr.scene = scene;
  rr.width = w, rr.height = h;
  rr.step = s.step;
  rr.supersample = s.supersample;
  rr.threads = s.threads;
  ReferenceImage ref = cachedReference(s.out, rr);
  if (!s.quiet)
    std::printf(ref.computed ? "reference: computed %s in %.2f s\n" : "reference: reused %s\n",
                ref.path.c_str(), ref.seconds);
  return ref;
}

int runLocalSweep(const Args& args, const SweepSetup& s) {
  const SceneRequest request = validateScene(sceneOptions(args));
  const auto [w, h] = args.getSize("size");
  const auto t0 = Clock::now();
  const std::vector<Partition> parts = loadPartitions(request);
  const DataExtent extent = extentOf(parts);
  const double load_s = secondsSince(t0);
  const Scene scene = resolveScene(request, extent, w, h);
  const View view(scene.camera, w, h, extent.bounds);

  const ReferenceImage ref = sweepReference(args, s, request, parts, extent, scene, w, h);

  fs::create_directories(s.out + "/images");
  const int cores = std::max(1, int(std::thread::hardware_concurrency()));
  std::vector<BenchRow> rows;
  {
    // One untimed render first: thread start-up, page faults and the caches are not the first row's cost.
    PbvrOptions warm;
    warm.level = s.levels.front();
    warm.seed = scene.seed;
    warm.dt = scene.dt;
    warm.threads = s.threads;
    (void)renderPbvr(parts, scene.tf, view, scene.background, warm);
  }
  ProgressBar bar(!s.quiet);
  const uint64_t total = uint64_t(s.levels.size() * s.repeats.size()) * uint64_t(s.runs);
  uint64_t done = 0;
  for (const int level : s.levels)
    for (const int reps : s.repeats) {
      BenchRow row;
      row.mode = "local";
      row.level = level, row.repetitions = reps, row.runs = s.runs;
      row.load_s = load_s;
      row.compute_ranks = 1, row.display_ranks = 0;
      row.threads = s.threads > 0 ? s.threads : cores;
      std::vector<double> frame, gp, res, rss;
      Image first;
      for (int run = 0; run < s.runs; ++run) {
        char label[64];
        std::snprintf(label, sizeof label, "bench L=%d R=%d", level, reps);
        bar.update(label, done, total);
        const bool reset = resetPeakRss();
        PbvrOptions opt;
        opt.level = level;
        opt.repetitions = reps;
        opt.seed = scene.seed;
        opt.dt = scene.dt;
        opt.threads = s.threads;
        const auto t1 = Clock::now();
        PbvrResult r = renderPbvr(parts, scene.tf, view, scene.background, opt);
        frame.push_back(secondsSince(t1));
        gp.push_back(r.seconds_generate_project);
        res.push_back(r.seconds_resolve);
        rss.push_back(reset ? peakRssMiB() : NAN);
        if (run == 0) {
          row.particles = r.stats.particles;
          row.active_subpixels = r.active_subpixels;
          row.error_estimate = r.error_estimate;
          first = std::move(r.image);
        } else if (r.image.rgb != first.rgb) {
          throw RuntimeError("run " + std::to_string(run) + " of L = " + std::to_string(level) +
                             ", R = " + std::to_string(reps) +
                             " differs from the first: the render is not deterministic");
        }
        bar.update(label, ++done, total);
      }
      row.frame_s = median(frame);
      row.frame_s_min = *std::min_element(frame.begin(), frame.end());
      row.frame_s_max = *std::max_element(frame.begin(), frame.end());
      row.generate_project_s = median(gp);
      row.resolve_s = median(res);
      row.rss_process_mb = median(rss);
      const ImageDifference d = compareImages(first, ref.image);
      row.rmse = d.rmse, row.psnr_db = d.psnr;
      char name[64];
      std::snprintf(name, sizeof name, "/images/pbvr_L%d_R%d.png", level, reps);
      writePng(s.out + name, first);
      rows.push_back(row);
    }
  bar.finish();
  PlotLabels labels;
  labels.title = s.title.empty() ? datasetName(args) + ", field " + request.read.field : s.title;
  char sub[256];
  std::snprintf(sub, sizeof sub,
                "%dx%d, one process, %d threads, TF %s; reference ray caster %dx%d rays per pixel", w, h,
                s.threads > 0 ? s.threads : cores, args.get("tf").c_str(), s.supersample, s.supersample);
  labels.subtitle = sub;
  return finishSweep(s, rows, labels);
}

// The wall's frames: one per (L, R, run), each with a poster to compare.
class BenchFrames final : public FrameSource {
 public:
  struct Item {
    int level, repetitions, run;
  };
  BenchFrames(Framing framing, std::vector<Item> items, std::string image_dir, bool bar)
      : framing_(framing), items_(std::move(items)), dir_(std::move(image_dir)), bar_(bar) {}
  bool done() const override { return next_ >= items_.size(); }
  std::optional<uint64_t> frameCount() const override { return items_.size(); }
  std::optional<FrameRequest> next(uint64_t frame_id) override {
    if (frame_id >= items_.size()) return std::nullopt;
    next_ = frame_id + 1;
    const Item& it = items_[frame_id];
    FrameRequest r;
    r.framing = framing_;
    r.level = it.level;
    r.repetitions = it.repetitions;
    if (it.run >= 0) r.poster_path = posterPath(it);
    label(it, frame_id);
    return r;
  }
  void finished(const FrameReport& report) override {
    reports.push_back(report);
    if (report.frame_id + 1 < items_.size())
      label(items_[report.frame_id + 1], report.frame_id + 1);
    else
      bar_.update("bench", items_.size(), items_.size()), bar_.finish();
  }
  std::string posterPath(const Item& it) const {
    char name[64];
    std::snprintf(name, sizeof name, "/wall_L%d_R%d.png", it.level, it.repetitions);
    return dir_ + name;
  }
  const std::vector<Item>& items() const { return items_; }
  std::vector<FrameReport> reports;

 private:
  void label(const Item& it, uint64_t done) {
    char l[64];
    std::snprintf(l, sizeof l, "bench L=%d R=%d", it.level, it.repetitions);
    bar_.update(l, done, items_.size());
  }
  Framing framing_;
  std::vector<Item> items_;
  std::string dir_;
  uint64_t next_ = 0;
  ProgressBar bar_;
};

// The wall job's own command line, from the bench's scene options (so the job validates them exactly as
// `render --wall` does) and its wall options.
std::vector<std::string> wallJobArgv(const Args& args, const SweepSetup& s) {
  std::vector<std::string> a = {"tessera", "bench"};
  for (const std::string& d : args.getAll("data")) a.insert(a.end(), {"--data", d});
  for (const char* opt :
       {"field", "tf", "camera", "azimuth", "elevation", "zoom", "dt", "background", "cache-mb"})
    if (args.has(opt)) a.insert(a.end(), {std::string("--") + opt, args.get(opt)});
  for (const char* flag : {"allow-nonfinite", "ortho"})
    if (args.has(flag)) a.push_back(std::string("--") + flag);
  a.insert(a.end(), {"--wall", args.get("wall"), "--threads", std::to_string(s.threads), "--ranks",
                     args.get("ranks"), "--timeout", args.get("timeout"), "--windows", "off", "--quiet"});
  return a;
}

int runWallSweep(const Args& args, int argc, char** argv, const SweepSetup& s) {
  Args job_args("bench", "", "");
  addSceneOptions(job_args, false);
  addWallOptions(job_args);
  addCacheOption(job_args);
  job_args.option("threads", "N", "", "0").flag("quiet", "");
  std::vector<std::string> words = wallJobArgv(args, s);
  std::vector<char*> job_argv;
  for (std::string& w : words) job_argv.push_back(w.data());
  job_args.parse(int(job_argv.size()), job_argv.data(), 2);

  // Frame 0 warms up (its load and first-touch costs are not the first row's); the rows are the rest.
  std::vector<BenchFrames::Item> items = {{s.levels.front(), 1, -1}};
  for (const int level : s.levels)
    for (const int reps : s.repeats)
      for (int run = 0; run < s.runs; ++run) items.push_back({level, reps, run});
  const std::string image_dir = s.out + "/images";
  std::shared_ptr<BenchFrames> frames;
  bool master = false;
  int compute_ranks = 0, threads = 0;
  const int status =
      runWallJob(job_args, argc, argv, false, [&](WallJobContext& job) -> std::shared_ptr<FrameSource> {
        master = job.master;
        if (!job.master) return nullptr;
        fs::create_directories(image_dir);
        threads = job.spec.threads;
        frames = std::make_shared<BenchFrames>(job.spec.scene.framing, items, image_dir, !s.quiet);
        return frames;
      });
  if (status != 0 || !master) return status;
  TESSERA_CHECK(frames != nullptr);
  TESSERA_CHECK_EQ(frames->reports.size(), items.size());

  // The reference is the ray caster's, in this process: it needs the whole mesh.
  const SceneRequest request = validateScene(sceneOptions(args));
  const wall::WallConfig wall = wall::loadWallConfig(args.get("wall"));
  const std::vector<Partition> parts = loadPartitions(request);
  const DataExtent extent = extentOf(parts);
  const glm::dvec3 wall_background(wall.background[0], wall.background[1], wall.background[2]);
  const Scene scene =
      resolveScene(request, extent, wall.canvas_width, wall.canvas_height, wall_background, request.framing);
  const FrameReport& f0 = frames->reports.front();
  if (f0.camera.eye != scene.camera.eye || f0.camera.center != scene.camera.center || f0.dt != scene.dt)
    throw RuntimeError(
        "the wall's scene (from the compute ranks' summaries) differs from the one resolved in "
        "this process for the reference");
  const ReferenceImage ref =
      sweepReference(args, s, request, parts, extent, scene, wall.canvas_width, wall.canvas_height);

  std::vector<BenchRow> rows;
  double load_s = 0;
  for (const FrameStats& st : frames->reports.front().stats)
    if (st.role == RankRole::Compute) load_s = std::max(load_s, st.seconds.load);
  for (size_t i = 1; i < items.size(); i += size_t(s.runs)) {
    BenchRow row;
    row.mode = "wall";
    row.level = items[i].level, row.repetitions = items[i].repetitions, row.runs = s.runs;
    std::vector<double> frame, gen, proj, enc, send, comp, res, pres;
    for (int run = 0; run < s.runs; ++run) {
      const FrameReport& fr = frames->reports[i + size_t(run)];
      frame.push_back(fr.seconds);
      double g = 0, p = 0, e = 0, se = 0, c = 0, r = 0, pr = 0;
      int computes = 0, displays = 0;
      for (const FrameStats& st : fr.stats) {
        const double mb = double(st.peak_rss_bytes) / (1024.0 * 1024.0);
        auto peak = [&](double& v) { v = std::isnan(v) ? mb : std::max(v, mb); };
        if (st.role == RankRole::Compute) {
          ++computes;
          g = std::max(g, st.seconds.generate), p = std::max(p, st.seconds.project);
          e = std::max(e, st.seconds.encode), se = std::max(se, st.seconds.send);
          if (run == 0) row.active_subpixels += st.active_subpixels, row.bytes_sent += st.bytes_sent;
          peak(row.rss_compute_mb);
        } else if (st.role == RankRole::Display) {
          ++displays;
          c = std::max(c, st.seconds.composite), r = std::max(r, st.seconds.resolve);
          peak(row.rss_display_mb);
        } else {
          pr = std::max(pr, st.seconds.present);
          peak(row.rss_master_mb);
        }
      }
      gen.push_back(g), proj.push_back(p), enc.push_back(e), send.push_back(se), comp.push_back(c),
          res.push_back(r), pres.push_back(pr);
      if (run == 0) {
        row.particles = fr.particles;
        row.error_estimate = fr.error_estimate;
        row.compute_ranks = computes, row.display_ranks = displays;
      }
    }
    row.frame_s = median(frame);
    row.frame_s_min = *std::min_element(frame.begin(), frame.end());
    row.frame_s_max = *std::max_element(frame.begin(), frame.end());
    row.generate_s = median(gen), row.project_s = median(proj), row.encode_s = median(enc),
    row.send_s = median(send), row.composite_s = median(comp), row.resolve_s = median(res),
    row.present_s = median(pres);
    row.generate_project_s = row.generate_s + row.project_s;
    row.load_s = load_s;
    row.threads = threads > 0 ? threads : std::max(1, int(std::thread::hardware_concurrency()));
    const Image poster = readPng(frames->posterPath(items[i]));
    const ImageDifference d = compareOnTiles(poster, ref.image, wall);
    row.rmse = d.rmse, row.psnr_db = d.psnr;
    rows.push_back(row);
  }
  compute_ranks = rows.front().compute_ranks;
  threads = rows.front().threads;
  PlotLabels labels;
  labels.title = s.title.empty() ? datasetName(args) + ", field " + request.read.field : s.title;
  char sub[320];
  std::snprintf(sub, sizeof sub,
                "wall %s (%dx%d canvas), %d display + %d compute ranks%s, %d threads each; reference %dx%d "
                "rays per pixel",
                fs::path(args.get("wall")).filename().c_str(), wall.canvas_width, wall.canvas_height,
                rows.front().display_ranks, compute_ranks,
                underMpiLauncher() ? " (mpirun)" : " (one process)", threads, s.supersample, s.supersample);
  labels.subtitle = sub;
  return finishSweep(s, rows, labels);
}

}  // namespace

int runBenchSweep(const Args& args, int argc, char** argv) {
  SweepSetup s;
  s.levels = parseIntList("levels", args.get("levels"), 1, kMaxLevel);
  s.repeats = parseIntList("repeats", args.get("repeats"), 1, kMaxRepetitions);
  for (const int l : s.levels)
    for (const int r : s.repeats)
      if (uint64_t(l) * uint64_t(l) * uint64_t(r) > kMaxSamplesPerPixel)
        throw InputError("options '--levels' and '--repeats': L = " + std::to_string(l) +
                         " with R = " + std::to_string(r) + " is " + std::to_string(uint64_t(l) * l * r) +
                         " samples per pixel; at most " + std::to_string(kMaxSamplesPerPixel));
  const long long runs = args.getInt("runs");
  if (runs < 1 || runs > 1000)
    throw InputError("option '--runs' expects an integer in [1, 1000], found '" + args.get("runs") + "'");
  s.runs = int(runs);
  const long long threads = args.getInt("threads");
  if (threads < 0)
    throw InputError("option '--threads' expects an integer >= 0, found '" + args.get("threads") + "'");
  s.threads = int(threads);
  const long long ss = args.getInt("supersample");
  if (ss < 1 || ss > 64)
    throw InputError("option '--supersample' expects an integer in [1, 64], found '" +
                     args.get("supersample") + "'");
  s.supersample = int(ss);
  s.step = args.getDouble("step");
  if (!(s.step >= 0) || !std::isfinite(s.step))
    throw InputError("option '--step' expects a length >= 0 (0: automatic), found '" + args.get("step") +
                     "'");
  s.quiet = args.has("quiet");
  s.plot = !args.has("no-plot");
  s.title = args.get("title");
  s.out = args.get("out");
  if (s.out.empty())
    throw InputError("option '--out DIR' is required (the CSV, plots and cached reference go there)");
  if (s.plot && !gnuplotAvailable())
    throw InputError(
        "gnuplot is not installed (Debian: apt-get install gnuplot-nox; ./tessera setup installs it); "
        "or pass --no-plot");
  if (args.has("wall")) {
    if (args.has("size"))
      throw InputError("option '--size' is not used with '--wall': the canvas is the wall's");
    // Every rank creates the output directory; only the master writes into it.
    std::error_code ec;
    fs::create_directories(s.out, ec);
    return runWallSweep(args, argc, argv, s);
  }
  for (const char* wall_only : {"ranks", "timeout"})
    if (args.has(wall_only))
      throw InputError(std::string("option '--") + wall_only + "' needs '--wall' (a wall configuration)");
  if (underMpiLauncher())
    throw InputError(
        "under mpirun, 'tessera bench' needs '--wall' (without it every rank would run the same "
        "single-process sweep)");
  fs::create_directories(s.out);
  return runLocalSweep(args, s);
}

}  // namespace tessera::cli
