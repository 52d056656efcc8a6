// The window presenter: one SDL2 window per tile, placed and sized by the wall configuration. Drawing
// (upload) and the swap (present) are separate calls so that a display rank can draw every tile, wait
// at the master's swap barrier, and then swap all of them together (frame lock).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <vector>

#include "common/model/image.h"
#include "common/protocol/control_messages.h"
#include "wallconfig/window_layout.h"

struct SDL_Window;
struct SDL_Renderer;
struct SDL_Texture;

namespace tessera {

// SDL's video subsystem for the lifetime of the object; TileWindows need one alive. Throws RuntimeError
// with SDL's message when there is no display to open windows on (no DISPLAY and no SDL_VIDEODRIVER,
// for instance). SDL's own SIGINT/SIGTERM handlers are disabled, so Ctrl-C and mpirun still end a
// rank that is busy outside the event loop.
class VideoSession {
 public:
  VideoSession();
  VideoSession(const VideoSession&) = delete;
  VideoSession& operator=(const VideoSession&) = delete;
  ~VideoSession();
};

class TileWindow {
 public:
  // Windowed: a decorated window whose client area is at (x, y); borderless: the same undecorated;
  // fullscreen: a desktop-fullscreen window covering SDL display `placement.display` (x, y, width and
  // height are then ignored). Throws RuntimeError naming the tile when the display index is out of
  // range, the mode is "none", no VideoSession is alive, or SDL fails.
  TileWindow(const wall::WindowPlacement& placement, const std::string& title);
  TileWindow(const TileWindow&) = delete;
  TileWindow& operator=(const TileWindow&) = delete;
  TileWindow(TileWindow&&) noexcept;
  TileWindow& operator=(TileWindow&&) noexcept;
  ~TileWindow();

  // Copies the tile image (the tile's pixel size, which may differ from the window size) into a
  // streaming texture and draws it scaled to the whole window with nearest-pixel sampling, into the
  // back buffer: nothing is visible until present().
  void upload(const Image& tile_image);
  // Swaps the back buffer to the screen (SDL_RenderPresent). If nothing was drawn since the last
  // present, the last uploaded image is drawn again first, since SDL leaves the back buffer undefined.
  void present();

  uint32_t sdlWindowId() const;
  wall::TileId tile() const { return tile_; }

 private:
  struct SdlDeleter {
    void operator()(SDL_Window* w) const;
    void operator()(SDL_Renderer* r) const;
    void operator()(SDL_Texture* t) const;
  };
  void draw();

  wall::TileId tile_;
  // Declared window first: members are destroyed in reverse order, texture and renderer before it.
  std::unique_ptr<SDL_Window, SdlDeleter> window_;
  std::unique_ptr<SDL_Renderer, SdlDeleter> renderer_;
  std::unique_ptr<SDL_Texture, SdlDeleter> texture_;
  int texture_width_ = 0, texture_height_ = 0;
  bool drawn_since_present_ = false;
};

// The live service's key for an SDL keycode, if it is one (docs/CONTROL.md lists them).
std::optional<UiKey> uiKeyOf(int sdl_keycode);

// Polls and handles all pending SDL events; returns the live service's keys pressed in any window
// (closing a window, Escape and q are UiKey::Quit; docs/CONTROL.md lists the keys).
std::vector<UiKey> pollWindowKeys();

}  // namespace tessera
