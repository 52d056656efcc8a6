#include "common/model/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "common/base/error.h"
#include "common/base/json_input.h"

namespace tessera {

namespace {
constexpr double kPi = 3.14159265358979323846;

glm::dvec3 readVec3(const nlohmann::json& j, const std::string& key, const FileLoc& where) {
  FileLoc loc = where;
  loc.key = key;
  if (!j.is_array() || j.size() != 3)
    throw InputError(loc, "expected an array of 3 numbers, found " + j.dump());
  glm::dvec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) throw InputError(loc, "expected a number at index " + std::to_string(i));
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i])) throw InputError(loc, "values must be finite");
  }
  return v;
}
}  // namespace

namespace {

// Eye direction (from the centre) for azimuth about +y and elevation above the x-z plane, in radians.
glm::dvec3 towardsEye(double az, double el) {
  return {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
}

// The eye distance from the centre at which every corner of the box (relative to its centre, half
// extents h) lies inside a perspective view looking from direction (az, el) with half-angle tangents
// tan_h, tan_v: a corner at view coordinates (x, y) and height z towards the eye needs
// d >= z + |x| / tan_h and d >= z + |y| / tan_v. The orthographic half extents are returned too.
double cornerFitDistance(const glm::dvec3& h, double az, double el, double tan_h, double tan_v,
                         double& ortho_half_w, double& ortho_half_h) {
  const glm::dvec3 to_eye = towardsEye(az, el);
  const glm::dvec3 up = std::abs(to_eye.y) > 0.999 ? glm::dvec3(0, 0, -1) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(-to_eye, up)), v = glm::cross(u, -to_eye);
  double d = 0;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 p((i & 1 ? 1 : -1) * h.x, (i & 2 ? 1 : -1) * h.y, (i & 4 ? 1 : -1) * h.z);
    const double x = std::abs(glm::dot(p, u)), y = std::abs(glm::dot(p, v)), z = glm::dot(p, to_eye);
    d = std::max({d, z + x / tan_h, z + y / tan_v});
    ortho_half_w = std::max(ortho_half_w, x);
    ortho_half_h = std::max(ortho_half_h, y);
  }
  return d;
}

}  // namespace

Camera Camera::framing(const Bounds& bounds, double aspect, double azimuth_deg, double elevation_deg,
                       double zoom, bool orthographic) {
  Camera c;
  const glm::dvec3 center = bounds.empty() ? glm::dvec3(0) : bounds.center();
  glm::dvec3 half = bounds.empty() ? glm::dvec3(0.5) : 0.5 * (bounds.hi - bounds.lo);
  if (!(half.x + half.y + half.z > 0)) half = glm::dvec3(0.5);  // a single point: any size will do
  if (!(zoom > 0)) zoom = 1.0;
  if (!(aspect > 0)) aspect = 1.0;
  const double az = azimuth_deg * kPi / 180.0, el = elevation_deg * kPi / 180.0;
  c.center = center;
  c.fovy_deg = 30.0;
  const double tan_v = std::tan(0.5 * c.fovy_deg * kPi / 180.0), tan_h = tan_v * aspect;
  // Fit the box's corners to the canvas in both directions (a wide wall is filled across, not only
  // top to bottom), at the largest distance any azimuth needs: the framing then depends on the
  // elevation and zoom only, so an orbit keeps its distance and frame k of an orbit is exactly the
  // one-frame framing at that azimuth.
  constexpr int kAzimuths = 360;
  double dist = 0, ortho_w = 0, ortho_h = 0;
  for (int k = 0; k < kAzimuths; ++k)
    dist =
        std::max(dist, cornerFitDistance(half, 2 * kPi * k / kAzimuths, el, tan_h, tan_v, ortho_w, ortho_h));
  // A 2 % margin, so the outermost particles are not cut by the canvas edge.
  dist *= 1.02 / zoom;
  c.eye = center + towardsEye(az, el) * dist;
  const glm::dvec3 to_eye = towardsEye(az, el);
  c.up = std::abs(to_eye.y) > 0.999 ? glm::dvec3(0, 0, -1) : glm::dvec3(0, 1, 0);
  c.orthographic = orthographic;
  c.ortho_height = 2.04 * std::max(ortho_h, ortho_w / aspect) / zoom;
  return c;
}

