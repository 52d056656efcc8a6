// One camera for the whole canvas (perspective or orthographic), the projection of points to canvas
// pixel coordinates and the primary rays of the reference ray caster.
//
// Canvas pixel coordinates: x to the right in [0, width), y downwards in [0, height); pixel (i, j)
// covers [i, i+1) x [j, j+1). A tile of a wall is a sub-rectangle of the canvas, so every tile renders
// its off-axis part of the one frustum.
#pragma once

#include <span>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/model/mesh.h"

namespace tessera {

struct Camera {
  glm::dvec3 eye{0, 0, 1};
  glm::dvec3 center{0, 0, 0};
  glm::dvec3 up{0, 1, 0};
  double fovy_deg = 30.0;  // vertical field of view of the whole canvas (perspective)
  bool orthographic = false;
  double ortho_height = 1;  // object-space height of the canvas (orthographic)
  double near_dist = 0;     // near plane distance along the view axis; 0: derived from the scene

  // A camera that frames the bounding box: looking at its centre from direction (azimuth, elevation)
  // in degrees (azimuth 0, elevation 0 looks along -z with +y up), at the distance where the box's
  // corners fit the canvas of this aspect (width / height) in both directions from every azimuth (so
  // the distance does not change along an orbit about +y); zoom > 1 moves closer.
  static Camera framing(const Bounds& bounds, double aspect, double azimuth_deg = 0, double elevation_deg = 0,
                        double zoom = 1, bool orthographic = false);
  // JSON: {"eye":[x,y,z], "center":[x,y,z], "up":[x,y,z], "fovy":deg} or with "orthographic": true and
  // "height": h; optional "near". Errors name the file and the key.
  static Camera load(const std::string& path);
};

// A camera bound to a canvas size: precomputed basis and scales.
class View {
 public:
  View(const Camera& camera, int canvas_width, int canvas_height, const Bounds& scene);

  // Projects a point. Returns false if it is behind the near plane. px, py: canvas pixel coordinates
  // (may be outside the canvas); depth: distance along the view axis.
  bool project(const glm::dvec3& p, double& px, double& py, double& depth) const {
    const glm::dvec3 d = p - eye_;
    depth = d.x * w_.x + d.y * w_.y + d.z * w_.z;
    if (!(depth >= near_)) return false;
    const double xv = d.x * u_.x + d.y * u_.y + d.z * u_.z;
    const double yv = d.x * v_.x + d.y * v_.y + d.z * v_.z;
    const double inv = orthographic_ ? 1.0 : 1.0 / depth;
    px = cx_ + xv * inv * scale_;
    py = cy_ - yv * inv * scale_;
    return true;
  }
  // Object-space length of one pixel at a given depth (the `l` of DESIGN.md section 2).
  double pixelLength(double depth) const { return orthographic_ ? 1.0 / scale_ : depth / scale_; }
  // Area of one pixel's footprint at point p, perpendicular to the ray through p: l(z)^2 cos(theta)
  // in perspective (theta the angle off the view axis; depths below the near plane count as the near
  // plane), l^2 in orthographic views. A particle at p covering one sub-pixel blocks this area / L^2
  // of the ray bundle, which is what eq. 4's cross-section must be.
  double pixelFootprint(const glm::dvec3& p) const;
  // Primary ray through canvas point (px, py): origin on the near plane, unit direction.
  void ray(double px, double py, glm::dvec3& origin, glm::dvec3& dir) const;
  // Depth of a point along the view axis.
  double depthOf(const glm::dvec3& p) const { return glm::dot(p - eye_, w_); }
  // True if a convex set with these corners certainly misses the view frustum: all corners in front
  // of the near plane, or all outside one of the four side planes (half-spaces through the eye, so
  // the test is also right for points beside or behind the eye).
  bool outsideFrustum(std::span<const glm::dvec3> corners) const;

  double nearDistance() const { return near_; }
  bool orthographic() const { return orthographic_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const glm::dvec3& eye() const { return eye_; }
  const glm::dvec3& forward() const { return w_; }

 private:
  glm::dvec3 eye_, u_, v_, w_;  // right, up, forward (unit)
  double scale_ = 1;        // pixels per unit of (view-plane coordinate / depth), or per object unit (ortho)
  double cx_ = 0, cy_ = 0;  // canvas centre in pixels
  double near_ = 0;
  bool orthographic_ = false;
  int width_ = 0, height_ = 0;
};

}  // namespace tessera
