// Emission-absorption ray casting through unstructured cells (see reference_raycaster.h).
#include "compute/reference/reference_raycaster.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <glm/geometric.hpp>

#include "common/base/error.h"
#include "compute/reference/point_locator.h"

namespace tessera {
namespace {

// Rays stop once the remaining transmittance cannot change the 8-bit result any more.
constexpr double kMinTransmittance = 1e-6;

// Parameter interval [t0, t1] (t0 >= 0) of the ray inside the box; false if it misses.
bool clipToBox(const Bounds& box, const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) {
  t0 = 0;
  t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < box.lo[a] || o[a] > box.hi[a]) return false;
      continue;
    }
    double ta = (box.lo[a] - o[a]) / d[a], tb = (box.hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

struct RayCaster {
  const SceneLocator& locator;
  const TransferFunction& tf;
  const glm::dvec3 background;
  const double dt, step;

  glm::dvec3 trace(const glm::dvec3& origin, const glm::dvec3& dir) const {
    double t0 = 0, t1 = 0;
    if (!clipToBox(locator.bounds(), origin, dir, t0, t1)) return background;
    // Equal steps that exactly tile [t0, t1], so a constant medium is integrated without error.
    const double length = t1 - t0;
    const double n_steps = std::ceil(length / step);
    const uint64_t n = uint64_t(std::max(1.0, n_steps));
    const double h = length / double(n);
    glm::dvec3 color(0.0);
    double transmittance = 1.0;
    CellHit hit;
    bool have_hit = false;
    for (uint64_t k = 0; k < n; ++k) {
      const glm::dvec3 x = origin + dir * (t0 + (double(k) + 0.5) * h);
      if (!locator.locate(x, hit, have_hit ? &hit : nullptr)) {
        have_hit = false;
        continue;
      }
      have_hit = true;
      const double s = locator.scalarAt(hit);
      if (!std::isfinite(s)) continue;
      const double alpha = tf.alphaAt(s);
      if (!(alpha > 0)) continue;
      // alpha is the opacity of a length dt; rescale to h through the optical depth (log1p and
      // expm1 keep small alphas and short steps accurate).
      const double a = alpha >= 1 ? 1.0 : -std::expm1(std::log1p(-alpha) * h / dt);
      color += tf.colorAt(s) * (a * transmittance);
      transmittance *= 1 - a;
      if (transmittance < kMinTransmittance) break;
    }
    return color + background * transmittance;
  }
};

}  // namespace

double defaultReferenceStep(std::span<const Partition> parts) {
  std::vector<double> edges;
  for (const Partition& part : parts)
    for (size_t c = 0; c < part.cellCount(); ++c) {
      const auto ids = part.cellNodes(c);
      edges.push_back(glm::length(part.points[ids[1]] - part.points[ids[0]]));
    }
  if (edges.empty()) return 0;
  auto mid = edges.begin() + std::ptrdiff_t(edges.size() / 2);
  std::nth_element(edges.begin(), mid, edges.end());
  return 0.25 * *mid;
}

RadianceImage renderReferenceRadiance(std::span<const Partition> parts, const TransferFunction& tf,
                                      const View& view, const glm::dvec3& background, double dt,
                                      const ReferenceOptions& options) {
  TESSERA_CHECK(dt > 0);
  TESSERA_CHECK(options.supersample >= 1);
  for (const Partition& part : parts) TESSERA_CHECK_EQ(part.scalars.size(), part.points.size());

  RadianceImage image;
  image.width = view.width();
  image.height = view.height();
  image.rgb.assign(size_t(image.width) * size_t(image.height), background);

  const SceneLocator locator(parts);
  if (locator.bounds().empty()) return image;
  double step = options.step > 0 ? options.step : defaultReferenceStep(parts);
  // Zero-sized cells only: any positive step samples them.
  if (!(step > 0)) step = std::max(locator.bounds().diagonal(), 1e-300);
  const RayCaster caster{locator, tf, background, dt, step};

  const int n = options.supersample;
  const int threads =
      options.threads > 0 ? options.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  auto work = [&](int first_row) {
    for (int y = first_row; y < image.height; y += threads)
      for (int x = 0; x < image.width; ++x) {
        glm::dvec3 sum(0.0);
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) {
            glm::dvec3 origin, dir;
            view.ray(x + (i + 0.5) / n, y + (j + 0.5) / n, origin, dir);
            sum += caster.trace(origin, dir);
          }
        image.rgb[size_t(y) * size_t(image.width) + size_t(x)] = sum / double(n * n);
      }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
  return image;
}

uint8_t quantize(double value) {
  const double v = std::clamp(std::isnan(value) ? 0.0 : value, 0.0, 1.0);
  return uint8_t(v * 255.0 + 0.5);
}

Image quantize(const RadianceImage& radiance) {
  Image image(radiance.width, radiance.height);
  for (size_t i = 0; i < radiance.rgb.size(); ++i)
    for (int c = 0; c < 3; ++c) image.rgb[3 * i + size_t(c)] = quantize(radiance.rgb[i][c]);
  return image;
}

Image renderReference(std::span<const Partition> parts, const TransferFunction& tf, const View& view,
                      const glm::dvec3& background, double dt, const ReferenceOptions& options) {
  return quantize(renderReferenceRadiance(parts, tf, view, background, dt, options));
}

}  // namespace tessera