Camera Camera::load(const std::string& path) {
  const std::string text = readTextFile(path, "camera file");
  const nlohmann::json j = parseJsonText(text, path);
  const FileLoc where{path, -1, -1, ""};
  if (!j.is_object()) throw InputError(where, "expected a JSON object with eye, center, up");
  Camera c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    FileLoc loc = where;
    loc.key = k;
    if (k == "eye")
      c.eye = readVec3(*it, k, where);
    else if (k == "center")
      c.center = readVec3(*it, k, where);
    else if (k == "up")
      c.up = readVec3(*it, k, where);
    else if (k == "fovy" || k == "height" || k == "near") {
      if (!it->is_number()) throw InputError(loc, "expected a number, found " + it->dump());
      const double v = it->get<double>();
      if (k == "fovy") {
        if (!(v > 0 && v < 180))
          throw InputError(loc, "field of view must be in (0, 180) degrees, found " + it->dump());
        c.fovy_deg = v;
      } else if (k == "height") {
        if (!(v > 0)) throw InputError(loc, "orthographic height must be > 0, found " + it->dump());
        c.ortho_height = v;
      } else {
        if (!(v >= 0)) throw InputError(loc, "near distance must be >= 0, found " + it->dump());
        c.near_dist = v;
      }
    } else if (k == "orthographic") {
      if (!it->is_boolean()) throw InputError(loc, "expected true or false, found " + it->dump());
      c.orthographic = it->get<bool>();
    } else {
      throw InputError(loc, "unknown key; valid keys: eye, center, up, fovy, orthographic, height, near");
    }
  }
  if (glm::length(c.center - c.eye) <= 0) throw InputError(where, "eye and center must differ");
  if (glm::length(glm::cross(c.center - c.eye, c.up)) <= 0)
    throw InputError(FileLoc{path, -1, -1, "up"}, "up must not be parallel to the view direction");
  // Finite coordinates can still overflow the view basis View builds (squared lengths beyond 1.8e308).
  const glm::dvec3 w = glm::normalize(c.center - c.eye), u = glm::normalize(glm::cross(w, c.up));
  const auto unit = [](const glm::dvec3& v) { return std::isfinite(glm::length(v)) && glm::length(v) > 0.5; };
  if (!unit(w) || !unit(u))
    throw InputError(where,
                     "eye, center and up are too large for a view (their differences squared overflow "
                     "double precision; keep coordinates below 1e150)");
  return c;
}

View::View(const Camera& camera, int canvas_width, int canvas_height, const Bounds& scene)
    : orthographic_(camera.orthographic), width_(canvas_width), height_(canvas_height) {
  TESSERA_CHECK(canvas_width > 0 && canvas_height > 0);
  eye_ = camera.eye;
  w_ = glm::normalize(camera.center - camera.eye);
  u_ = glm::normalize(glm::cross(w_, camera.up));
  v_ = glm::cross(u_, w_);
  cx_ = 0.5 * canvas_width;
  cy_ = 0.5 * canvas_height;
  if (orthographic_) {
    scale_ = canvas_height / camera.ortho_height;
  } else {
    scale_ = 0.5 * canvas_height / std::tan(0.5 * camera.fovy_deg * kPi / 180.0);
  }
  if (camera.near_dist > 0) {
    near_ = camera.near_dist;
  } else {
    // Default near plane: a small fraction of the scene's size, so the camera can sit inside the volume
    // (the pixel length, and with it the particle count of eq. 6, grows as 1/depth^2 near the eye).
    const double size = scene.empty() ? 1.0 : scene.diagonal();
    near_ = orthographic_ ? 0.0 : 1e-3 * size;
  }
}

void View::ray(double px, double py, glm::dvec3& origin, glm::dvec3& dir) const {
  const double xv = (px - cx_) / scale_, yv = (cy_ - py) / scale_;
  if (orthographic_) {
    dir = w_;
    origin = eye_ + u_ * xv + v_ * yv;
  } else {
    dir = glm::normalize(w_ + u_ * xv + v_ * yv);
    // Start on the near plane: depth along w of origin equals near_.
    origin = eye_ + dir * (near_ / glm::dot(dir, w_));
  }
}

double View::pixelFootprint(const glm::dvec3& p) const {
  if (orthographic_) return 1.0 / (scale_ * scale_);
  glm::dvec3 d = p - eye_;
  double z = glm::dot(d, w_);
  if (z < near_) {  // as seen on the near plane, so the footprint is continuous there
    d += w_ * (near_ - z);
    z = near_;
  }
  const double l = z / scale_;
  return l * l * (z / glm::length(d));
}

bool View::outsideFrustum(std::span<const glm::dvec3> corners) const {
  // Side planes as linear functions that are >= 0 inside: px >= 0 is cx z + x s >= 0 (perspective,
  // multiplied by z) or cx + x s >= 0 (orthographic), and likewise for the other three edges.
  bool in_front = true, left = true, right = true, top = true, bottom = true;
  for (const glm::dvec3& c : corners) {
    const glm::dvec3 d = c - eye_;
    const double z = glm::dot(d, w_), x = glm::dot(d, u_) * scale_, y = glm::dot(d, v_) * scale_;
    const double zz = orthographic_ ? 1.0 : z;
    in_front = in_front && z < near_;
    left = left && cx_ * zz + x < 0;
    right = right && (width_ - cx_) * zz - x < 0;
    top = top && cy_ * zz - y < 0;
    bottom = bottom && (height_ - cy_) * zz + y < 0;
  }
  return in_front || left || right || top || bottom;
}

}  // namespace tessera
