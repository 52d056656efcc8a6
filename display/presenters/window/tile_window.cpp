// SDL2 tile windows. The renderer is whatever SDL picks first (a GPU one when there is a GPU), falling
// back to the software renderer, so the same code runs on a wall's hosts and under Xvfb in tests.
#include "display/presenters/window/tile_window.h"

#include <cstdlib>
#include <optional>

#include <SDL.h>

#include "common/base/error.h"

namespace tessera {
namespace {

std::string tileName(wall::TileId tile) {
  return "tile " + std::to_string(tile.value);
}

[[noreturn]] void throwSdl(const std::string& what) {
  throw RuntimeError(what + ": " + SDL_GetError());
}

// Hints are read when the affected object is created, so they are set before SDL_Init and before every
// window (another part of the program may have changed them in between).
void setPresentationHints() {
  // A tile image scaled to its window must keep its pixels: nearest, never blurred.
  SDL_SetHint(SDL_HINT_RENDER_SCALE_QUALITY, "0");
  // A wall has many fullscreen windows on one host; by default SDL minimizes a fullscreen window when
  // another one takes the focus.
  SDL_SetHint(SDL_HINT_VIDEO_MINIMIZE_ON_FOCUS_LOSS, "0");
}

}  // namespace

VideoSession::VideoSession() {
  // SDL would turn SIGINT/SIGTERM into an SDL_QUIT event, which a rank blocked in MPI never polls.
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  setPresentationHints();
  const char* requested_driver = std::getenv("SDL_VIDEODRIVER");
  const std::string no_display_hint =
      !std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY") && !requested_driver
          ? " (DISPLAY is not set: run on a desktop or under xvfb-run, set SDL_VIDEODRIVER, or use "
            "windows mode \"none\" with PNG output)"
          : "";
  if (SDL_InitSubSystem(SDL_INIT_VIDEO) != 0)
    throw RuntimeError(std::string("cannot open windows: SDL video initialisation failed: ") +
                       SDL_GetError() + no_display_hint);
  // Without a display SDL 2.26 quietly falls back to its "offscreen" driver: windows would open, show
  // nothing, and the wall would look dead. Only an explicit SDL_VIDEODRIVER may ask for that.
  const std::string driver = SDL_GetCurrentVideoDriver() ? SDL_GetCurrentVideoDriver() : "";
  const bool invisible = driver == "offscreen" || driver == "dummy";
  if (invisible && !(requested_driver && SDL_strcasecmp(requested_driver, driver.c_str()) == 0)) {
    SDL_QuitSubSystem(SDL_INIT_VIDEO);
    throw RuntimeError("cannot open windows: SDL found no display and fell back to its \"" + driver +
                       "\" video driver, which shows nothing" + no_display_hint);
  }
}

VideoSession::~VideoSession() {
  SDL_QuitSubSystem(SDL_INIT_VIDEO);
}

void TileWindow::SdlDeleter::operator()(SDL_Window* w) const {
  SDL_DestroyWindow(w);
}
void TileWindow::SdlDeleter::operator()(SDL_Renderer* r) const {
  SDL_DestroyRenderer(r);
}
void TileWindow::SdlDeleter::operator()(SDL_Texture* t) const {
  SDL_DestroyTexture(t);
}

TileWindow::TileWindow(const wall::WindowPlacement& placement, const std::string& title)
    : tile_(placement.tile) {
  const std::string name = tileName(placement.tile);
  if (SDL_WasInit(SDL_INIT_VIDEO) == 0)
    throw RuntimeError(name + ": cannot open a window: SDL video is not initialised (no VideoSession)");
  if (placement.mode == wall::WindowMode::None)
    throw RuntimeError(name + ": window mode \"none\" has no window to open");

  // The index is checked in every mode, not only fullscreen: a configured display that does not exist
  // means the configuration was written for other hosts.
  const int displays = SDL_GetNumVideoDisplays();
  if (displays < 1) throwSdl(name + ": cannot count the displays");
  if (placement.display < 0 || placement.display >= displays)
    throw RuntimeError(name + ": display index " + std::to_string(placement.display) +
                       " is out of range: SDL reports " + std::to_string(displays) +
                       (displays == 1 ? " display (index 0)"
                                      : " displays (indices 0.." + std::to_string(displays - 1) + ")"));

  setPresentationHints();
  int x = placement.x, y = placement.y, width = placement.width, height = placement.height;
  Uint32 flags = 0;
  switch (placement.mode) {
    case wall::WindowMode::Windowed:
      break;
    case wall::WindowMode::Borderless:
      flags |= SDL_WINDOW_BORDERLESS;
      break;
    case wall::WindowMode::Fullscreen: {
      // Created on the display's own rectangle, so the window manager (if any) takes it as that
      // monitor's window when it goes fullscreen.
      SDL_Rect bounds;
      if (SDL_GetDisplayBounds(placement.display, &bounds) != 0)
        throwSdl(name + ": cannot get the bounds of display " + std::to_string(placement.display));
      x = bounds.x;
      y = bounds.y;
      width = bounds.w;
      height = bounds.h;
      flags |= SDL_WINDOW_FULLSCREEN_DESKTOP | SDL_WINDOW_BORDERLESS;
      break;
    }
    case wall::WindowMode::None:
      break;  // rejected above
  }
  if (width <= 0 || height <= 0)
    throw RuntimeError(name + ": window size " + std::to_string(width) + "x" + std::to_string(height) +
                       " is not positive");

  window_.reset(SDL_CreateWindow(title.c_str(), x, y, width, height, flags));
  if (!window_) throwSdl(name + ": cannot create the window");
  renderer_.reset(SDL_CreateRenderer(window_.get(), -1, 0));
  if (!renderer_) renderer_.reset(SDL_CreateRenderer(window_.get(), -1, SDL_RENDERER_SOFTWARE));
  if (!renderer_) throwSdl(name + ": cannot create a renderer (not even the software one)");
  // Black until the first frame, instead of whatever the new window's memory holds.
  present();
}

TileWindow::TileWindow(TileWindow&&) noexcept = default;
TileWindow& TileWindow::operator=(TileWindow&&) noexcept = default;
TileWindow::~TileWindow() = default;

uint32_t TileWindow::sdlWindowId() const {
  return SDL_GetWindowID(window_.get());
}

void TileWindow::upload(const Image& tile_image) {
  const std::string name = tileName(tile_);
  if (tile_image.width <= 0 || tile_image.height <= 0)
    throw RuntimeError(name + ": cannot show an empty image (" + std::to_string(tile_image.width) + "x" +
                       std::to_string(tile_image.height) + ")");
  TESSERA_CHECK_EQ(tile_image.rgb.size(), size_t(tile_image.width) * size_t(tile_image.height) * 3);
  if (!texture_ || texture_width_ != tile_image.width || texture_height_ != tile_image.height) {
    texture_.reset();
    texture_.reset(SDL_CreateTexture(renderer_.get(), SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING,
                                     tile_image.width, tile_image.height));
    if (!texture_)
      throwSdl(name + ": cannot create a " + std::to_string(tile_image.width) + "x" +
               std::to_string(tile_image.height) + " texture");
    texture_width_ = tile_image.width;
    texture_height_ = tile_image.height;
  }
  if (SDL_UpdateTexture(texture_.get(), nullptr, tile_image.rgb.data(), tile_image.width * 3) != 0)
    throwSdl(name + ": cannot update the texture");
  draw();
}

void TileWindow::draw() {
  const std::string name = tileName(tile_);
  if (SDL_SetRenderDrawColor(renderer_.get(), 0, 0, 0, 255) != 0 || SDL_RenderClear(renderer_.get()) != 0)
    throwSdl(name + ": cannot clear the window");
  // Null rectangles: the whole texture onto the whole window, scaled.
  if (texture_ && SDL_RenderCopy(renderer_.get(), texture_.get(), nullptr, nullptr) != 0)
    throwSdl(name + ": cannot draw the tile image");
  drawn_since_present_ = true;
}

void TileWindow::present() {
  if (!drawn_since_present_) draw();
  SDL_RenderPresent(renderer_.get());
  drawn_since_present_ = false;
}

std::optional<UiKey> uiKeyOf(int sdl_keycode) {
  switch (sdl_keycode) {
    case SDLK_ESCAPE:
    case SDLK_q:
      return UiKey::Quit;
    case SDLK_f:
      return UiKey::NextField;
    case SDLK_t:
      return UiKey::NextTf;
    case SDLK_UP:
      return UiKey::LevelUp;
    case SDLK_DOWN:
      return UiKey::LevelDown;
    case SDLK_RIGHT:
      return UiKey::RepeatUp;
    case SDLK_LEFT:
      return UiKey::RepeatDown;
    case SDLK_r:
      return UiKey::ResetCamera;
    case SDLK_p:
      return UiKey::SavePoster;
    default:
      return std::nullopt;
  }
}

std::vector<UiKey> pollWindowKeys() {
  std::vector<UiKey> keys;
  SDL_Event event;
  while (SDL_PollEvent(&event)) {
    if (event.type == SDL_QUIT ||
        (event.type == SDL_WINDOWEVENT && event.window.event == SDL_WINDOWEVENT_CLOSE)) {
      keys.push_back(UiKey::Quit);
    } else if (event.type == SDL_KEYDOWN && !event.key.repeat) {
      if (const auto key = uiKeyOf(event.key.keysym.sym)) keys.push_back(*key);
    }
  }
  return keys;
}

}  // namespace tessera
