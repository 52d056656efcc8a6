// The window presenter, checked on a real X screen: the windows are opened on an X server (Xvfb in
// CTest, see tests/CMakeLists.txt), presented, and the root window is read back with XGetImage; the
// pixels inside each window's client area must be exactly the uploaded image. Plain Xvfb has no window
// manager, so windows sit exactly where they were asked to.
#include "display/presenters/window/tile_window.h"

#include "support/catch.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <thread>

#include <SDL.h>

#include "common/base/error.h"
#include "common/model/image.h"
#include "tests/support/test_paths.h"
#include "tests/support/x_screen.h"

using Catch::Matchers::Contains;
using tessera::Image;
using tessera::TileWindow;
using tessera::UiKey;
using tessera::VideoSession;
using tessera::test::XScreen;
using tessera::wall::WindowMode;
using tessera::wall::WindowPlacement;

namespace {

std::string outPath(const std::string& name) {
  const std::filesystem::path dir = tessera::test::binaryPath("test_output/tile_window_test");
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Distinct per test (`seed`), per pixel and per channel, so a shifted, flipped or swapped-channel
// window cannot match.
Image pattern(int width, int height, int seed) {
  Image img(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<uint8_t>(x * 5 + y * 3 + seed * 40);
      p[1] = static_cast<uint8_t>((x ^ y) + seed * 90);
      p[2] = static_cast<uint8_t>(255 - x - 7 * y + seed);
    }
  return img;
}

// Connected before the first test case, so the server never sees its last client leave mid-run.
[[maybe_unused]] const bool x_connected_at_start = XScreen::get().open();

WindowPlacement windowed(int tile, int x, int y, int width, int height,
                         WindowMode mode = WindowMode::Windowed) {
  WindowPlacement p;
  p.tile = tessera::wall::TileId{tile};
  p.mode = mode;
  p.x = x;
  p.y = y;
  p.width = width;
  p.height = height;
  return p;
}

// Nearest-pixel scaling of `source` to width x height, sampling at each screen pixel's centre.
int nearestSource(int screen_coord, int source_size, int screen_size) {
  return int((int64_t(2 * screen_coord + 1) * source_size) / (2 * int64_t(screen_size)));
}
Image nearestScaled(const Image& source, int width, int height) {
  Image out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      std::copy_n(
          source.pixel(nearestSource(x, source.width, width), nearestSource(y, source.height, height)), 3,
          out.pixel(x, y));
  return out;
}

// What a window's client area must show.
struct Expectation {
  TileWindow* window;
  int x, y, width, height;  // the client area on the screen
  Image source;             // the uploaded tile image
  // Exact: the screen equals nearestScaled(source) bit for bit (1:1 and small integer scales).
  // Otherwise the renderer may round the sample position differently (SDL's software stretch puts a
  // 2 -> 1280 edge 3 screen pixels late), so each screen pixel must be, exactly, the centre sample of a
  // screen position at most kSlackPx away: still a nearest-pixel copy covering the window, never a blend.
  bool exact = true;
  static constexpr int kSlackPx = 4;

  bool matches(const Image& seen) const {
    if (exact) return seen.rgb == nearestScaled(source, width, height).rgb;
    for (int py = 0; py < height; ++py)
      for (int px = 0; px < width; ++px) {
        const int sy0 = nearestSource(std::max(0, py - kSlackPx), source.height, height);
        const int sy1 = nearestSource(std::min(height - 1, py + kSlackPx), source.height, height);
        const int sx0 = nearestSource(std::max(0, px - kSlackPx), source.width, width);
        const int sx1 = nearestSource(std::min(width - 1, px + kSlackPx), source.width, width);
        bool found = false;
        for (int sy = sy0; sy <= sy1 && !found; ++sy)
          for (int sx = sx0; sx <= sx1 && !found; ++sx)
            found = std::equal(seen.pixel(px, py), seen.pixel(px, py) + 3, source.pixel(sx, sy));
        if (!found) return false;
      }
    return true;
  }
};

// Presents the windows and grabs each one's screen rectangle until every grab matches, for at most
// about two seconds: a swap reaches the screen asynchronously on some renderers. Returns the index of a
// window that never matched (and writes its expected and seen pixels as PNGs), or nothing.
std::optional<size_t> presentAndCompare(XScreen& screen, const std::vector<Expectation>& windows,
                                        const std::string& name) {
  std::vector<Image> seen(windows.size());
  std::vector<bool> matched(windows.size(), false);
  for (int attempt = 0; attempt < 100; ++attempt) {
    for (const auto& w : windows) w.window->present();
    tessera::pollWindowKeys();
    bool all_match = true;
    for (size_t i = 0; i < windows.size(); ++i) {
      const Expectation& w = windows[i];
      seen[i] = screen.grab(w.x, w.y, w.width, w.height);
      matched[i] = w.matches(seen[i]);
      all_match = all_match && matched[i];
    }
    if (all_match) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (size_t i = 0; i < windows.size(); ++i)
    if (!matched[i]) {
      const Expectation& w = windows[i];
      tessera::writePng(outPath(name + "_" + std::to_string(i) + "_expected.png"),
                        nearestScaled(w.source, w.width, w.height));
      tessera::writePng(outPath(name + "_" + std::to_string(i) + "_seen.png"), seen[i]);
      return i;
    }
  return std::nullopt;
}

// Sets (or unsets, with nullptr) an environment variable for one scope.
class EnvOverride {
 public:
  EnvOverride(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  EnvOverride(const EnvOverride&) = delete;
  EnvOverride& operator=(const EnvOverride&) = delete;
  ~EnvOverride() {
    if (old_)
      setenv(name_.c_str(), old_->c_str(), 1);
    else
      unsetenv(name_.c_str());
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

}  // namespace

TEST_CASE("Two windowed tiles show their images pixel for pixel at their positions", "[window][screen]") {
  VideoSession video;
  XScreen& screen = XScreen::get();
  REQUIRE(screen.open());
  const Image a = pattern(173, 97, 1), b = pattern(128, 128, 2);
  TileWindow wa(windowed(0, 50, 60, a.width, a.height), "tile 0");
  TileWindow wb(windowed(1, 300, 80, b.width, b.height), "tile 1");
  CHECK(wa.sdlWindowId() != wb.sdlWindowId());
  wa.upload(a);
  wb.upload(b);
  std::vector<Expectation> windows{{&wa, 50, 60, a.width, a.height, a}, {&wb, 300, 80, b.width, b.height, b}};
  const auto mismatch = presentAndCompare(screen, windows, "windowed");
  INFO("window " << (mismatch ? int(*mismatch) : -1) << " differs; see test_output/tile_window_test");
  CHECK_FALSE(mismatch.has_value());

  SECTION("a new image of another size replaces the old one at the next swap, scaled to the window") {
    const Image c = pattern(64, 40, 3);
    wa.upload(c);
    windows[0].source = c;
    windows[0].exact = false;  // 64 -> 173 columns: not an integer scale
    const auto scaled_mismatch = presentAndCompare(screen, windows, "rescaled");
    INFO("window " << (scaled_mismatch ? int(*scaled_mismatch) : -1) << " differs");
    CHECK_FALSE(scaled_mismatch.has_value());
  }
}

TEST_CASE("A window twice the tile size shows each tile pixel as a 2 x 2 block", "[window][screen]") {
  VideoSession video;
  XScreen& screen = XScreen::get();
  REQUIRE(screen.open());
  const Image tile = pattern(37, 23, 4);
  TileWindow window(windowed(0, 500, 300, 2 * tile.width, 2 * tile.height), "scaled");
  window.upload(tile);
  const std::vector<Expectation> windows{{&window, 500, 300, 2 * tile.width, 2 * tile.height, tile}};
  CHECK_FALSE(presentAndCompare(screen, windows, "scaled2x").has_value());
}

TEST_CASE("A borderless tile opens at its position without decorations", "[window][screen]") {
  VideoSession video;
  XScreen& screen = XScreen::get();
  REQUIRE(screen.open());
  const Image tile = pattern(99, 61, 5);
  TileWindow window(windowed(2, 700, 500, tile.width, tile.height, WindowMode::Borderless), "borderless");
  REQUIRE(SDL_GetWindowFromID(window.sdlWindowId()) != nullptr);
  CHECK((SDL_GetWindowFlags(SDL_GetWindowFromID(window.sdlWindowId())) & SDL_WINDOW_BORDERLESS) != 0);
  window.upload(tile);
  const std::vector<Expectation> windows{{&window, 700, 500, tile.width, tile.height, tile}};
  CHECK_FALSE(presentAndCompare(screen, windows, "borderless").has_value());
}

TEST_CASE("A fullscreen tile covers its whole display with the scaled image", "[window][screen]") {
  VideoSession video;
  XScreen& screen = XScreen::get();
  REQUIRE(screen.open());
  SDL_Rect bounds;
  REQUIRE(SDL_GetDisplayBounds(0, &bounds) == 0);
  WindowPlacement placement = windowed(3, 10, 10, 64, 48, WindowMode::Fullscreen);  // x, y, size ignored
  TileWindow window(placement, "fullscreen");
  SDL_Window* sdl_window = SDL_GetWindowFromID(window.sdlWindowId());
  REQUIRE(sdl_window != nullptr);
  CHECK((SDL_GetWindowFlags(sdl_window) & SDL_WINDOW_FULLSCREEN_DESKTOP) == SDL_WINDOW_FULLSCREEN_DESKTOP);
  // A 2 x 2 checker of four colours: each quarter of the display must be one of them.
  Image checker(2, 2);
  const uint8_t colours[4][3] = {{250, 10, 20}, {15, 240, 30}, {25, 35, 230}, {200, 190, 5}};
  for (int i = 0; i < 4; ++i) std::copy_n(colours[i], 3, checker.pixel(i % 2, i / 2));
  window.upload(checker);
  // 640x scaling: exact on the GL renderer, within a few screen pixels on SDL's software stretch.
  const std::vector<Expectation> windows{{&window, bounds.x, bounds.y, bounds.w, bounds.h, checker, false}};
  CHECK_FALSE(presentAndCompare(screen, windows, "fullscreen").has_value());
}

TEST_CASE("A display index the host does not have is an error naming it and the display count", "[window]") {
  VideoSession video;
  const int displays = SDL_GetNumVideoDisplays();
  REQUIRE(displays >= 1);
  for (WindowMode mode : {WindowMode::Fullscreen, WindowMode::Borderless}) {
    WindowPlacement placement = windowed(5, 0, 0, 32, 32, mode);
    placement.display = displays + 2;
    CHECK_THROWS_WITH(TileWindow(placement, "bad"),
                      Contains("tile 5") && Contains("display index " + std::to_string(displays + 2)) &&
                          Contains("SDL reports " + std::to_string(displays) + " display"));
    placement.display = -1;
    CHECK_THROWS_WITH(TileWindow(placement, "bad"), Contains("display index -1"));
  }
}

TEST_CASE("A placement with window mode none or without a video session opens no window", "[window]") {
  SECTION("mode none") {
    VideoSession video;
    CHECK_THROWS_WITH(TileWindow(windowed(1, 0, 0, 8, 8, WindowMode::None), "none"),
                      Contains("tile 1") && Contains("\"none\""));
  }
  SECTION("no video session") {
    CHECK_THROWS_WITH(TileWindow(windowed(1, 0, 0, 8, 8), "none"), Contains("no VideoSession"));
  }
}

TEST_CASE("Keys pressed in a window become the live service's keys; closing a window is quit",
          "[window][events]") {
  VideoSession video;
  TileWindow window(windowed(0, 0, 0, 16, 16), "events");
  tessera::pollWindowKeys();  // drop whatever the window's creation queued (focus, exposure)
  CHECK(tessera::pollWindowKeys().empty());

  SDL_Event event{};
  event.type = SDL_KEYDOWN;
  event.key.windowID = window.sdlWindowId();
  const std::vector<std::pair<SDL_Keycode, UiKey>> keys = {
      {SDLK_ESCAPE, UiKey::Quit},    {SDLK_q, UiKey::Quit},          {SDLK_f, UiKey::NextField},
      {SDLK_t, UiKey::NextTf},       {SDLK_UP, UiKey::LevelUp},      {SDLK_DOWN, UiKey::LevelDown},
      {SDLK_RIGHT, UiKey::RepeatUp}, {SDLK_LEFT, UiKey::RepeatDown}, {SDLK_r, UiKey::ResetCamera},
      {SDLK_p, UiKey::SavePoster}};
  for (const auto& [sym, key] : keys) {
    event.key.keysym.sym = sym;
    REQUIRE(SDL_PushEvent(&event) == 1);
    CHECK(tessera::pollWindowKeys() == std::vector<UiKey>{key});
  }
  event.key.keysym.sym = SDLK_a;  // not a key of the service
  REQUIRE(SDL_PushEvent(&event) == 1);
  CHECK(tessera::pollWindowKeys().empty());
  SDL_Event close{};
  close.type = SDL_WINDOWEVENT;
  close.window.event = SDL_WINDOWEVENT_CLOSE;
  close.window.windowID = window.sdlWindowId();
  REQUIRE(SDL_PushEvent(&close) == 1);
  CHECK(tessera::pollWindowKeys() == std::vector<UiKey>{UiKey::Quit});
  CHECK(tessera::pollWindowKeys().empty());
}

TEST_CASE("Without a usable video driver the session fails with SDL's reason", "[window]") {
  SECTION("an unknown SDL_VIDEODRIVER") {
    EnvOverride driver("SDL_VIDEODRIVER", "no_such_driver");
    CHECK_THROWS_WITH(VideoSession(), Contains("cannot open windows") && Contains("no_such_driver"));
  }
  SECTION("X11 without DISPLAY") {
    EnvOverride display("DISPLAY", nullptr);
    EnvOverride driver("SDL_VIDEODRIVER", "x11");
    CHECK_THROWS_WITH(VideoSession(), Contains("cannot open windows") && Contains("x11"));
  }
  SECTION("no DISPLAY and no SDL_VIDEODRIVER") {
    // SDL then tries Wayland and KMSDRM and falls back to its invisible "offscreen" driver, which the
    // session refuses. (On a text console with DRM access KMSDRM would really open a display.)
    EnvOverride display("DISPLAY", nullptr);
    EnvOverride wayland("WAYLAND_DISPLAY", nullptr);
    EnvOverride driver("SDL_VIDEODRIVER", nullptr);
    CHECK_THROWS_WITH(VideoSession(), Contains("cannot open windows") && Contains("DISPLAY is not set"));
  }
  SECTION("the offscreen driver when asked for by name") {
    EnvOverride driver("SDL_VIDEODRIVER", "offscreen");
    VideoSession video;
    CHECK(std::string(SDL_GetCurrentVideoDriver()) == "offscreen");
  }
  // The process can still open windows afterwards.
  VideoSession video;
  CHECK(SDL_WasInit(SDL_INIT_VIDEO) != 0);
}
