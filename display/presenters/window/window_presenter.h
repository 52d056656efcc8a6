// The TilePresenter that shows a display rank's tiles in SDL2 windows placed by the wall configuration.
#pragma once

#include <memory>
#include <vector>

#include "display/presenters/tile_presenter.h"
#include "display/presenters/window/tile_window.h"
#include "wallconfig/wall_config.h"

namespace tessera {

class WindowPresenter : public TilePresenter {
 public:
  // Opens one window per tile owned by `display_index` (nothing if the config's windows are "none").
  WindowPresenter(const wall::WallConfig& config, int display_index);
  void upload(int tile, const Image& image) override;
  void present() override;
  // Keeps the windows on screen for `seconds` (handling events), or until one is closed / Escape.
  void hold(double seconds) override;
  std::vector<UiKey> pollKeys() override;

 private:
  VideoSession video_;
  std::vector<TileWindow> windows_;
  std::vector<UiKey> keys_;
};

// Whether windows can be opened here: an X display or an SDL video driver is configured.
bool displayAvailable();

}  // namespace tessera
