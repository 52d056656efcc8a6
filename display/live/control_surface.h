// What the live service shows on the master and reads from its user: the control window (presenters/
// window/control_window.h) or nothing. An interface, so the service runs and is tested without SDL.
#pragma once

#include <string>
#include <vector>

#include "common/model/image.h"
#include "common/protocol/control_messages.h"

namespace tessera {

// The mouse since the last poll: drags in fractions of the window's width and height, the wheel as a
// zoom factor (> 1 closer).
struct PointerInput {
  double rotate_dx = 0, rotate_dy = 0;  // left button
  double pan_dx = 0, pan_dy = 0;        // right or middle button
  double zoom = 1;
  bool any() const { return rotate_dx || rotate_dy || pan_dx || pan_dy || zoom != 1; }
};

class ControlSurface {
 public:
  virtual ~ControlSurface() = default;
  // Shows the latest preview of the canvas (may be empty) with the heads-up display's lines.
  virtual void show(const Image& preview, const std::vector<std::string>& hud) = 0;
  // Handles pending window events; appends the keys pressed and adds the pointer's motion.
  virtual void poll(std::vector<UiKey>& keys, PointerInput& pointer) = 0;
};

}  // namespace tessera
