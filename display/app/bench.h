// `tessera bench`: image error against run time (DESIGN.md section 7). The sweep over the sub-pixel
// level L and the repetitions R, the reference it is measured against (cached), the CSV, the bias
// floor and the gnuplot figures. The performance model's measurements are in bench_model.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/model/image.h"
#include "common/scene/scene.h"
#include "display/app/args.h"
#include "wallconfig/wall_config.h"

namespace tessera::cli {

// "1,2,4" -> {1, 2, 4}: integers in [lo, hi], none twice. Throws InputError naming the option.
std::vector<int> parseIntList(const std::string& option, const std::string& text, int lo, int hi);

// One (L, R) of the sweep. Times are seconds; medians over `runs` where several runs were made.
struct BenchRow {
  std::string mode;  // "local" (one process, renderPbvr) or "wall" (the distributed pipeline)
  int level = 1, repetitions = 1, runs = 1;
  double frame_s = 0, frame_s_min = 0, frame_s_max = 0;  // one frame, without loading
  double load_s = 0;                                     // the sweep's one load of the data
  // Stage times: per stage the slowest rank of the role that runs it (wall); NaN where the mode has no
  // such stage (one process reports generate and project together).
  double generate_s = NAN, project_s = NAN, generate_project_s = NAN, encode_s = NAN, send_s = NAN,
         composite_s = NAN, resolve_s = NAN, present_s = NAN;
  uint64_t particles = 0, active_subpixels = 0, bytes_sent = 0;
  // Peak resident memory in MiB: of the process (one process), or the largest rank of each role.
  double rss_process_mb = NAN, rss_master_mb = NAN, rss_display_mb = NAN, rss_compute_mb = NAN;
  double rmse = 0, psnr_db = 0;
  double error_estimate = NAN;  // the reference-free estimate (R >= 2)
  double bias_floor = NAN;      // of this L: see fitBiasFloors
  int compute_ranks = 0, display_ranks = 0, threads = 0;
};

// The bias floor per level: rmse^2 = b(L)^2 + c(L) / R fitted over the rows of that L (at least two
// distinct R; least squares on relative residuals, so the small errors weigh as much as the large
// ones), b(L) = sqrt(max(0, intercept)). It is what no number of repetitions removes at that L (the
// difference between the particle model and the ray caster, the 8-bit rounding of both images), and
// is measured without the error estimate. Sets BenchRow::bias_floor (NaN where it cannot be fitted).
void fitBiasFloors(std::vector<BenchRow>& rows);

// The CSV columns, in order (docs/USER_GUIDE.md, `tessera bench`).
std::vector<std::string> benchCsvColumns();
void writeBenchCsv(const std::string& path, const std::vector<BenchRow>& rows);

// error_vs_time.png (and error_vs_samples.png) from the rows, through gnuplot: the generated script and
// its data are kept beside them. Throws RuntimeError if gnuplot is missing or fails.
struct PlotLabels {
  std::string title;     // first line of the title, e.g. the dataset and field
  std::string subtitle;  // second line: size, mode, machine
};
void plotErrorVsTime(const std::string& dir, const std::vector<BenchRow>& rows, const PlotLabels& labels);
// The size of the PNGs plotErrorVsTime writes.
inline constexpr int kPlotWidth = 1000, kPlotHeight = 680;

// The reference image of a scene on a canvas of width x height, computed once and cached in `dir` under
// a key of everything it depends on (the dataset files' paths, sizes and times, the field, the TF and
// its range, the camera, dt, background, canvas, step, supersampling). `computed` tells which.
struct ReferenceRequest {
  const SceneRequest* request = nullptr;
  std::string tf_option;  // as given (a preset name or a file, whose contents go into the key)
  const std::vector<Partition>* parts = nullptr;
  DataExtent extent;
  Scene scene;
  int width = 0, height = 0;
  double step = 0;  // 0: the ray caster's default
  int supersample = 2;
  int threads = 0;
};
struct ReferenceImage {
  Image image;
  std::string path;
  bool computed = false;
  double seconds = 0;
};
ReferenceImage cachedReference(const std::string& dir, const ReferenceRequest& r);

// RMSE and PSNR of a poster against the reference rendered on the whole canvas, over the pixels the
// tiles show (bezels and holes excluded, kept or cropped alike), which are the pixels the error
// estimate covers.
ImageDifference compareOnTiles(const Image& poster, const Image& canvas_reference,
                               const wall::WallConfig& wall);

// Peak resident memory: reset (Linux /proc/self/clear_refs; false if not possible) and read in MiB.
bool resetPeakRss();
double peakRssMiB();

double median(std::vector<double> v);

// The sweep. `argc`/`argv` are the process's (MPI_Init takes them under mpirun). Returns the exit status.
int runBenchSweep(const Args& args, int argc, char** argv);

}  // namespace tessera::cli
