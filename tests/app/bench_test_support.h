// Shared by the `tessera bench` tests: running the command, reading its CSV, the error-estimate check.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "tests/support/catch.h"

#include "common/model/image.h"
#include "tests/support/test_paths.h"

namespace tessera::bench_test {

namespace fs = std::filesystem;
using tessera::Image;
using tessera::readPng;

// The CSV's documented columns, in order (docs/USER_GUIDE.md, `tessera bench`).
inline const std::vector<std::string> kColumns = {"mode",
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
// The plots' size (display/app/bench.h kPlotWidth, kPlotHeight).
constexpr int kPlotWidth = 1000, kPlotHeight = 680;

inline std::string tessera() {
  return test::binaryPath("bin/tessera");
}

inline std::string fresh(const std::string& name) {
  const std::string dir = test::binaryPath("test-output/bench/" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs `tessera <args>` with stdout and stderr to files in `dir`; returns the exit status.
inline int run(const std::string& args, const std::string& dir, const std::string& tag) {
  const std::string cmd =
      tessera() + " " + args + " > " + dir + "/" + tag + ".out 2> " + dir + "/" + tag + ".err";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  double num(size_t row, const std::string& col) const {
    const std::string& v = rows.at(row).at(col);
    return v.empty() ? NAN : std::stod(v);
  }
  // The row of (L, R).
  size_t at(int level, int reps) const {
    for (size_t i = 0; i < rows.size(); ++i)
      if (num(i, "level") == level && num(i, "repetitions") == reps) return i;
    FAIL("no row for L = " << level << ", R = " << reps);
    return 0;
  }
};

inline Csv readCsv(const std::string& path) {
  std::ifstream f(path);
  REQUIRE(f);
  Csv csv;
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!l.empty() && l.back() == ',') out.push_back("");
    return out;
  };
  std::getline(f, line);
  csv.header = split(line);
  while (std::getline(f, line)) {
    const auto cells = split(line);
    REQUIRE(cells.size() == csv.header.size());
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size(); ++i) row[csv.header[i]] = cells[i];
    csv.rows.push_back(row);
  }
  return csv;
}

inline std::string sweepArgs(const std::string& data, const std::string& field, const std::string& tf,
                             const std::string& size, const std::string& levels, const std::string& repeats,
                             const std::string& out) {
  return "bench --data " + data + " --field " + field + " --tf " + tf + " --size " + size + " --levels " +
         levels + " --repeats " + repeats + " --threads 2 --out " + out;
}

// The estimate against the RMSE on the rows where the bias floor is below half the error. The RMSE
// against the reference is sqrt(noise^2 + bias^2) (noise and bias are uncorrelated); the estimate sees
// the noise only, so where bias < RMSE / 2 it should be between sqrt(1 - 1/4) = 0.87 and 1 times the
// RMSE, and the criterion, a factor of 1.5 either way, leaves room for the estimate's own
// sampling error (about 1 % here: a sample variance over R repetitions, averaged over >= 10^4 pixels).
// The sharper check: estimate^2 + floor^2 = RMSE^2, i.e. the estimate's variance equals the noise
// variance c / R the reference measurements fit, within 15 % (the floor is fitted from three R values
// per level, so the decomposition is itself a two-parameter fit of three points).
inline int checkEstimate(const Csv& csv, const std::string& scene) {
  int checked = 0;
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    const double reps = csv.num(i, "repetitions"), rmse = csv.num(i, "rmse"),
                 est = csv.num(i, "error_estimate"), floor = csv.num(i, "bias_floor");
    INFO(scene << ": L = " << csv.num(i, "level") << ", R = " << reps << ": rmse " << rmse << ", estimate "
               << est << ", bias floor " << floor);
    if (reps < 2) {
      CHECK(std::isnan(est));  // no estimate from one repetition
      continue;
    }
    REQUIRE(std::isfinite(est));
    REQUIRE(std::isfinite(floor));
    if (!(floor < rmse / 2)) continue;
    ++checked;
    CHECK(est <= 1.5 * rmse);
    CHECK(est >= rmse / 1.5);
    CHECK(std::abs(est * est + floor * floor - rmse * rmse) <= 0.15 * rmse * rmse);
  }
  return checked;
}

}  // namespace tessera::bench_test
