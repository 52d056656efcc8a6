#include "display/presenters/window/control_window.h"

#include <SDL.h>
#include <SDL_ttf.h>

#include "common/base/error.h"

namespace tessera {

namespace {

// Where Debian's fonts-dejavu-core puts its sans font, and a fallback some distributions use.
constexpr const char* kFontPaths[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                                      "/usr/share/fonts/TTF/DejaVuSans.ttf"};
constexpr int kFontPoints = 14;

}  // namespace

struct ControlWindow::Sdl {
  SDL_Window* window = nullptr;
  SDL_Renderer* renderer = nullptr;
  SDL_Texture* preview = nullptr;
  int preview_w = 0, preview_h = 0;
  TTF_Font* font = nullptr;
  bool ttf = false;
  ~Sdl() {
    if (font) TTF_CloseFont(font);
    if (ttf) TTF_Quit();
    if (preview) SDL_DestroyTexture(preview);
    if (renderer) SDL_DestroyRenderer(renderer);
    if (window) SDL_DestroyWindow(window);
  }
};

ControlWindow::ControlWindow(int width, int height, const std::string& title,
                             std::optional<std::pair<int, int>> position)
    : sdl_(std::make_unique<Sdl>()), width_(std::max(width, 64)), height_(std::max(height, 64)) {
  Sdl& s = *sdl_;
  const int x = position ? position->first : int(SDL_WINDOWPOS_CENTERED),
            y = position ? position->second : int(SDL_WINDOWPOS_CENTERED);
  s.window = SDL_CreateWindow(title.c_str(), x, y, width_, height_, 0);
  if (!s.window) throw RuntimeError(std::string("cannot open the control window: ") + SDL_GetError());
  s.renderer = SDL_CreateRenderer(s.window, -1, 0);
  if (!s.renderer) s.renderer = SDL_CreateRenderer(s.window, -1, SDL_RENDERER_SOFTWARE);
  if (!s.renderer) throw RuntimeError(std::string("cannot draw in the control window: ") + SDL_GetError());
  if (TTF_Init() != 0) throw RuntimeError(std::string("cannot start SDL_ttf: ") + TTF_GetError());
  s.ttf = true;
  for (const char* path : kFontPaths)
    if ((s.font = TTF_OpenFont(path, kFontPoints))) break;
  if (!s.font)
    throw RuntimeError(std::string("cannot load the control window's font (") + kFontPaths[0] +
                       ", Debian's fonts-dejavu-core): " + TTF_GetError());
  show(Image(), {"loading ..."});
}

ControlWindow::~ControlWindow() = default;

uint32_t ControlWindow::sdlWindowId() const {
  return SDL_GetWindowID(sdl_->window);
}

void ControlWindow::show(const Image& preview, const std::vector<std::string>& hud) {
  Sdl& s = *sdl_;
  SDL_SetRenderDrawColor(s.renderer, 20, 20, 26, 255);
  SDL_RenderClear(s.renderer);
  if (preview.width > 0 && preview.height > 0) {
    if (!s.preview || s.preview_w != preview.width || s.preview_h != preview.height) {
      if (s.preview) SDL_DestroyTexture(s.preview);
      s.preview = SDL_CreateTexture(s.renderer, SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING,
                                    preview.width, preview.height);
      s.preview_w = preview.width;
      s.preview_h = preview.height;
    }
    if (s.preview && SDL_UpdateTexture(s.preview, nullptr, preview.rgb.data(), preview.width * 3) == 0) {
      // Letterboxed: the preview keeps the canvas's aspect.
      const double scale = std::min(double(width_) / preview.width, double(height_) / preview.height);
      const int w = int(preview.width * scale), h = int(preview.height * scale);
      const SDL_Rect dest{(width_ - w) / 2, (height_ - h) / 2, w, h};
      SDL_RenderCopy(s.renderer, s.preview, nullptr, &dest);
    }
  }
  int y = 6;
  for (const std::string& line : hud) {
    if (line.empty()) continue;
    SDL_Surface* text = TTF_RenderUTF8_Blended(s.font, line.c_str(), SDL_Color{255, 255, 255, 255});
    if (!text) continue;
    SDL_Texture* t = SDL_CreateTextureFromSurface(s.renderer, text);
    if (t) {
      const SDL_Rect box{4, y - 2, text->w + 8, text->h + 4};
      SDL_SetRenderDrawBlendMode(s.renderer, SDL_BLENDMODE_BLEND);
      SDL_SetRenderDrawColor(s.renderer, 0, 0, 0, 150);
      SDL_RenderFillRect(s.renderer, &box);
      const SDL_Rect dest{8, y, text->w, text->h};
      SDL_RenderCopy(s.renderer, t, nullptr, &dest);
      SDL_DestroyTexture(t);
    }
    y += text->h + 4;
    SDL_FreeSurface(text);
  }
  SDL_RenderPresent(s.renderer);
}

void ControlWindow::poll(std::vector<UiKey>& keys, PointerInput& pointer) {
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    switch (e.type) {
      case SDL_QUIT:
        keys.push_back(UiKey::Quit);
        break;
      case SDL_WINDOWEVENT:
        if (e.window.event == SDL_WINDOWEVENT_CLOSE) keys.push_back(UiKey::Quit);
        break;
      case SDL_KEYDOWN:
        if (!e.key.repeat)
          if (const auto key = uiKeyOf(e.key.keysym.sym)) keys.push_back(*key);
        break;
      case SDL_MOUSEMOTION: {
        const double dx = double(e.motion.xrel) / width_, dy = double(e.motion.yrel) / height_;
        if (e.motion.state & SDL_BUTTON_LMASK) {
          pointer.rotate_dx += dx;
          pointer.rotate_dy += dy;
        } else if (e.motion.state & (SDL_BUTTON_RMASK | SDL_BUTTON_MMASK)) {
          pointer.pan_dx += dx;
          pointer.pan_dy += dy;
        }
        break;
      }
      case SDL_MOUSEWHEEL:
        pointer.zoom *= std::pow(1.1, double(e.wheel.y));
        break;
      default:
        break;
    }
  }
}

}  // namespace tessera
