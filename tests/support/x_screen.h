// A test's own connection to the X server, apart from SDL's: what any client (a camera on the wall)
// would see. Reads the root window back with XGetImage.
#pragma once

#include "support/catch.h"

#include <X11/Xlib.h>
#include <X11/Xutil.h>
// Xlib's `#define None 0L` would turn WindowMode::None into WindowMode::0L; nothing here needs it.
#undef None

#include "common/model/image.h"

namespace tessera::test {

inline int lowestBit(unsigned long mask) {
  int shift = 0;
  while (mask && !(mask & 1)) {
    mask >>= 1;
    ++shift;
  }
  return shift;
}

// One connection for the whole test run: it also keeps an X client connected between test cases, since
// Xvfb (without -noreset) resets when its last client leaves and refuses connections while it does.
class XScreen {
 public:
  static XScreen& get() {
    static XScreen screen;
    return screen;
  }
  XScreen(const XScreen&) = delete;
  XScreen& operator=(const XScreen&) = delete;
  bool open() const { return display_ != nullptr; }

  // The root window's pixels in the rectangle, as 8-bit RGB (the server is 24-bit TrueColor).
  Image grab(int x, int y, int width, int height) {
    XSync(display_, False);
    XImage* ximage = XGetImage(display_, DefaultRootWindow(display_), x, y, unsigned(width), unsigned(height),
                               AllPlanes, ZPixmap);
    REQUIRE(ximage != nullptr);
    const int shifts[3] = {lowestBit(ximage->red_mask), lowestBit(ximage->green_mask),
                           lowestBit(ximage->blue_mask)};
    const unsigned long masks[3] = {ximage->red_mask, ximage->green_mask, ximage->blue_mask};
    Image out(width, height);
    for (int py = 0; py < height; ++py)
      for (int px = 0; px < width; ++px) {
        const unsigned long value = XGetPixel(ximage, px, py);
        for (int c = 0; c < 3; ++c)
          out.pixel(px, py)[c] = static_cast<uint8_t>((value & masks[c]) >> shifts[c]);
      }
    XDestroyImage(ximage);
    return out;
  }

 private:
  XScreen() : display_(XOpenDisplay(nullptr)) {}
  ~XScreen() {
    if (display_) XCloseDisplay(display_);
  }
  Display* display_;
};

}  // namespace tessera::test
