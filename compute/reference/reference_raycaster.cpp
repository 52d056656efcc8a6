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

// Gauss-Legendre, 8 points on [-1, 1], for the tau-weighted colour of a step (and tau where alpha is
// nearly constant on a piece).
constexpr double kGaussX[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                               -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                               0.7966664774136267,  0.9602898564975363};
constexpr double kGaussW[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                               0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                               0.2223810344533745, 0.1012285362903763};

// One step of the ray: its mean optical depth per dt and the colour it emits.
struct StepMedium {
  double tau = 0;  // mean of -ln(1 - alpha(s)) over the step (infinite where alpha = 1)
  glm::dvec3 color{0.0};
};

struct RayCaster {
  const SceneLocator& locator;
  const TransferFunction& tf;
  const std::vector<double>& knots;  // the TF's opacity points
  const glm::dvec3 background;
  const double dt, step_length;

  static double depthOf(double alpha) { return alpha >= 1 ? INFINITY : -std::log1p(-alpha); }

  // The medium of a step whose scalar goes linearly from sa to sb. Without an opacity point strictly
  // between them, alpha is linear on the step and its midpoint value is a second-order rule (the
  // textbook ray caster). With points inside (a spike or step narrower than the step), each linear
  // piece of alpha is integrated by 8-point Gauss, and the colour is the tau-weighted mean: a feature
  // of any width is counted from its width, as the particle model counts it.
  StepMedium medium(double sa, double sb) const {
    const double lo = std::min(sa, sb), hi = std::max(sa, sb);
    auto first = std::upper_bound(knots.begin(), knots.end(), lo);
    if (first == knots.end() || !(*first < hi)) {
      const double s = 0.5 * (sa + sb);
      return {depthOf(tf.alphaAt(s)), tf.colorAt(s)};
    }
    double tau_sum = 0, weight_sum = 0;
    glm::dvec3 color_sum(0.0);
    bool opaque = false;
    double a = lo;
    for (auto it = first;; ++it) {
      const double b = (it != knots.end() && *it < hi) ? *it : hi;
      if (b > a) {
        // alpha is linear on [a, b]: with beta = 1 - alpha, the integral of -ln(beta) ds is
        // -(b - a) (G(beta_b) - G(beta_a)) / (beta_b - beta_a), G(beta) = beta ln beta - beta (finite
        // even where alpha reaches 1). Nearly constant alpha: 8-point Gauss instead (no cancellation).
        const double beta_a = 1 - tf.alphaAt(a + 1e-12 * (b - a)),
                     beta_b = 1 - tf.alphaAt(b - 1e-12 * (b - a));
        const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
        double gauss_tau = 0;
        for (int q = 0; q < 8; ++q) {
          const double s = mid + half * kGaussX[q];
          const double alpha = tf.alphaAt(s);
          if (alpha >= 1) opaque = true;
          const double t = depthOf(std::min(alpha, 1.0 - 1e-16)) * kGaussW[q] * half;
          gauss_tau += t;
          color_sum += tf.colorAt(s) * t;
        }
        weight_sum += gauss_tau;
        if (std::abs(beta_b - beta_a) > 1e-3) {
          auto G = [](double beta) { return beta > 0 ? beta * std::log(beta) - beta : 0.0; };
          tau_sum += -(b - a) * (G(beta_b) - G(beta_a)) / (beta_b - beta_a);
        } else {
          tau_sum += gauss_tau;
        }
      }
      if (b >= hi) break;
      a = b;
    }
    StepMedium m;
    m.tau = opaque ? INFINITY : tau_sum / (hi - lo);
    m.color = weight_sum > 0 ? color_sum / weight_sum : tf.colorAt(0.5 * (sa + sb));
    return m;
  }

  // True if alpha deviates from its chord over [lo, hi] by more than 1e-3 at a transfer-function
  // point inside: a feature narrower than the scalar interval, which one midpoint sample would miss or
  // over-weight. Smooth transfer functions never trigger it on short steps.
  bool narrowFeature(double lo, double hi) const {
    auto it = std::upper_bound(knots.begin(), knots.end(), lo);
    if (it == knots.end() || !(*it < hi)) return false;
    const double alo = tf.alphaAt(lo), ahi = tf.alphaAt(hi);
    for (; it != knots.end() && *it < hi; ++it) {
      const double chord = alo + (*it - lo) / (hi - lo) * (ahi - alo);
      if (std::abs(tf.alphaAt(*it) - chord) > 1e-3) return true;
    }
    return false;
  }

