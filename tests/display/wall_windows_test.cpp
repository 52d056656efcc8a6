// The wall pipeline with windows on a real X screen (Xvfb in CTest): every tile's window, placed by the
// wall configuration, shows exactly that tile's PNG, and together they show one seamless image.
#include "support/catch.h"

#include <cmath>
#include <exception>
#include <filesystem>

#include "common/comm/local_job.h"
#include "common/datasets/airflow.h"
#include "common/model/image.h"
#include "display/presenters/window/window_presenter.h"
#include "display/wall_job.h"
#include "tests/support/image_checks.h"
#include "tests/support/test_paths.h"
#include "tests/support/x_screen.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/window_layout.h"

using namespace tessera;

namespace {

[[maybe_unused]] const bool x_connected_at_start = test::XScreen::get().open();

}  // namespace

TEST_CASE("the tile windows stay open over an orbit and show exactly the last frame's tiles") {
  REQUIRE(test::XScreen::get().open());
  AirflowParams ap;
  ap.cells = 4000;
  ap.parts = 3;
  std::vector<Partition> parts;
  for (int p = 0; p < ap.parts; ++p) parts.push_back(makeAirflowPartition(ap, p, "velocity"));

  WallJobSpec spec;
  // Two rows of two tiles with mullions, one display rank owning all four (windows belong to one thread).
  spec.wall =
      wall::parseWallConfig(R"({"grid": {"columns": 2, "rows": 2, "tile_width": 150, "tile_height": 90,
      "bezel_x": 12, "bezel_y": 8}, "windows": {"mode": "windowed", "scale": 1}, "display_ranks": {"count": 1}})",
                            "windows-test.json");
  for (const auto& p : parts) spec.partition_cells.push_back(p.cellCount());
  spec.load_partition = [&parts](uint32_t i, uint64_t first, uint64_t count, const std::string&) {
    return extractCells(parts[i], first, count);
  };
  spec.scene.tf = TransferFunction::preset("default");
  spec.scene.read.field = "velocity";
  spec.scene.framing.azimuth_deg = 30;
  spec.scene.framing.elevation_deg = 20;
  spec.scene.level = 2;
  spec.scene.background = glm::dvec3(0.2, 0.1, 0.1);
  spec.timeout_s = 60;
  const std::string dir = test::binaryPath("test-output/wall-windows");
  std::filesystem::remove_all(dir);
  // Two frames of an orbit: the windows are opened once and show the second frame at the end.
  spec.frames = std::make_shared<OrbitFrames>(spec.scene.framing, 2, 40.0, "", dir + "/%04d");
  spec.hold_s = 3;  // the windows stay up while the screen is read
  spec.make_presenter = [&spec](int display) -> std::unique_ptr<TilePresenter> {
    return std::make_unique<WindowPresenter>(spec.wall, display);
  };

  std::vector<Image> seen;
  const wall::TileLayout layout(spec.wall);
  const auto placements = wall::windowPlacements(spec.wall, layout);
  REQUIRE(placements.size() == 4);
  runLocalJob(4, [&](Communicator& comm, int r) {
    runWallRank(comm, spec);
    // The master returns after every display rank presented and reported: the windows are up (the
    // display rank holds them), so the screen shows the frame now.
    if (r == 0)
      for (const auto& p : placements) seen.push_back(test::XScreen::get().grab(p.x, p.y, p.width, p.height));
  });
  REQUIRE(seen.size() == 4);
  for (int t = 0; t < 4; ++t) {
    INFO("tile " << t << " at (" << placements[size_t(t)].x << ", " << placements[size_t(t)].y << ")");
    char name[32];
    std::snprintf(name, sizeof name, "/tile_%03d.png", t);
    const Image tile = readPng(dir + "/0001" + name);
    CHECK(test::differingPixels(tile, readPng(dir + "/0000" + name)) > 0);  // the camera moved
    const size_t differing = test::differingPixels(seen[size_t(t)], tile);
    if (differing) writePng(dir + "/seen_" + std::to_string(t) + ".png", seen[size_t(t)]);
    CHECK(differing == 0);
  }
  // Not blank: the frame has content in some tile.
  size_t non_background = 0;
  for (const Image& img : seen)
    for (size_t i = 0; i < img.rgb.size(); i += 3) non_background += img.rgb[i] != 51 || img.rgb[i + 1] != 26;
  CHECK(non_background > 100);
}
