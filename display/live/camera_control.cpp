#include "display/live/camera_control.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace tessera {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotates the eye about the centre by `angle` radians about `axis` (through the centre); up turns along.
Camera rotated(const Camera& c, const glm::dvec3& axis, double angle) {
  const glm::dquat q = glm::angleAxis(angle, glm::normalize(axis));
  Camera out = c;
  out.eye = c.center + q * (c.eye - c.center);
  out.up = glm::normalize(q * c.up);
  return out;
}

}  // namespace

CameraControl::CameraControl(const Framing& initial, std::optional<Camera> file_camera)
    : initial_(initial), framing_(initial), file_camera_(std::move(file_camera)), free_(file_camera_) {}

void CameraControl::setAzimuth(double deg) {
  framing_.azimuth_deg = deg;
  free_.reset();
  changed();
}

void CameraControl::setElevation(double deg) {
  framing_.elevation_deg = deg;
  free_.reset();
  changed();
}

void CameraControl::setZoom(double factor) {
  framing_.zoom = factor;
  free_.reset();
  changed();
}

void CameraControl::orbit(double deg) {
  if (!free_) {
    framing_.azimuth_deg += deg;
  } else {
    // About the world's vertical axis, as the framing camera's azimuth turns.
    free_ = rotated(*free_, glm::dvec3(0, 1, 0), deg * kPi / 180.0);
  }
  changed();
}

void CameraControl::tilt(double deg) {
  if (!free_) {
    framing_.elevation_deg = std::clamp(framing_.elevation_deg + deg, -89.9, 89.9);
  } else {
    const glm::dvec3 right = glm::cross(free_->center - free_->eye, free_->up);
    free_ = rotated(*free_, right, deg * kPi / 180.0);
  }
  changed();
}

void CameraControl::reset() {
  framing_ = initial_;
  free_ = file_camera_;
  changed();
}

void CameraControl::set(const Camera& camera) {
  free_ = camera;
  changed();
}

void CameraControl::rotate(double dx, double dy, const Camera& current) {
  const Camera& base = free_ ? *free_ : current;  // a drag from the framing camera starts where it is
  Camera c = rotated(base, base.up, -dx * kPi);
  const glm::dvec3 right = glm::cross(c.center - c.eye, c.up);
  c = rotated(c, right, -dy * kPi);
  free_ = c;
  changed();
}

void CameraControl::pan(double dx, double dy, const Camera& current, double aspect) {
  Camera c = free_ ? *free_ : current;
  const glm::dvec3 forward = c.center - c.eye;
  const glm::dvec3 right = glm::normalize(glm::cross(forward, c.up)),
                   up = glm::normalize(glm::cross(right, forward));
  // The view's height at the centre's distance, so a drag moves the centre with the pointer.
  const double height =
      c.orthographic ? c.ortho_height : 2.0 * glm::length(forward) * std::tan(0.5 * c.fovy_deg * kPi / 180.0);
  const glm::dvec3 shift = right * (-dx * height * aspect) + up * (dy * height);
  c.eye += shift;
  c.center += shift;
  free_ = c;
  changed();
}

void CameraControl::zoomBy(double factor) {
  if (!(factor > 0)) return;
  if (!free_) {
    framing_.zoom *= factor;
  } else {
    Camera c = *free_;
    c.eye = c.center + (c.eye - c.center) / factor;
    c.ortho_height /= factor;
    free_ = c;
  }
  changed();
}

}  // namespace tessera
