// The number of particles in a cell (paper eqs. 8 and 9).
//
// N = integral over the cell of rho(x) dV with rho = min(tau(s(x)), tau_max) / (A dt) (eqs. 6-7, see
// density.h), tau_max = A dt rho_max. The integral is exact for tetrahedra (s linear, tau piecewise
// linear: tet_integral.h). Other cells use the exact form when min(tau, tau_max) is linear over the
// cell's scalar range (then E[g(s)] = g(E[s]) with E[s] by Gauss quadrature), and otherwise a
// decomposition into tetrahedra of an adaptive parametric subdivision (hexahedra) or of the cell
// itself (wedges, pyramids), rescaled to the cell's exact volume.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "common/model/mesh.h"
#include "compute/model/optical_depth_table.h"

namespace tessera {

struct DensityParams {
  double cross_section = 1;  // A = (l / L)^2
  double dt = 1;             // the transfer function's reference length
  double tau_cap = 1;        // A dt rho_max: optical depth per dt where the hard-core clamp starts
};

// Accuracy of non-tetrahedral counts: an error below kCountTolerance particles, or below
// kRelativeCountTolerance of the count, is accepted. Hexahedra whose density is not close enough to
// linear in s are split into k^3 sub-cells of 6 tetrahedra each, k doubling up to kMaxHexSubdivision
// until two levels agree within that accuracy.
inline constexpr double kCountTolerance = 0.01;
inline constexpr double kRelativeCountTolerance = 2e-3;
inline constexpr int kMaxHexSubdivision = 8;

// Expected particle count of one cell (eq. 8). `volume` is the cell's physical volume (> 0).
double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, const OpticalDepthTable& tau, const DensityParams& density);
// The same with the volume mean of the scalar over the cell already known (the generator has it).
double expectedParticleCount(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values,
                             double volume, double mean_scalar, const OpticalDepthTable& tau,
                             const DensityParams& density);

// Eq. 9: floor(N) + 1 with probability N - floor(N). `u` is uniform in (0, 1). 64-bit: a big cell at
// high opacity and L = 16 can need more than 2^31 particles.
inline uint64_t roundStochastically(double n, double u) {
  if (!(n > 0)) return 0;
  if (n >= 1.8e19) return UINT64_MAX;
  const double f = n - static_cast<double>(static_cast<uint64_t>(n));
  return static_cast<uint64_t>(n) + (u <= f && f > 0 ? 1 : 0);
}

}  // namespace tessera
