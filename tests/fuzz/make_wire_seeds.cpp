// Writes valid wire messages as seeds for the protocol fuzz targets (corpus/fuzz_frame_spec/,
// corpus/fuzz_tile_runs/, corpus/fuzz_control_messages/), from the encoders themselves, so a fuzzer
// starts from messages the decoders accept. Usage: make_wire_seeds <corpus dir>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/frame_spec.h"
#include "common/protocol/tile_runs.h"

using namespace tessera;
namespace fs = std::filesystem;

namespace {
void save(const fs::path& dir, const std::string& name, const std::vector<uint8_t>& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_wire_seeds <corpus dir>\n");
    return 2;
  }
  const fs::path corpus = argv[1];

  FrameSpec spec;
  spec.frame_id = 7;
  spec.camera.eye = {0.5, 2, 9};
  spec.field = "pressure";
  spec.level = 3;
  spec.repetitions = 2;
  spec.tf = TransferFunction::preset("default");
  spec.tf.resolveRange(-1, 4);
  spec.tiles_dir = "out/tiles";
  spec.preview_scale = 0.25;
  save(corpus / "fuzz_frame_spec", "frame", encodeFrameSpec(spec));
  spec.tf.background = glm::dvec3(0.1, 0.2, 0.3);
  spec.accumulate = true;
  spec.repetitions = 0;
  spec.first_repetition = 2;
  spec.camera.orthographic = true;
  save(corpus / "fuzz_frame_spec", "accumulate_ortho_background", encodeFrameSpec(spec));
  FrameSpec quit;
  quit.quit = true;
  quit.frame_id = 8;
  save(corpus / "fuzz_frame_spec", "quit", encodeFrameSpec(quit));

  // Tile runs: a short row segment, a checkerboard (runs of length 1), a full block and rows that end
  // at the tile's right edge, in a 40 x 20 buffer (the fuzz target's size for tile 39, repetition 19).
  SubpixelBuffer buffer(0, 0, 40, 20);
  for (int x = 2; x < 9; ++x) buffer.splat(x, 1, 0.25f + 0.01f * float(x), 0x102030u + uint32_t(x));
  for (int y = 4; y < 8; ++y)
    for (int x = 0; x < 40; ++x)
      if ((x + y) % 2 == 0) buffer.splat(x, y, 1.5f, 0xff0000);
  for (int y = 10; y < 20; ++y)
    for (int x = 30; x < 40; ++x) buffer.splat(x, y, 0.75f, 0x00ff00);
  int n = 0;
  for (const auto& m : encodeTileRuns(buffer, 3, 19, 39))
    save(corpus / "fuzz_tile_runs", "runs" + std::to_string(n++), m);
  n = 0;
  for (const auto& m : encodeTileRuns(buffer, 3, 19, 39, 16))
    save(corpus / "fuzz_tile_runs", "split" + std::to_string(n++), m);

  const fs::path control = corpus / "fuzz_control_messages";
  save(control, "end_of_repetition", EndOfRepetition{5, 1, 3, 123456}.encode());
  save(control, "repetition_resolved", RepetitionResolved{5, 2}.encode());
  save(control, "tile_done", TileDone{5, 2, 4}.encode());
  save(control, "swap", Swap{5}.encode());
  FrameStats stats;
  stats.frame_id = 5;
  stats.rank = 4;
  stats.role = RankRole::Display;
  stats.seconds.composite = 0.5;
  stats.presented_at = 1700000000.25;
  save(control, "frame_stats", stats.encode());
  save(control, "poster_request", PosterRequest{5, 16, 48}.encode());
  save(control, "poster_request_end", PosterRequest::end(5).encode());
  PosterRows rows;
  rows.frame_id = 5;
  rows.tile = 1;
  rows.x = 640;
  rows.y0 = 16;
  rows.width = 4;
  rows.rows = 2;
  rows.rgb.assign(4 * 2 * 3, 200);
  save(control, "poster_rows", rows.encode());
  rows.preview = true;
  save(control, "preview_rows", rows.encode());
  save(control, "key_press", KeyPress{UiKey::NextTf}.encode());
  save(control, "data_request", DataRequest{"velocity"}.encode());
  DataSummary summary;
  summary.rank = 3;
  summary.cells = 1000;
  summary.partitions = 2;
  summary.hi[0] = summary.hi[1] = summary.hi[2] = 1;
  summary.smax = 2.5;
  save(control, "data_summary", summary.encode());
  return 0;
}
