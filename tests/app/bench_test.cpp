// `tessera bench` end to end (the command, run as a user runs it): a small sweep writes the CSV with its
// columns, the RMSE falls as L and R grow, the plots are PNGs of the documented size, a second run
// reuses the cached reference; bad options exit with status 2; the performance
// model's exact invariants. The error estimate against the measured error: bench_estimate_test.cpp.
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "tests/support/catch.h"

#include "common/model/image.h"
#include "tests/app/bench_test_support.h"
#include "tests/support/test_paths.h"

using namespace tessera;
using namespace tessera::bench_test;

TEST_CASE("a small sweep writes every column, its error falls as L and R grow, and the plots") {
  const std::string dir = fresh("spx-sweep");
  const std::string args =
      sweepArgs(test::testData("spx.vtk"), "scalars", "default", "96x96", "1,2,4", "1,4,16", dir);
  REQUIRE(run(args, dir, "first") == 0);
  const std::string out = slurp(dir + "/first.out");
  CHECK(out.find("reference: computed") != std::string::npos);

  const Csv csv = readCsv(dir + "/bench.csv");
  CHECK(csv.header == kColumns);
  REQUIRE(csv.rows.size() == 9);
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    CHECK(csv.rows[i].at("mode") == "local");
    CHECK(csv.num(i, "runs") == 1);
    CHECK(csv.num(i, "frame_s") > 0);
    CHECK(csv.num(i, "particles") > 0);
    CHECK(csv.num(i, "samples_per_pixel") ==
          csv.num(i, "level") * csv.num(i, "level") * csv.num(i, "repetitions"));
    CHECK(csv.num(i, "psnr_db") == Approx(20 * std::log10(255 / csv.num(i, "rmse"))).epsilon(1e-4));
  }
  // The error falls with each step of L (at R = 1) and of R (at every L). Each step at least doubles the
  // samples per pixel (4x for L 1 -> 2, 2 -> 4, R 1 -> 4, 4 -> 16), so the noise falls by >= 2x, and these
  // rows are far above the floor (the bias floor on spx is below 2.5, the smallest RMSE about 3.5): the
  // expected RMSE falls by more than 30 % per step; requiring only that it falls cannot fail by chance.
  for (const int level : {1, 2, 4}) {
    CHECK(csv.num(csv.at(level, 4), "rmse") < csv.num(csv.at(level, 1), "rmse"));
    CHECK(csv.num(csv.at(level, 16), "rmse") < csv.num(csv.at(level, 4), "rmse"));
  }
  CHECK(csv.num(csv.at(2, 1), "rmse") < csv.num(csv.at(1, 1), "rmse"));
  CHECK(csv.num(csv.at(4, 1), "rmse") < csv.num(csv.at(2, 1), "rmse"));
  // Particles grow as L^2 R (eq. 6), within the Poisson noise of the counts (tens of thousands: < 2 %).
  const double p11 = csv.num(csv.at(1, 1), "particles");
  CHECK(csv.num(csv.at(4, 16), "particles") == Approx(256 * p11).epsilon(0.02));

  for (const char* png : {"error_vs_time.png", "error_vs_samples.png"}) {
    INFO(png);
    REQUIRE(fs::exists(dir + "/" + png));
    const Image img = readPng(dir + "/" + png);
    CHECK(img.width == kPlotWidth);
    CHECK(img.height == kPlotHeight);
  }
  CHECK(fs::exists(dir + "/error_vs_time.gp"));

  SECTION("a second run reuses the cached reference and measures the same errors") {
    REQUIRE(run(args, dir, "second") == 0);
    CHECK(slurp(dir + "/second.out").find("reference: reused") != std::string::npos);
    const Csv again = readCsv(dir + "/bench.csv");
    REQUIRE(again.rows.size() == csv.rows.size());
    for (size_t i = 0; i < csv.rows.size(); ++i) CHECK(again.rows[i].at("rmse") == csv.rows[i].at("rmse"));
  }
}