  // A point of the ray: inside a cell with a finite scalar, or not.
  struct Sample {
    bool inside = false;
    CellHit hit;
    double s = 0;
  };
  Sample sample(const glm::dvec3& x, const Sample* hint) const {
    Sample out;
    const bool use_hint = hint && hint->inside;
    if (!locator.locate(x, out.hit, use_hint ? &hint->hit : nullptr)) return out;
    out.s = locator.scalarAt(out.hit);
    out.inside = std::isfinite(out.s);
    return out;
  }
  static bool sameCell(const Sample& a, const Sample& b) {
    return a.inside && b.inside && a.hit.part == b.hit.part && a.hit.cell == b.hit.cell;
  }

  struct Accumulator {
    glm::dvec3 color{0.0};
    double transmittance = 1.0;
    void add(const StepMedium& m, double h, double dt) {
      if (!(m.tau > 0)) return;
      // alpha is the opacity of a length dt; over h the optical depth is tau h / dt (expm1 keeps
      // small alphas and short steps accurate).
      const double a = std::isinf(m.tau) ? 1.0 : -std::expm1(-m.tau * h / dt);
      color += m.color * (a * transmittance);
      transmittance *= 1 - a;
    }
  };

  // Composites the step [ta, tb] with end samples a and b. Inside one cell the scalar is taken as
  // linear between the ends (exact in tetrahedra). A step crossing cells samples its midpoint; where a
  // narrow feature lies between the scalars it sees, it is halved, up to kMaxHalvings times, so that
  // its parts fall inside single cells. A part still crossing cells then is taken as linear too if the
  // field is continuous there (its scalar range shrank with the halvings), and as its midpoint value
  // if the field jumps (partitions whose values differ on a shared face).
  static constexpr int kMaxHalvings = 6;
  void step(const glm::dvec3& origin, const glm::dvec3& dir, double ta, const Sample& a, double tb,
            const Sample& b, int depth, double range0, Accumulator& acc) const {
    const double h = tb - ta;
    auto linear = [&] {
      const double lo = std::min(a.s, b.s), hi = std::max(a.s, b.s);
      if (narrowFeature(lo, hi)) {
        acc.add(medium(a.s, b.s), h, dt);
      } else {
        const double s = 0.5 * (a.s + b.s);
        acc.add({depthOf(tf.alphaAt(s)), tf.colorAt(s)}, h, dt);
      }
    };
    if (sameCell(a, b)) return linear();
    if (depth == 0) range0 = std::abs(b.s - a.s);
    if (depth == kMaxHalvings && a.inside && b.inside && std::abs(b.s - a.s) <= 4.0 * range0 / (1 << depth))
      return linear();
    const double tm = 0.5 * (ta + tb);
    const Sample m = sample(origin + dir * tm, a.inside ? &a : &b);
    if (!m.inside) return;  // outside every cell: contributes nothing
    if (depth < kMaxHalvings && a.inside && b.inside &&
        narrowFeature(std::min({a.s, m.s, b.s}), std::max({a.s, m.s, b.s}))) {
      step(origin, dir, ta, a, tm, m, depth + 1, range0, acc);
      step(origin, dir, tm, m, tb, b, depth + 1, range0, acc);
      return;
    }
    acc.add({depthOf(tf.alphaAt(m.s)), tf.colorAt(m.s)}, h, dt);
  }

  glm::dvec3 trace(const glm::dvec3& origin, const glm::dvec3& dir) const {
    double t0 = 0, t1 = 0;
    if (!clipToBox(locator.bounds(), origin, dir, t0, t1)) return background;
    // Equal steps that exactly tile [t0, t1], so a constant medium is integrated without error.
    const double length = t1 - t0;
    const double n_steps = std::ceil(length / step_length);
    const uint64_t n = uint64_t(std::max(1.0, n_steps));
    const double h = length / double(n);
    Accumulator acc;
    Sample prev = sample(origin + dir * t0, nullptr);
    for (uint64_t k = 0; k < n; ++k) {
      const double ta = t0 + double(k) * h, tb = t0 + double(k + 1) * h;
      const Sample next = sample(origin + dir * tb, &prev);
      step(origin, dir, ta, prev, tb, next, 0, 0.0, acc);
      prev = next;
      if (acc.transmittance < kMinTransmittance) break;
    }
    return acc.color + background * acc.transmittance;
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
  const std::vector<double> knots = tf.opacityKnots();
  const RayCaster caster{locator, tf, knots, background, dt, step};
  image.cells_invalid = locator.invalidCells();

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
