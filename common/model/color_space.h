// Colour interpolation in the spaces ParaView colour maps name (RGB, HSV, CIELAB, Moreland's diverging
// Msh space), so that a ParaView map can be turned into the piecewise-linear RGB our transfer
// functions use by sampling each segment in its own space.
#pragma once

#include <glm/vec3.hpp>

namespace tessera {

enum class ColorSpace { Rgb, Hsv, Lab, Diverging };

// Colour between `a` (t = 0) and `b` (t = 1), both sRGB in [0, 1], interpolated in `space`.
// Exact at the ends; the result is clamped to [0, 1]. `hsv_wrap` takes the short way round the hue
// circle (ParaView's HSVWrap).
glm::dvec3 interpolateColor(ColorSpace space, const glm::dvec3& a, const glm::dvec3& b, double t,
                            bool hsv_wrap = false);

// Conversions, exposed for tests. sRGB in [0, 1]; CIELAB with a D65 white point (L in [0, 100]).
glm::dvec3 rgbToLab(const glm::dvec3& rgb);
glm::dvec3 labToRgb(const glm::dvec3& lab);  // not clamped
glm::dvec3 rgbToHsv(const glm::dvec3& rgb);  // h, s, v each in [0, 1]
glm::dvec3 hsvToRgb(const glm::dvec3& hsv);

}  // namespace tessera
