// The distributed wall pipeline in one process (every rank a thread of an in-process communicator
// group), against the single-process render as the oracle: with counter-based random numbers and the
// order-independent depth test the comparison is exact, bit for bit (DESIGN.md section 2).
#include "display/wall_job.h"

#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <vector>

#include "support/catch.h"

#include "common/comm/local_job.h"
#include "common/datasets/airflow.h"
#include "common/model/image.h"
#include "common/model/subpixel_buffer.h"
#include "display/local_renderer.h"
#include "tests/support/image_checks.h"
#include "tests/support/test_paths.h"
#include "wallconfig/tile_layout.h"

using namespace tessera;

namespace {

struct Dataset {
  std::vector<Partition> parts;
  TransferFunction tf;
  Bounds bounds;
};

const Dataset& airflow() {
  static const Dataset d = [] {
    Dataset s;
    AirflowParams ap;
    ap.cells = 6000;
    ap.parts = 5;
    ap.cell_type = AirflowCellType::Mixed;
    double lo = INFINITY, hi = -INFINITY;
    for (int p = 0; p < ap.parts; ++p) {
      s.parts.push_back(makeAirflowPartition(ap, p, "pressure"));
      s.bounds.extend(s.parts.back().bounds());
      for (float v : s.parts.back().scalars) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
    }
    s.tf = TransferFunction::load(test::sourcePath("examples/tf/pressure.json"));
    s.tf.resolveRange(lo, hi);
    return s;
  }();
  return d;
}

WallJobSpec makeSpec(const std::string& wall_json, int level = 2, int reps = 2) {
  const Dataset& d = airflow();
  WallJobSpec spec;
  spec.wall = wall::parseWallConfig(wall_json, "test-wall.json");
  for (const auto& p : d.parts) spec.partition_cells.push_back(p.cellCount());
  spec.load_partition = [&d](uint32_t i, uint64_t first, uint64_t count, const std::string&) {
    return extractCells(d.parts[i], first, count);
  };
  SceneRequest& scene = spec.scene;
  scene.tf = TransferFunction::load(test::sourcePath("examples/tf/pressure.json"));  // the master resolves it
  scene.read.field = "pressure";
  const double aspect = double(spec.wall.canvas_width) / spec.wall.canvas_height;
  scene.camera = Camera::framing(d.bounds, aspect, 25, 15);
  scene.camera->near_dist = 1e-3 * d.bounds.diagonal();
  scene.dt = d.bounds.diagonal() / 60;
  scene.background = glm::dvec3(0.1, 0.1, 0.15);
  scene.level = level;
  scene.repetitions = reps;
  scene.seed = 11;
  spec.timeout_s = 60;
  return spec;
}

// One frame, writing the poster and (if given) the tiles.
void outputs(WallJobSpec& spec, const std::string& poster, const std::string& tiles = "") {
  spec.frames = std::make_shared<OrbitFrames>(spec.scene.framing, 1, 0.0, poster, tiles);
}

// Runs every rank of a job of `world` ranks as a thread; returns the master's report.
WallJobReport runInProcess(const WallJobSpec& spec, int world) {
  WallJobReport report;
  runLocalJob(world, [&](Communicator& comm, int r) {
    WallJobReport rep = runWallRank(comm, spec);
    if (r == 0) report = std::move(rep);
  });
  return report;
}

// The single-process oracle: the whole canvas rendered by renderPbvr with the same frame.
Image oracle(const WallJobSpec& spec) {
  const Dataset& d = airflow();
  const SceneRequest& scene = spec.scene;
  TransferFunction tf = d.tf;
  const View view(*scene.camera, spec.wall.canvas_width, spec.wall.canvas_height, d.bounds);
  PbvrOptions o;
  o.level = scene.level;
  o.repetitions = scene.repetitions;
  o.seed = scene.seed;
  o.dt = *scene.dt;
  o.threads = 2;
  return renderPbvr(d.parts, tf, view, *scene.background, o).image;
}

std::string tempDir(const std::string& name) {
  const std::string dir = test::binaryPath("test-output/" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

Image crop(const Image& img, const wall::PixelRect& r) {
  Image out(r.width, r.height);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) std::copy_n(img.pixel(r.x + x, r.y + y), 3, out.pixel(x, y));
  return out;
}

std::string grid(int cols, int rows, int w, int h, int bezel, int displays, const std::string& extra = "") {
  return R"({"grid": {"columns": )" + std::to_string(cols) + R"(, "rows": )" + std::to_string(rows) +
         R"(, "tile_width": )" + std::to_string(w) + R"(, "tile_height": )" + std::to_string(h) +
         R"(, "bezel_x": )" + std::to_string(bezel) + R"(, "bezel_y": )" + std::to_string(bezel) +
         R"(}, "windows": {"mode": "none"}, "display_ranks": {"count": )" + std::to_string(displays) +
         R"(, "assignment": "round-robin"})" + extra + "}";
}

}  // namespace

TEST_CASE("the poster is bit-identical to the single-process render for 1, 2, 3 and 5 compute ranks") {
  WallJobSpec spec = makeSpec(grid(1, 1, 160, 96, 0, 1));
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-1x1");
  for (int computes : {1, 2, 3, 5}) {
    INFO(computes << " compute ranks");
    const std::string path = dir + "/poster-" + std::to_string(computes) + ".png";
    outputs(spec, path);
    const WallJobReport report = runInProcess(spec, 2 + computes);
    const Image poster = readPng(path);
    CHECK(test::differingPixels(poster, expected) == 0);
    REQUIRE(report.frames.size() == 1);
    CHECK(report.frames[0].particles > 0);
    CHECK(int(report.frames[0].stats.size()) == 2 + computes);
  }
}

TEST_CASE("more repetitions than may be in flight: compute ranks wait for the display ranks, same bits") {
  // 2 display ranks, 3 compute ranks whose shares differ (one holds most of the lit cells), 9
  // repetitions: every compute rank waits for resolutions from repetition kRepetitionsInFlight on.
  WallJobSpec spec = makeSpec(grid(2, 1, 80, 96, 0, 2), 1, 9);
  spec.partition_map = {{0, 1, 2}, {3}, {4}};
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-flow");
  outputs(spec, dir + "/poster.png");
  const WallJobReport report = runInProcess(spec, 6);
  CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
  REQUIRE(report.frames.size() == 1);
  CHECK(report.frames[0].particles > 0);
}

TEST_CASE("different partition-to-rank tables give the same bits") {
  WallJobSpec spec = makeSpec(grid(2, 1, 80, 96, 0, 1));
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-maps");
  writePng(dir + "/expected.png", expected);
  for (const auto& map : std::vector<std::vector<std::vector<uint32_t>>>{
           {{0, 1, 2, 3, 4}, {}}, {{4}, {0, 1, 2, 3}}, {{1, 3}, {0, 2, 4}}}) {
    spec.partition_map = map;
    outputs(spec, dir + "/poster.png");
    runInProcess(spec, 4);
    CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
  }
}

TEST_CASE("walls of odd tile sizes without bezels assemble to the one-canvas image") {
  for (auto [cols, rows, w, h, displays] : std::vector<std::tuple<int, int, int, int, int>>{
           {2, 2, 81, 49, 2}, {3, 2, 53, 49, 3}, {3, 2, 53, 49, 1}}) {
    INFO(cols << "x" << rows << " tiles of " << w << "x" << h << ", " << displays << " display ranks");
    WallJobSpec spec = makeSpec(grid(cols, rows, w, h, 0, displays));
    const Image expected = oracle(spec);
    const std::string dir = tempDir("wall-odd");
    outputs(spec, dir + "/poster.png", dir + "/tiles");
    spec.stats_path = dir + "/stats.csv";
    runInProcess(spec, 1 + displays + 3);
    CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
    // Every tile PNG is the matching crop, and the statistics have one row per rank.
    const wall::TileLayout layout(spec.wall);
    for (int t = 0; t < layout.tileCount(); ++t) {
      char name[32];
      std::snprintf(name, sizeof name, "/tile_%03d.png", t);
      CHECK(test::differingPixels(readPng(dir + "/tiles" + name), crop(expected, layout.tileRectAt(t))) == 0);
    }
    std::ifstream csv(spec.stats_path);
    int lines = 0;
    for (std::string line; std::getline(csv, line);) ++lines;
    CHECK(lines == 1 + 1 + displays + 3);
  }
}

TEST_CASE("with bezels each tile equals the crop of the whole-canvas render, bezels are background") {
  WallJobSpec spec = makeSpec(grid(2, 2, 70, 44, 9, 2, R"(, "poster": {"bezels": "keep"})"));
  const Image canvas = oracle(spec);
  const std::string dir = tempDir("wall-bezels");
  outputs(spec, dir + "/poster.png", dir + "/tiles");
  runInProcess(spec, 5);
  const wall::TileLayout layout(spec.wall);
  const Image poster = readPng(dir + "/poster.png");
  REQUIRE(poster.width == canvas.width);
  REQUIRE(poster.height == canvas.height);
  const uint32_t bg = packRgb(*spec.scene.background);
  size_t bezel_pixels = 0;
  for (int y = 0; y < canvas.height; ++y)
    for (int x = 0; x < canvas.width; ++x) {
      const uint8_t* p = poster.pixel(x, y);
      if (layout.ownerIndex(x, y) >= 0) {
        REQUIRE(std::equal(p, p + 3, canvas.pixel(x, y)));
      } else {
        ++bezel_pixels;
        REQUIRE(p[0] == ((bg >> 16) & 0xff));
        REQUIRE(p[1] == ((bg >> 8) & 0xff));
        REQUIRE(p[2] == (bg & 0xff));
      }
    }
  CHECK(bezel_pixels == size_t(canvas.width) * canvas.height - size_t(layout.visibleArea()));
  // Cropped: the tiles joined edge to edge.
  spec.wall.poster_bezels = wall::PosterBezels::Crop;
  outputs(spec, dir + "/cropped.png");
  runInProcess(spec, 5);
  const Image cropped = readPng(dir + "/cropped.png");
  CHECK(cropped.width == 2 * 70);
  CHECK(cropped.height == 2 * 44);
  for (int t = 0; t < 4; ++t) {
    const wall::PixelRect r = layout.tileRectAt(t);
    const wall::PixelRect dest{(t % 2) * 70, (t / 2) * 44, 70, 44};
    CHECK(test::differingPixels(crop(cropped, dest), crop(canvas, r)) == 0);
  }
}

TEST_CASE("blank tiles are exactly background and display ranks that receive nothing still finish") {
  // A 4x1 wall zoomed so the data covers only the middle: the outer tiles get no particles at all.
  WallJobSpec spec = makeSpec(grid(4, 1, 60, 60, 0, 4));
  spec.scene.camera = Camera::framing(airflow().bounds, 1.0, 0, 0, 0.9);
  spec.scene.camera->near_dist = 1e-3 * airflow().bounds.diagonal();
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-blank");
  outputs(spec, dir + "/poster.png", dir);
  const WallJobReport report = runInProcess(spec, 1 + 4 + 2);
  CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
  const uint32_t bg = packRgb(*spec.scene.background);
  for (int t : {0, 3}) {
    const Image tile = readPng(dir + (t == 0 ? "/tile_000.png" : "/tile_003.png"));
    for (size_t i = 0; i < tile.rgb.size(); i += 3) {
      REQUIRE(tile.rgb[i] == ((bg >> 16) & 0xff));
      REQUIRE(tile.rgb[i + 2] == (bg & 0xff));
    }
  }
  // The display ranks of the blank tiles merged nothing.
  for (const FrameStats& s : report.frames.at(0).stats)
    if (s.role == RankRole::Display && (s.rank == 1 || s.rank == 4)) CHECK(s.active_subpixels == 0);
}

TEST_CASE("compute ranks flushing small buffers many times give the same bits") {
  WallJobSpec spec = makeSpec(grid(2, 2, 64, 48, 0, 2));
  const Image expected = oracle(spec);
  spec.compute_buffer_bytes = 1;  // flush after every cell
  spec.poster_strip_rows = 7;     // and many poster strips
  const std::string path = tempDir("wall-flush") + "/poster.png";
  outputs(spec, path);
  runInProcess(spec, 6);
  CHECK(test::differingPixels(readPng(path), expected) == 0);
}

TEST_CASE("an error on one rank ends every rank with that error") {
  WallJobSpec spec = makeSpec(grid(2, 1, 64, 48, 0, 1));
  spec.load_partition = [](uint32_t i, uint64_t first, uint64_t count, const std::string&) -> Partition {
    if (i == 3) throw InputError(FileLoc{"part_3.vtu", -1, 1234, ""}, "truncated appended data");
    return extractCells(airflow().parts[i], first, count);
  };
  spec.timeout_s = 20;
  outputs(spec, "");
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(runInProcess(spec, 5), Catch::Contains("part_3.vtu: byte 1234: truncated appended data"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 10);
}

TEST_CASE("fewer partitions than compute ranks: partitions split into cell ranges give the same bits") {
  WallJobSpec spec = makeSpec(grid(2, 1, 80, 60, 0, 1));
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-split");
  // Five partitions over 7 compute ranks: some are cut into ranges; every rank gets a share.
  outputs(spec, dir + "/poster.png");
  const WallJobReport report = runInProcess(spec, 2 + 7);
  CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
  for (const FrameStats& s : report.frames.at(0).stats)
    if (s.role == RankRole::Compute) CHECK(s.particles > 0);
}

TEST_CASE("compute ranks with 1, 2 and 3 worker threads give the same bits") {
  WallJobSpec spec = makeSpec(grid(2, 1, 80, 60, 0, 1));
  const Image expected = oracle(spec);
  const std::string dir = tempDir("wall-threads");
  for (int threads : {1, 2, 3}) {
    INFO(threads << " threads per compute rank");
    spec.threads = threads;
    outputs(spec, dir + "/poster.png");
    runInProcess(spec, 4);
    CHECK(test::differingPixels(readPng(dir + "/poster.png"), expected) == 0);
  }
}

TEST_CASE(
    "an orbit renders every frame with data loaded once; frame k is the one-frame render at its azimuth") {
  WallJobSpec spec = makeSpec(grid(2, 2, 60, 40, 0, 2));
  spec.scene.camera.reset();  // the framing camera
  spec.scene.framing = Framing{10, 20, 1.0, false};
  int loads = 0;
  uint64_t cells_loaded = 0;
  std::mutex mutex;
  const auto load = spec.load_partition;
  spec.load_partition = [&](uint32_t i, uint64_t first, uint64_t count, const std::string& field) {
    Partition p = load(i, first, count, field);
    std::lock_guard lock(mutex);
    ++loads;
    cells_loaded += p.cellCount();
    return p;
  };
  const std::string dir = tempDir("wall-orbit");
  spec.frames = std::make_shared<OrbitFrames>(spec.scene.framing, 3, 90.0, dir + "/p%d.png", "");
  const WallJobReport report = runInProcess(spec, 1 + 2 + 2);
  // Every cell loaded once, for all three frames.
  uint64_t cells = 0;
  for (const Partition& p : airflow().parts) cells += p.cellCount();
  CHECK(cells_loaded == cells);
  CHECK(loads >= int(airflow().parts.size()));
  REQUIRE(report.frames.size() == 3);
  for (int k = 0; k < 3; ++k) {
    INFO("frame " << k);
    const FrameReport& f = report.frames[size_t(k)];
    CHECK(f.frame_id == uint64_t(k));
    CHECK(f.stats.size() == 5);
    for (const FrameStats& s : f.stats) CHECK(s.frame_id == uint64_t(k));
    // The single-process oracle with the framing camera of this frame's azimuth.
    WallJobSpec one = spec;
    one.scene.camera = Camera::framing(airflow().bounds, 120.0 / 80.0, 10 + 30.0 * k, 20);
    one.scene.camera->near_dist = f.camera.near_dist;
    CHECK(one.scene.camera->eye == f.camera.eye);
    CHECK(test::differingPixels(readPng(dir + "/p" + std::to_string(k) + ".png"), oracle(one)) == 0);
  }
}

namespace {

// A source of prepared frame requests (what the live service sends when it refines a view).
class ListFrames final : public FrameSource {
 public:
  explicit ListFrames(std::vector<FrameRequest> frames) : frames_(std::move(frames)) {}
  bool done() const override { return next_ >= frames_.size(); }
  std::optional<FrameRequest> next(uint64_t id) override {
    CHECK(id == next_);  // frames are numbered in order
    return frames_[next_++];
  }
  void finished(const FrameReport& r) override { reports.push_back(r); }
  std::vector<FrameReport> reports;

 private:
  std::vector<FrameRequest> frames_;
  size_t next_ = 0;
};

}  // namespace

TEST_CASE("progressive refinement: repetitions added frame by frame equal one frame of them all") {
  WallJobSpec spec = makeSpec(grid(2, 1, 70, 50, 0, 1), 2, 7);
  const Image expected = oracle(spec);  // L = 2, R = 7 in one go
  const std::string dir = tempDir("wall-refine");
  auto step = [](int first, int count, bool accumulate, const std::string& poster) {
    FrameRequest r;
    r.first_repetition = first;
    r.repetitions = count;
    r.accumulate = accumulate;
    r.poster_path = poster;
    return r;
  };
  // Repetitions 0 | 1 | 2-3 | 4-6, then a frame of no repetitions that only writes the poster again.
  auto frames = std::make_shared<ListFrames>(std::vector<FrameRequest>{
      step(0, 1, false, dir + "/r1.png"), step(1, 1, true, ""), step(2, 2, true, ""),
      step(4, 3, true, dir + "/r7.png"), step(7, 0, true, dir + "/again.png")});
  spec.frames = frames;
  runInProcess(spec, 1 + 1 + 3);
  CHECK(test::differingPixels(readPng(dir + "/r7.png"), expected) == 0);
  CHECK(test::differingPixels(readPng(dir + "/again.png"), expected) == 0);
  CHECK(test::differingPixels(readPng(dir + "/r1.png"), expected) > 0);  // one repetition is noisier
  REQUIRE(frames->reports.size() == 5);
  CHECK(frames->reports[3].first_repetition == 4);
  CHECK(frames->reports[3].repetitions == 3);
  CHECK(frames->reports[4].particles == 0);
}

TEST_CASE("the compute ranks' cell cache changes no bit across frames: off, on, and for a few cells only") {
  // An orbit whose third frame switches to the spike TF (the summaries must be dropped) and whose
  // fourth switches back; two repetitions per frame (the frame plan) and one.
  auto request = [](double azimuth, int repetitions, bool spike, const std::string& poster) {
    FrameRequest r;
    r.framing = Framing{azimuth, 20, 1.0, false};
    r.repetitions = repetitions;
    if (spike) r.tf = TransferFunction::preset("spike");
    r.poster_path = poster;
    return r;
  };
  const std::string dir = tempDir("wall-cache");
  std::vector<Image> reference;
  for (const size_t budget : {size_t(0), size_t(500) * sizeof(CellSummary), kDefaultCacheBytes}) {
    INFO("cache budget " << budget << " bytes");
    WallJobSpec spec = makeSpec(grid(2, 1, 70, 50, 0, 1));
    spec.scene.camera.reset();  // the frames' framing camera
    spec.cache_bytes = budget;
    const std::string p = dir + "/" + std::to_string(budget) + "-";
    spec.frames = std::make_shared<ListFrames>(
        std::vector<FrameRequest>{request(10, 2, false, p + "0.png"), request(50, 1, false, p + "1.png"),
                                  request(90, 2, true, p + "2.png"), request(130, 1, false, p + "3.png")});
    runInProcess(spec, 1 + 1 + 2);
    for (int k = 0; k < 4; ++k) {
      INFO("frame " << k);
      const Image poster = readPng(p + std::to_string(k) + ".png");
      if (budget == 0) {
        reference.push_back(poster);
        continue;
      }
      CHECK(test::differingPixels(poster, reference[size_t(k)]) == 0);
    }
  }
  // Not trivially equal: the frames differ from each other.
  CHECK(test::differingPixels(reference[0], reference[1]) > 0);
  CHECK(test::differingPixels(reference[1], reference[2]) > 0);
}

TEST_CASE("a frame may switch the field: compute ranks reload and the TF follows the new range") {
  WallJobSpec spec = makeSpec(grid(2, 1, 70, 50, 0, 1));
  AirflowParams ap;
  ap.cells = 6000;
  ap.parts = 5;
  ap.cell_type = AirflowCellType::Mixed;
  spec.load_partition = [ap](uint32_t i, uint64_t first, uint64_t count, const std::string& field) {
    return extractCells(makeAirflowPartition(ap, int(i), field), first, count);
  };
  const std::string dir = tempDir("wall-field");
  FrameRequest pressure, velocity;
  pressure.poster_path = dir + "/pressure.png";
  velocity.field = "velocity";
  velocity.poster_path = dir + "/velocity.png";
  spec.frames = std::make_shared<ListFrames>(std::vector<FrameRequest>{pressure, velocity});
  const WallJobReport report = runInProcess(spec, 4);
  REQUIRE(report.frames.size() == 2);
  CHECK(report.frames[1].field == "velocity");
  // The oracle of the velocity frame: the same scene with the velocity field's data and range.
  std::vector<Partition> parts;
  double lo = INFINITY, hi = -INFINITY;
  for (int p = 0; p < ap.parts; ++p) {
    parts.push_back(makeAirflowPartition(ap, p, "velocity"));
    for (float v : parts.back().scalars) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  }
  TransferFunction tf = spec.scene.tf;
  tf.resolveRange(lo, hi);
  const View view(*spec.scene.camera, spec.wall.canvas_width, spec.wall.canvas_height, airflow().bounds);
  PbvrOptions o;
  o.level = spec.scene.level;
  o.repetitions = spec.scene.repetitions;
  o.seed = spec.scene.seed;
  o.dt = *spec.scene.dt;
  const Image expected = renderPbvr(parts, tf, view, *spec.scene.background, o).image;
  CHECK(test::differingPixels(readPng(dir + "/velocity.png"), expected) == 0);
  CHECK(test::differingPixels(readPng(dir + "/pressure.png"), oracle(spec)) == 0);
}

TEST_CASE("the master's preview is the whole canvas box-filtered, every tile in place") {
  WallJobSpec spec = makeSpec(grid(2, 2, 60, 40, 0, 2));
  const Image full = oracle(spec);
  FrameRequest r;
  r.preview_scale = 0.5;
  auto frames = std::make_shared<ListFrames>(std::vector<FrameRequest>{r});
  spec.frames = frames;
  runInProcess(spec, 5);
  REQUIRE(frames->reports.size() == 1);
  REQUIRE(frames->reports[0].preview);
  const Image& preview = *frames->reports[0].preview;
  REQUIRE(preview.width == 60);
  REQUIRE(preview.height == 40);
  // Tiles of even size at scale 1/2: every preview pixel is the rounded mean of a 2 x 2 block.
  Image expected(60, 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 60; ++x)
      for (int c = 0; c < 3; ++c) {
        const int sum = full.pixel(2 * x, 2 * y)[c] + full.pixel(2 * x + 1, 2 * y)[c] +
                        full.pixel(2 * x, 2 * y + 1)[c] + full.pixel(2 * x + 1, 2 * y + 1)[c];
        expected.pixel(x, y)[c] = uint8_t((sum + 2) / 4);
      }
  CHECK(test::differingPixels(preview, expected) == 0);
}