TEST_CASE("the wall sweep in one process measures the poster against the reference on the tiles") {
  const std::string dir = fresh("wall");
  const std::string wall = dir + "/wall.json";
  std::ofstream(wall)
      << R"({"grid": {"columns": 2, "rows": 1, "tile_width": 64, "tile_height": 64, "bezel_x": 6,
    "bezel_y": 0}, "windows": {"mode": "none"}, "display_ranks": {"count": 2}, "poster": {"bezels": "keep"}})";
  REQUIRE(run("bench --data " + test::testData("spx.vtk") +
                  " --field scalars --levels 1,2 --repeats 1,4 --ranks 2 --threads 1 --no-plot --wall " +
                  wall + " --out " + dir,
              dir, "bench") == 0);
  const Csv csv = readCsv(dir + "/bench.csv");
  REQUIRE(csv.rows.size() == 4);
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    CHECK(csv.rows[i].at("mode") == "wall");
    CHECK(csv.num(i, "compute_ranks") == 2);
    CHECK(csv.num(i, "display_ranks") == 2);
    CHECK(csv.num(i, "bytes_sent") > 0);
    CHECK(csv.num(i, "active_subpixels") > 0);
    CHECK(csv.num(i, "generate_s") >= 0);
  }
  CHECK(csv.num(csv.at(2, 4), "rmse") < csv.num(csv.at(1, 1), "rmse"));
  checkEstimate(csv, "spx on a 2x1 wall");
  CHECK(fs::exists(dir + "/images/wall_L2_R4.png"));
}

TEST_CASE("bad options exit with status 2 and say what is wrong") {
  const std::string dir = fresh("bad-options");
  const std::string spx = " --data " + test::testData("spx.vtk") + " --out " + dir + "/o";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bench" + spx + " --levels 0,2",
       "option '--levels' expects a comma-separated list of integers in [1, 64]"},
      {"bench" + spx + " --levels 1,,2", "option '--levels' expects"},
      {"bench" + spx + " --levels 2,2", "lists 2 twice"},
      {"bench" + spx + " --repeats 1,x", "option '--repeats' expects"},
      {"bench" + spx + " --levels 64 --repeats 1000000", "samples per pixel"},
      {"bench" + spx + " --runs 0", "option '--runs' expects an integer in [1, 1000]"},
      {"bench --data " + test::testData("spx.vtk"), "option '--out DIR' is required"},
      {"bench" + spx + " --ranks 2", "option '--ranks' needs '--wall'"},
      {"bench" + spx + " --supersample 0", "option '--supersample' expects"},
      {"bench" + spx + " --field nope", "no field named 'nope'"},
      {"bench" + spx + " --wall " + test::sourcePath("wallconfig/examples/wall-2x2.json") + " --size 64x64",
       "'--size' is not used with '--wall'"},
      {"bench" + spx + " --model --ranks 0,2", "option '--ranks' expects"},
      {"bench" + spx + " --model", "--model needs at least one '--wall'"},
      {"bench" + spx + " --model --wall " + test::sourcePath("wallconfig/examples/wall-2x2.json") +
           " --wall " + test::sourcePath("wallconfig/examples/wall-2x2.json"),
       "are both named 'wall-2x2'"},
  };
  int k = 0;
  for (const auto& [args, message] : cases) {
    INFO(args);
    const std::string tag = "case" + std::to_string(k++);
    CHECK(run(args, dir, tag) == 2);
    const std::string err = slurp(dir + "/" + tag + ".err");
    INFO(err);
    CHECK(err.find(message) != std::string::npos);
  }
}

