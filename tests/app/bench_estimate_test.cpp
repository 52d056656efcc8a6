// The reference-free error estimate (the repetitions' spread) against the RMSE measured against the
// reference by `tessera bench`, on the bench scenes (spx, squareBend, the synthetic airflow set): within
// a factor of 1.5 wherever the bias floor is below half the error, and estimate^2 + floor^2 = RMSE^2.
#include <string>
#include <vector>

#include "tests/support/catch.h"

#include "tests/app/bench_test_support.h"
#include "tests/support/test_paths.h"

using namespace tessera;
using namespace tessera::bench_test;

TEST_CASE("the error estimate agrees with the measured RMSE where the bias floor is below half the error") {
  struct BenchScene {
    std::string name, data, field, tf, size, levels;
  };
  const std::string air = fresh("airflow-data");
  REQUIRE(run("generate --cells 20000 --parts 4 --out " + air, air, "generate") == 0);
  const std::vector<BenchScene> scenes = {
      {"spx", test::testData("spx.vtk"), "scalars", "default", "128x128", "1,2,4"},
      {"squareBend", test::testData("squareBend"), "p", "default", "128x96", "1,2"},
      {"airflow", air + "/airflow.pvtu", "pressure", test::sourcePath("examples/tf/pressure.json"), "128x64",
       "1,2"},
  };
  for (const BenchScene& s : scenes) {
    INFO(s.name);
    const std::string dir = fresh("estimate-" + s.name);
    REQUIRE(run(sweepArgs(s.data, s.field, s.tf, s.size, s.levels, "1,4,16", dir) + " --no-plot", dir,
                "bench") == 0);
    const Csv csv = readCsv(dir + "/bench.csv");
    // Every row with R >= 2 of these sweeps is noise-dominated; at least the R = 4 rows must be checked.
    CHECK(checkEstimate(csv, s.name) >= int(csv.rows.size()) / 3);
  }
}
