// The live service's control window on the master: a preview of the whole canvas (the display ranks'
// scaled tiles) with a heads-up display, and the mouse and keys that drive the service (trackball
// rotate with the left button, pan with the right or middle one, zoom with the wheel; the keys of
// UiKey). The HUD's text is drawn with SDL_ttf and the DejaVu Sans font (fonts-dejavu-core).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "display/live/control_surface.h"
#include "display/presenters/window/tile_window.h"

struct SDL_Window;
struct SDL_Renderer;
struct SDL_Texture;
typedef struct _TTF_Font TTF_Font;

namespace tessera {

class ControlWindow final : public ControlSurface {
 public:
  // A window of width x height pixels (the preview's size; the HUD is drawn over its top-left corner),
  // at desktop position (x, y) if given. Throws RuntimeError when no window can be opened (no display)
  // or the font cannot be loaded.
  ControlWindow(int width, int height, const std::string& title,
                std::optional<std::pair<int, int>> position = {});
  uint32_t sdlWindowId() const;
  ~ControlWindow() override;
  ControlWindow(const ControlWindow&) = delete;
  ControlWindow& operator=(const ControlWindow&) = delete;

  void show(const Image& preview, const std::vector<std::string>& hud) override;
  void poll(std::vector<UiKey>& keys, PointerInput& pointer) override;

 private:
  struct Sdl;
  VideoSession video_;
  std::unique_ptr<Sdl> sdl_;
  int width_, height_;
};

}  // namespace tessera
