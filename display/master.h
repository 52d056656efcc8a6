// The master role of the wall pipeline (rank 0, docs/PROTOCOL.md). It owns the frame loop: it learns
// what the compute ranks loaded, then for every frame of its FrameSource resolves the scene (the scene
// rules of common/scene), sends the frame spec to every rank, releases the swap barrier once every
// display rank has resolved its tiles, gathers every rank's statistics, assembles the poster, and at
// the end sends the quit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/comm/communicator.h"
#include "common/model/camera.h"
#include "common/protocol/control_messages.h"
#include "common/scene/scene.h"
#include "display/frame_source.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/wall_config.h"

namespace tessera {

struct MasterSpec {
  const wall::WallConfig* wall = nullptr;
  const wall::RankLayout* ranks = nullptr;
  const SceneRequest* scene = nullptr;
  FrameSource* frames = nullptr;
  std::string stats_path;     // empty: no CSV
  int poster_strip_rows = 0;  // 0: as many rows as fit in 64 MB
  double timeout_s = 1800;
  bool keep_reports = true;  // false for a service that runs for hours: reports go only to the source
  bool progress_bar = true;  // on the terminal (standard error, when it is one)
};

// What the master knows at the end (for the command line and tests).
struct WallJobReport {
  std::vector<FrameReport> frames;
  double load_seconds = 0;  // until every compute rank had loaded its share
  double seconds = 0;       // the whole run
};

WallJobReport runMaster(Communicator& comm, const MasterSpec& spec);

}  // namespace tessera
