// Colour-space conversions and interpolation (sRGB, HSV, CIELAB D65, Moreland's Msh for diverging
// maps: K. Moreland, "Diverging Color Maps for Scientific Visualization", 2009).
#include "common/model/color_space.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/common.hpp>

namespace tessera {
namespace {

constexpr double kPi = std::numbers::pi;

double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double linearToSrgb(double c) {
  if (c <= 0.0031308) return 12.92 * c;
  return 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

// D65 reference white.
constexpr double kXn = 0.95047, kYn = 1.0, kZn = 1.08883;
constexpr double kDelta = 6.0 / 29.0;

double labF(double t) {
  return t > kDelta * kDelta * kDelta ? std::cbrt(t) : t / (3.0 * kDelta * kDelta) + 4.0 / 29.0;
}
double labFInverse(double u) {
  return u > kDelta ? u * u * u : 3.0 * kDelta * kDelta * (u - 4.0 / 29.0);
}

glm::dvec3 clamp01(const glm::dvec3& c) {
  return glm::clamp(c, glm::dvec3(0.0), glm::dvec3(1.0));
}

// Msh is CIELAB in polar form: M = |Lab|, s = angle from the L axis (saturation), h = hue angle.
struct Msh {
  double m, s, h;
};
Msh labToMsh(const glm::dvec3& lab) {
  const double m = std::sqrt(lab.x * lab.x + lab.y * lab.y + lab.z * lab.z);
  const double s = m > 0.0 ? std::acos(std::clamp(lab.x / m, -1.0, 1.0)) : 0.0;
  return {m, s, std::atan2(lab.z, lab.y)};
}
glm::dvec3 mshToLab(const Msh& c) {
  return {c.m * std::cos(c.s), c.m * std::sin(c.s) * std::cos(c.h), c.m * std::sin(c.s) * std::sin(c.h)};
}

double angleDifference(double a, double b) {
  double d = std::fabs(a - b);
  d = std::fmod(d, 2.0 * kPi);
  return d > kPi ? 2.0 * kPi - d : d;
}

// When interpolating from a saturated to an unsaturated colour the hue of the unsaturated end is
// undefined; Moreland spins it so that the path stays perceptually even (his eq. in section 4).
double adjustHue(const Msh& saturated, double unsaturated_m) {
  if (saturated.m >= unsaturated_m - 0.1) return saturated.h;
  const double spin = saturated.s * std::sqrt(unsaturated_m * unsaturated_m - saturated.m * saturated.m) /
                      (saturated.m * std::sin(saturated.s));
  return saturated.h > -0.3 * kPi ? saturated.h + spin : saturated.h - spin;
}

glm::dvec3 interpolateDiverging(const glm::dvec3& a, const glm::dvec3& b, double t) {
  Msh m1 = labToMsh(rgbToLab(a));
  Msh m2 = labToMsh(rgbToLab(b));
  constexpr double kUnsaturated = 0.05;
  // Two distinct saturated hues: pass through an unsaturated (white) midpoint instead of a muddy blend.
  if (m1.s > kUnsaturated && m2.s > kUnsaturated && angleDifference(m1.h, m2.h) > kPi / 3.0) {
    const double m_mid = std::max({m1.m, m2.m, 88.0});
    if (t < 0.5) {
      m2 = {m_mid, 0.0, 0.0};
      t = 2.0 * t;
    } else {
      m1 = {m_mid, 0.0, 0.0};
      t = 2.0 * t - 1.0;
    }
  }
  if (m1.s < kUnsaturated && m2.s > kUnsaturated) {
    m1.h = adjustHue(m2, m1.m);
  } else if (m2.s < kUnsaturated && m1.s > kUnsaturated) {
    m2.h = adjustHue(m1, m2.m);
  }
  const Msh m{(1 - t) * m1.m + t * m2.m, (1 - t) * m1.s + t * m2.s, (1 - t) * m1.h + t * m2.h};
  return labToRgb(mshToLab(m));
}

}  // namespace

glm::dvec3 rgbToLab(const glm::dvec3& rgb) {
  const double r = srgbToLinear(rgb.x), g = srgbToLinear(rgb.y), b = srgbToLinear(rgb.z);
  const double x = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
  const double y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
  const double fx = labF(x / kXn), fy = labF(y / kYn), fz = labF(z / kZn);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

glm::dvec3 labToRgb(const glm::dvec3& lab) {
  const double fy = (lab.x + 16.0) / 116.0;
  const double fx = fy + lab.y / 500.0;
  const double fz = fy - lab.z / 200.0;
  const double x = kXn * labFInverse(fx), y = kYn * labFInverse(fy), z = kZn * labFInverse(fz);
  const double r = 3.2404542 * x - 1.5371385 * y - 0.4985314 * z;
  const double g = -0.9692660 * x + 1.8760108 * y + 0.0415560 * z;
  const double b = 0.0556434 * x - 0.2040259 * y + 1.0572252 * z;
  return {linearToSrgb(r), linearToSrgb(g), linearToSrgb(b)};
}

glm::dvec3 rgbToHsv(const glm::dvec3& rgb) {
  const double mx = std::max({rgb.x, rgb.y, rgb.z});
  const double mn = std::min({rgb.x, rgb.y, rgb.z});
  const double d = mx - mn;
  double h = 0.0;
  if (d > 0.0) {
    if (mx == rgb.x) {
      h = (rgb.y - rgb.z) / d;
    } else if (mx == rgb.y) {
      h = 2.0 + (rgb.z - rgb.x) / d;
    } else {
      h = 4.0 + (rgb.x - rgb.y) / d;
    }
    h /= 6.0;
    if (h < 0.0) h += 1.0;
  }
  return {h, mx > 0.0 ? d / mx : 0.0, mx};
}

glm::dvec3 hsvToRgb(const glm::dvec3& hsv) {
  const double h6 = (hsv.x - std::floor(hsv.x)) * 6.0;
  const double s = hsv.y, v = hsv.z;
  const int sector = std::min(5, static_cast<int>(h6));
  const double f = h6 - sector;
  const double p = v * (1 - s), q = v * (1 - s * f), u = v * (1 - s * (1 - f));
  switch (sector) {
    case 0:
      return {v, u, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, u};
    case 3:
      return {p, q, v};
    case 4:
      return {u, p, v};
    default:
      return {v, p, q};
  }
}

glm::dvec3 interpolateColor(ColorSpace space, const glm::dvec3& a, const glm::dvec3& b, double t,
                            bool hsv_wrap) {
  // The ends are returned as given so that control points survive the round trip through a space exactly.
  if (t <= 0.0) return a;
  if (t >= 1.0) return b;
  switch (space) {
    case ColorSpace::Rgb:
      return a + (b - a) * t;
    case ColorSpace::Lab:
      return clamp01(labToRgb(rgbToLab(a) + (rgbToLab(b) - rgbToLab(a)) * t));
    case ColorSpace::Hsv: {
      glm::dvec3 h1 = rgbToHsv(a), h2 = rgbToHsv(b);
      if (hsv_wrap && std::fabs(h1.x - h2.x) > 0.5) (h1.x > h2.x ? h1.x : h2.x) -= 1.0;
      glm::dvec3 h = h1 + (h2 - h1) * t;
      if (h.x < 0.0) h.x += 1.0;
      return clamp01(hsvToRgb(h));
    }
    case ColorSpace::Diverging:
      return clamp01(interpolateDiverging(a, b, t));
  }
  return a + (b - a) * t;
}

}  // namespace tessera
