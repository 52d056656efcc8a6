// The live service's camera. It starts as the framing camera of the scene options and stays one while
// commands set its parameters (`camera azimuth|elevation|zoom` exactly as --azimuth, --elevation and
// --zoom do; `camera orbit|tilt` add to them); it becomes a free camera when the user drags in the
// control window or sends `camera set`, and `camera reset` makes it the initial framing camera again.
#pragma once

#include <cstdint>
#include <optional>

#include "common/model/camera.h"
#include "common/scene/scene.h"

namespace tessera {

class CameraControl {
 public:
  // `file_camera`: the scene's --camera, which then is the initial (free) camera.
  CameraControl(const Framing& initial, std::optional<Camera> file_camera);

  void setAzimuth(double deg);
  void setElevation(double deg);
  void setZoom(double factor);
  // Turn about the vertical axis through the centre, or up and down; relative to where the camera is.
  void orbit(double deg);
  void tilt(double deg);
  void reset();
  void set(const Camera& camera);

  // The control window's mouse: a drag of (dx, dy) in fractions of the window's width and height
  // rotates about the centre (a trackball: a full width is half a turn) or pans; zoom by a factor
  // (> 1 moves closer). `current` is the camera the last frame used: a drag on the framing camera
  // starts from it and makes the camera free.
  void rotate(double dx, double dy, const Camera& current);
  void pan(double dx, double dy, const Camera& current, double aspect);
  void zoomBy(double factor);

  bool isFree() const { return free_.has_value(); }
  const Framing& framing() const { return framing_; }
  // The free camera (only when isFree()).
  const Camera& camera() const { return *free_; }
  // Changes with every change of the camera (a new view: refinement starts again).
  uint64_t version() const { return version_; }

 private:
  void changed() { ++version_; }
  Framing initial_, framing_;
  std::optional<Camera> file_camera_, free_;
  uint64_t version_ = 0;
};

}  // namespace tessera
