// Where a display rank shows its tiles: windows (tile_window.h), or nothing. Uploading and presenting
// are separate so that every tile of the wall swaps at the same instant, after the master's barrier.
#pragma once

#include <vector>

#include "common/model/image.h"
#include "common/protocol/control_messages.h"

namespace tessera {

class TilePresenter {
 public:
  virtual ~TilePresenter() = default;
  // Prepares tile `tile`'s image for the next swap (the image has the tile's pixel size).
  virtual void upload(int tile, const Image& image) = 0;
  // Shows everything uploaded since the last swap.
  virtual void present() = 0;
  // After the last frame: keeps showing it for `seconds` (or until the user closes it).
  virtual void hold(double seconds) = 0;
  // Handles the windows' pending events (so they stay responsive between frames); returns the keys
  // pressed since the last call (closing a window is UiKey::Quit).
  virtual std::vector<UiKey> pollKeys() { return {}; }
};

}  // namespace tessera
