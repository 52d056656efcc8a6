#include "display/presenters/window/window_presenter.h"

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "wallconfig/tile_layout.h"
#include "wallconfig/window_layout.h"

namespace tessera {

bool displayAvailable() {
  const char* display = std::getenv("DISPLAY");
  const char* driver = std::getenv("SDL_VIDEODRIVER");
  return (display && *display) || (driver && *driver);
}

WindowPresenter::WindowPresenter(const wall::WallConfig& config, int display_index) {
  const wall::TileLayout layout(config);
  for (const wall::WindowPlacement& p : wall::windowPlacements(config, layout))
    if (p.owner.value == display_index)
      windows_.emplace_back(p, "tessera tile " + std::to_string(p.tile.value) +
                                   (config.name.empty() ? "" : " - " + config.name));
}

void WindowPresenter::upload(int tile, const Image& image) {
  for (TileWindow& w : windows_)
    if (w.tile().value == tile) w.upload(image);
}

void WindowPresenter::present() {
  for (TileWindow& w : windows_) w.present();
  // Keys pressed during a frame are kept for the next pollKeys().
  for (UiKey k : pollWindowKeys()) keys_.push_back(k);
}

std::vector<UiKey> WindowPresenter::pollKeys() {
  std::vector<UiKey> keys = std::move(keys_);
  keys_.clear();
  for (UiKey k : pollWindowKeys()) keys.push_back(k);
  return keys;
}

void WindowPresenter::hold(double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    for (UiKey k : pollKeys())
      if (k == UiKey::Quit) return;
    for (TileWindow& w : windows_) w.present();
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
}

}  // namespace tessera
