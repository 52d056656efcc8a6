#include "compute/projection/projector.h"

#include <algorithm>

namespace tessera {

uint32_t packColor(const glm::dvec3& rgb) {
  auto q = [](double c) { return uint32_t(std::clamp(c, 0.0, 1.0) * 255.0 + 0.5); };
  return (q(rgb.x) << 16) | (q(rgb.y) << 8) | q(rgb.z);
}

}  // namespace tessera
