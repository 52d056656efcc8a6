// Transfer functions: scalar -> (colour, opacity), piecewise linear, plus the reference length dt.
//
// `alpha` is the opacity of a ray segment of object-space length dt (DESIGN.md section 2): both the
// particle model (eq. 6) and the reference ray caster use this convention.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace tessera {

struct TfColorPoint {
  double s;        // scalar value (data units after resolveRange())
  glm::dvec3 rgb;  // each in [0, 1]
};
struct TfOpacityPoint {
  double s;
  double alpha;  // in [0, 1]
};

class TransferFunction {
 public:
  std::string name;
  std::vector<TfColorPoint> color;      // sorted by s, at least one point
  std::vector<TfOpacityPoint> opacity;  // sorted by s, at least one point
  // Points given in [0, 1] relative to the field's range (true) or in data units (false).
  bool relative = true;
  double dt = 0.0;                       // reference length in object space; 0 means "derive from the data"
  std::optional<glm::dvec3> background;  // image background, if the TF sets one

  // Maps relative points onto [smin, smax] (no-op for data-unit TFs). Call once the field's range
  // is known. For a constant field (smin == smax) the points map onto [smin - 0.5, smin + 0.5], so the
  // field sits at the middle of the transfer function.
  void resolveRange(double smin, double smax);

  // Piecewise-linear interpolation; values outside the first/last point take the end values.
  glm::dvec3 colorAt(double s) const;
  double alphaAt(double s) const;
  // Scalars where the opacity function has a kink (its points), sorted.
  std::vector<double> opacityKnots() const;

  // Loads the project's JSON or ParaView's exported colour-map JSON (detected from the content).
  // Errors name the file and the key. `name_or_path` may also be a preset name (see presetNames()).
  static TransferFunction load(const std::string& name_or_path);
  static TransferFunction fromJson(const std::string& text, const std::string& source_name);
  static std::vector<std::string> presetNames();
  static TransferFunction preset(const std::string& name);  // throws InputError for unknown names
};

}  // namespace tessera