TEST_CASE("the performance model: counts that hold for any rank count, a fit, and its predictions") {
  const std::string dir = fresh("model");
  REQUIRE(run("generate --cells 4000 --parts 3 --out " + dir + "/air", dir, "generate") == 0);
  const std::string wall = dir + "/wall.json";
  std::ofstream(wall)
      << R"({"name": "w2x1", "grid": {"columns": 2, "rows": 1, "tile_width": 96, "tile_height": 64,
    "bezel_x": 8, "bezel_y": 0}, "windows": {"mode": "none"}, "display_ranks": {"count": 2}})";
  REQUIRE(run("bench --model --data " + dir + "/air/airflow.pvtu --field pressure --tf " +
                  test::sourcePath("examples/tf/pressure.json") + " --wall " + wall + " --wall " +
                  test::sourcePath("wallconfig/examples/wall-2x2.json") +
                  " --scale 4 --ranks 1,2,5 --levels 1,2 --runs 3 --out " + dir + "/model",
              dir, "model") == 0);
  for (const char* f : {"model_fit.txt", "model_runs.csv", "model_params.csv", "model_fit.png",
                        "model_extrapolation.png", "walls/wall-2x2-scale4.json"})
    CHECK(fs::exists(dir + "/model/" + f));
  // One fitted row per configuration (2 walls x 3 rank counts x 2 levels), each the median of 3 runs.
  const std::string fit = slurp(dir + "/model/model_fit.txt");
  INFO(fit);
  CHECK(fit.find("3 run(s): 36 frames") != std::string::npos);
  CHECK(fit.find("[12 configurations,") != std::string::npos);
  const Image img = readPng(dir + "/model/model_extrapolation.png");
  CHECK(img.width == kPlotWidth);
  CHECK(img.height == kPlotHeight);

  // Per (wall, L): the particles are the same for every compute-rank count (the image is), every encoded
  // sub-pixel is received once, and the received sub-pixels u(n) lie between u(1) (each sub-pixel active
  // in the whole image is active on at least one rank) and P (a rank sends at most one sub-pixel per
  // particle). These hold exactly; the command checks the first two as well.
  const Csv runs = readCsv(dir + "/model/model_runs.csv");
  std::map<std::string, std::map<int, std::array<double, 3>>> sums;  // wall/L -> n -> {P, sent, received}
  for (size_t i = 0; i < runs.rows.size(); ++i) {
    const auto& r = runs.rows[i];
    if (r.at("run") != "0") continue;
    auto& s = sums[r.at("wall") + " L=" + r.at("level")][int(runs.num(i, "compute_ranks"))];
    if (r.at("role") == "compute") s[0] += runs.num(i, "particles"), s[1] += runs.num(i, "active_subpixels");
    if (r.at("role") == "display") s[2] += runs.num(i, "active_subpixels");
  }
  REQUIRE(sums.size() == 4);
  for (const auto& [key, by_n] : sums) {
    INFO(key);
    REQUIRE(by_n.size() == 3);
    const auto& one = by_n.at(1);
    for (const auto& [n, s] : by_n) {
      INFO(n << " compute ranks");
      CHECK(s[0] == one[0]);
      CHECK(s[1] == s[2]);
      CHECK(s[2] >= one[2]);
      CHECK(s[2] <= s[0]);
    }
  }
  // The fitted per-unit costs are positive (a stage's time grows with its count) and the crossovers
  // are numbers (finite, or "inf" where the received sub-pixels reach P first).
  const Csv params = readCsv(dir + "/model/model_params.csv");
  std::map<std::string, double> p;
  for (size_t i = 0; i < params.rows.size(); ++i) p[params.rows[i].at("name")] = params.num(i, "value");
  for (const char* k : {"t_proj_s", "t_enc_s", "t_update_s", "t_res_s"}) {
    INFO(k);
    CHECK(p.at(k) > 0);
  }
  CHECK(p.at("w2x1.P") > 0);
  CHECK(p.at("wall-2x2.n_star") >= 1);
  // The fit explains the CPU time of whole frames: its form (per-cell, per-particle, per-sub-pixel and
  // per-pixel terms) must account for the work as L doubles the particles fourfold; 50 % is loose
  // (the measured scenes give 10-20 %) because this scene is tiny and a frame's fixed costs are noisy.
  CHECK(p.at("frame_work_nrms") < 0.5);
}
