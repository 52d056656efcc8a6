// How a cell's particle count is drawn from its expected count N (compute/model/particle_count.h
// draws it). Here, below the particle model, because the scene rules and the frame spec carry it.
#pragma once

#include <optional>
#include <string>

namespace tessera {

enum class CountMode {
  Poisson,  // Poisson(N): the particles form the Poisson process eq. 4 assumes (the default)
  Paper,    // eq. 9: floor(N) + 1 with probability N - floor(N) (same mean, too opaque on fine meshes)
};

inline const char* toString(CountMode mode) {
  return mode == CountMode::Paper ? "paper" : "poisson";
}
inline std::optional<CountMode> countModeFromString(const std::string& name) {
  if (name == "poisson") return CountMode::Poisson;
  if (name == "paper") return CountMode::Paper;
  return std::nullopt;
}

}  // namespace tessera
