// The control window under Xvfb: the preview and the HUD reach the screen; mouse and keys become the
// live service's input.
#include "display/presenters/window/control_window.h"

#include "support/catch.h"

#include <SDL.h>

#include "tests/support/x_screen.h"

using namespace tessera;

TEST_CASE("the control window shows the preview with the HUD over its top-left corner", "[window]") {
  REQUIRE(test::XScreen::get().open());
  VideoSession video;
  ControlWindow window(200, 120, "control test", std::pair{0, 0});
  Image preview(200, 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 200; ++x) {
      uint8_t* p = preview.pixel(x, y);
      p[0] = x < 100 ? 200 : 10, p[1] = 30, p[2] = x < 100 ? 10 : 220;
    }
  bool shown = false;
  size_t bright = 0;
  for (int attempt = 0; attempt < 100 && !shown; ++attempt) {
    window.show(preview, {"HUD 123"});
    std::vector<UiKey> keys;
    PointerInput pointer;
    window.poll(keys, pointer);
    const Image seen = test::XScreen::get().grab(0, 0, 200, 120);
    // The preview's right half (below the HUD's lines) exactly, and white text pixels in the HUD.
    bool right = true;
    for (int y = 60; y < 120; ++y)
      for (int x = 110; x < 200; ++x)
        right = right && std::equal(seen.pixel(x, y), seen.pixel(x, y) + 3, preview.pixel(x, y));
    bright = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 100; ++x) bright += seen.pixel(x, y)[0] > 200 && seen.pixel(x, y)[1] > 200;
    shown = right && bright > 10;
    if (!shown) SDL_Delay(20);
  }
  CHECK(shown);
  CHECK(bright > 10);
}

TEST_CASE("drags rotate or pan, the wheel zooms, keys and closing the window are the service's keys",
          "[window]") {
  VideoSession video;
  ControlWindow window(200, 100, "control events", std::pair{0, 0});
  std::vector<UiKey> keys;
  PointerInput pointer;
  window.poll(keys, pointer);  // whatever the window's creation queued
  keys.clear();
  pointer = PointerInput{};

  SDL_Event e{};
  e.type = SDL_MOUSEMOTION;
  e.motion.windowID = window.sdlWindowId();
  e.motion.state = SDL_BUTTON_LMASK;
  e.motion.xrel = 20;
  e.motion.yrel = -10;
  REQUIRE(SDL_PushEvent(&e) == 1);
  e.motion.state = SDL_BUTTON_RMASK;
  e.motion.xrel = 50;
  e.motion.yrel = 25;
  REQUIRE(SDL_PushEvent(&e) == 1);
  e.motion.state = 0;  // a move without a button does nothing
  REQUIRE(SDL_PushEvent(&e) == 1);
  SDL_Event wheel{};
  wheel.type = SDL_MOUSEWHEEL;
  wheel.wheel.windowID = window.sdlWindowId();
  wheel.wheel.y = 2;
  REQUIRE(SDL_PushEvent(&wheel) == 1);
  SDL_Event key{};
  key.type = SDL_KEYDOWN;
  key.key.windowID = window.sdlWindowId();
  key.key.keysym.sym = SDLK_p;
  REQUIRE(SDL_PushEvent(&key) == 1);
  SDL_Event close{};
  close.type = SDL_WINDOWEVENT;
  close.window.event = SDL_WINDOWEVENT_CLOSE;
  close.window.windowID = window.sdlWindowId();
  REQUIRE(SDL_PushEvent(&close) == 1);
  window.poll(keys, pointer);
  CHECK(pointer.rotate_dx == Approx(0.1));
  CHECK(pointer.rotate_dy == Approx(-0.1));
  CHECK(pointer.pan_dx == Approx(0.25));
  CHECK(pointer.pan_dy == Approx(0.25));
  CHECK(pointer.zoom == Approx(1.21));
  CHECK(keys == std::vector<UiKey>{UiKey::SavePoster, UiKey::Quit});
}
