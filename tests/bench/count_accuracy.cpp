// count_accuracy: the full count of hexahedra (adaptiveCount) against midpoint references on random
// distorted cells, per transfer function: how many cells the octants count (the others take a
// polynomial or the line rule), how many of those miss the reference by more than twice the count's
// tolerance plus the reference's own error, the worst miss in tolerances, and the time of all counts.
// A benchmark, not a test (adaptive_count_test holds small versions of it that assert).
//
// Usage: count_accuracy [cells] [jitter] [trend] [noise] [--near] [--cap C]
//   cells  random hexahedra per transfer function (default 1000)
//   jitter each node moved by up to jitter / 2 of the edge per axis (default 0.5)
//   trend  the field's linear trend across the cell (default 1.2) ...
//   noise  ... plus a random value per node of up to noise / 2 (default 0.3), clamped to [0, 1]
//   --near in perspective, cells 0.4 across at up to 0.8 of their distance (else orthographic)
//   --cap  the hard-core clamp's cap (eq. 7) at tau = C (perspective: at 1.75 from the eye, the
//          cells' distance; its own lower bound over each cell is the count's cap_lo); default none
// The "opaque" TF's cells are instead at the opaque end of a ramp to alpha = 1 (each node there with
// probability 1/2, else up to 0.15 below it); its reference is extrapolated as O(1/m) (tau's log
// singularity on faces), the others' as O(1/m^2). The references: the midpoint rule at m = 40 and 80 of
// the table's tau, the view's density at each point.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "common/base/counter_rng.h"
#include "common/model/camera.h"
#include "compute/model/adaptive_count.h"
#include "compute/model/cell_geometry.h"
#include "compute/model/particle_count.h"
#include "compute/model/view_density.h"
#include "tests/support/count_reference.h"
#include "tests/support/test_tf.h"

using namespace tessera;

int main(int argc, char** argv) {
  bool near = false;
  double cap = INFINITY;
  std::vector<double> numbers;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--near") == 0)
      near = true;
    else if (std::strcmp(argv[i], "--cap") == 0 && i + 1 < argc)
      cap = std::atof(argv[++i]);
    else
      numbers.push_back(std::atof(argv[i]));
  }
  const int cells = numbers.size() > 0 ? int(numbers[0]) : 1000;
  const double jitter = numbers.size() > 1 ? numbers[1] : 0.5,
               trend_scale = numbers.size() > 2 ? numbers[2] : 1.2,
               noise = numbers.size() > 3 ? numbers[3] : 0.3;
  const std::vector<std::pair<std::string, std::vector<TfOpacityPoint>>> tfs = {
      {"kink", {{0.0, 0.0}, {0.5, 0.3}, {1.0, 0.05}}},
      {"spike", {{0.0, 0.0}, {0.45, 0.0}, {0.5, 0.8}, {0.55, 0.0}, {1.0, 0.0}}},
      {"zigzag", {{0, 0.1}, {0.2, 0.6}, {0.4, 0.05}, {0.6, 0.7}, {0.8, 0.2}, {1, 0.5}}},
      {"opaque", {{0, 0}, {1, 1}}}};
  const View view = test::perspectiveView();
  // cap = L k dt / |d| (view_density.h): dt chosen for the cap asked at |d| = 1.75.
  const double k = 1.0 / view.pixelLength(1.0);
  const ViewDensity perspective(view, 4, std::isfinite(cap) ? cap * 1.75 / (4 * k) : 0.1);
  constexpr double kInv = 500.0;
  std::printf("%d cells per TF, jitter %g, trend %g, noise %g, %s, cap %g\n", cells, jitter, trend_scale,
              noise, near ? "perspective, near" : "orthographic", cap);
  for (const auto& [name, pts] : tfs) {
    const OpticalDepthTable tau(test::makeTf(pts));
    const bool opaque = name == "opaque";
    CellRandom rng(31, 7, 0);
    int octants = 0, off = 0;
    double worst = 0, seconds = 0;
    for (int t = 0; t < cells; ++t) {
      std::vector<glm::dvec3> x(8);
      std::vector<double> s(8);
      const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
      const glm::dvec3 trend(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      for (size_t i = 0; i < 8; ++i) {
        const glm::dvec3 c(kCube[i][0], kCube[i][1], kCube[i][2]);
        const glm::dvec3 j(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
        x[i] = (near ? 0.4 : 1.0) * (c + jitter * j);
        if (opaque)
          s[i] = rng.uniform() < 0.5 ? 1.0 : 1.0 - 0.15 * rng.uniform();
        else
          s[i] = std::clamp(
              0.5 + trend_scale * glm::dot(trend, c - glm::dvec3(0.5)) + noise * (rng.uniform() - 0.5), 0.0,
              1.0);
      }
      if (!geom::isValid(CellType::Hexahedron, x)) continue;
      CountDensity density;
      density.uniform = {kInv, kInv * cap};
      double cap_lo = cap;
      if (near) {
        density.view = &perspective;
        density.origin =
            glm::dvec3(0.1 + 0.4 * rng.uniform(), 0.1 + 0.4 * rng.uniform(), 0.5 * rng.uniform());
        std::array<glm::dvec3, 8> corners;
        for (size_t i = 0; i < 8; ++i) corners[i] = density.origin + x[i];
        cap_lo = perspective.over(corners).cap_lo;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const CellCount count =
          adaptiveCount(CellShape{CellType::Hexahedron, x, s, glm::dvec3(0)}, tau, density, cap_lo);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (count.line_rule || count.subdivision <= 1) continue;  // only the octants' counts
      const double r40 = test::midpointCount(x, s, tau, density, 40),
                   r80 = test::midpointCount(x, s, tau, density, 80);
      const double ref = opaque ? 2 * r80 - r40 : (4 * r80 - r40) / 3, error = std::abs(r80 - r40);
      if (!(ref > 1)) continue;
      ++octants;
      const double miss = (std::abs(count.expected - ref) - error) / countTolerance(ref);
      worst = std::max(worst, miss);
      off += miss > 2;
    }
    std::printf(
        "%-7s counted by the octants %4d, off by more than 2 tolerances %3d, worst %6.2f, all %d counts "
        "%7.3f s\n",
        name.c_str(), octants, off, worst, cells, seconds);
  }
  return 0;
}
