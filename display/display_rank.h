// The display role of the wall pipeline (docs/PROTOCOL.md): frame after frame, until the master's quit,
// depth-merge the tile data of this rank's tiles (the direct send, compositing/direct_send.h), resolve
// the tiles, report to the master, swap on its barrier, present (windows, tile PNGs) and answer the
// poster's strip requests. Windows are opened once and kept for every frame.
#pragma once

#include <functional>
#include <memory>

#include "common/comm/communicator.h"
#include "display/presenters/tile_presenter.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/wall_config.h"

namespace tessera {

struct DisplayRankSpec {
  const wall::WallConfig* wall = nullptr;
  const wall::RankLayout* ranks = nullptr;
  int display_index = 0;
  // How to show the tiles (null: no windows). Called once, on this rank's thread.
  std::function<std::unique_ptr<TilePresenter>(int display_index)> make_presenter;
  double hold_s = 0;           // keep the windows up this long after the last frame
  double timeout_s = 1800;     // longest wait for any message within a frame
  double frame_wait_s = 1800;  // longest wait for the next frame (infinite for the live service)
};

void runDisplayRank(Communicator& comm, const DisplayRankSpec& spec);

}  // namespace tessera
