// Tests of the linear cell geometry: shape functions, Jacobians, volumes, validity, inverse map.
#include "compute/model/cell_geometry.h"

#include <cmath>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include "support/catch.h"

using namespace tessera;
using namespace tessera::geom;

namespace {

const CellType kAllTypes[] = {CellType::Tetra, CellType::Hexahedron, CellType::Wedge, CellType::Pyramid};

// Reference cells in VTK node order and orientation.
std::vector<glm::dvec3> unitCell(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    case CellType::Hexahedron:
      return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    case CellType::Wedge:
      // VTK: the base (0,1,2) by the right-hand rule faces away from the top (3,4,5).
      return {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}};
    case CellType::Pyramid:
      return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  }
  return {};
}

double unitVolume(CellType type) {
  switch (type) {
    case CellType::Tetra:
      return 1.0 / 6.0;
    case CellType::Hexahedron:
      return 1.0;
    case CellType::Wedge:
      return 0.5;
    case CellType::Pyramid:
      return 1.0 / 3.0;
  }
  return 0;
}

// A uniformly random point of the parametric domain (rejection from the unit cube).
glm::dvec3 randomParametric(CellType type, std::mt19937_64& rng, double margin = 0) {
  std::uniform_real_distribution<double> u(margin, 1 - margin);
  for (;;) {
    const glm::dvec3 p(u(rng), u(rng), u(rng));
    if (insideParametric(type, p, -margin)) return p;
  }
}

// The unit cell with every node moved by up to `amount` in each coordinate (non-planar faces).
std::vector<glm::dvec3> distortedCell(CellType type, std::mt19937_64& rng, double amount) {
  std::uniform_real_distribution<double> d(-amount, amount);
  auto nodes = unitCell(type);
  for (auto& n : nodes) n += glm::dvec3(d(rng), d(rng), d(rng));
  return nodes;
}

double signedTetVolume(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  return glm::dot(glm::cross(b - a, c - a), d - a) / 6.0;
}

}  // namespace

TEST_CASE("Shape functions sum to one everywhere in every cell type", "[cell_geometry]") {
  std::mt19937_64 rng(1);
  for (CellType type : kAllTypes) {
    for (int k = 0; k < 200; ++k) {
      const glm::dvec3 p = randomParametric(type, rng);
      double n[kMaxNodes];
      shapeFunctions(type, p, n);
      double sum = 0;
      for (int i = 0; i < nodeCount(type); ++i) sum += n[i];
      INFO(cellTypeName(type));
      CHECK(sum == Approx(1.0).margin(1e-14));
    }
  }
}

TEST_CASE("Shape functions are one at their own node and zero at the others", "[cell_geometry]") {
  for (CellType type : kAllTypes) {
    // With the unit cell, the node positions are the parametric corners (the pyramid's apex is w = 1).
    const auto nodes = unitCell(type);
    for (int i = 0; i < nodeCount(type); ++i) {
      glm::dvec3 corner = nodes[i];
      if (type == CellType::Pyramid && i == 4) corner = {0.5, 0.5, 1};
      double n[kMaxNodes];
      shapeFunctions(type, corner, n);
      for (int j = 0; j < nodeCount(type); ++j) {
        INFO(cellTypeName(type) << " node " << i << " function " << j);
        CHECK(n[j] == Approx(i == j ? 1.0 : 0.0).margin(1e-14));
      }
      // The map sends each corner to its node.
      const glm::dvec3 x = toPhysical(type, nodes, corner);
      CHECK(glm::length(x - nodes[i]) < 1e-14);
    }
  }
}

TEST_CASE("Shape derivatives agree with central finite differences", "[cell_geometry]") {
  std::mt19937_64 rng(2);
  const double h = 1e-6;
  for (CellType type : kAllTypes) {
    for (int k = 0; k < 50; ++k) {
      const glm::dvec3 p = randomParametric(type, rng, 0.01);
      double d[3 * kMaxNodes];
      shapeDerivatives(type, p, d);
      for (int axis = 0; axis < 3; ++axis) {
        glm::dvec3 pp = p, pm = p;
        pp[axis] += h;
        pm[axis] -= h;
        double np[kMaxNodes], nm[kMaxNodes];
        shapeFunctions(type, pp, np);
        shapeFunctions(type, pm, nm);
        for (int i = 0; i < nodeCount(type); ++i) {
          INFO(cellTypeName(type) << " node " << i << " axis " << axis);
          CHECK(d[3 * i + axis] == Approx((np[i] - nm[i]) / (2 * h)).margin(1e-8));
        }
      }
    }
  }
}

TEST_CASE("The Jacobian agrees with finite differences of the map on distorted cells", "[cell_geometry]") {
  std::mt19937_64 rng(3);
  const double h = 1e-6;
  for (CellType type : kAllTypes) {
    const auto nodes = distortedCell(type, rng, 0.2);
    for (int k = 0; k < 20; ++k) {
      const glm::dvec3 p = randomParametric(type, rng, 0.01);
      const glm::dmat3 j = jacobian(type, nodes, p);
      for (int axis = 0; axis < 3; ++axis) {
        glm::dvec3 pp = p, pm = p;
        pp[axis] += h;
        pm[axis] -= h;
        const glm::dvec3 fd = (toPhysical(type, nodes, pp) - toPhysical(type, nodes, pm)) / (2 * h);
        INFO(cellTypeName(type) << " axis " << axis);
        CHECK(glm::length(j[axis] - fd) < 1e-8);
      }
    }
  }
}

TEST_CASE("Interpolation reproduces a linear field exactly", "[cell_geometry]") {
  std::mt19937_64 rng(4);
  auto field = [](const glm::dvec3& x) { return 2.0 + 3.0 * x.x - 1.5 * x.y + 0.25 * x.z; };
  for (CellType type : kAllTypes) {
    // Affine images of the unit cells: every shape function family reproduces linear fields there.
    const glm::dmat3 a(1.2, 0.1, -0.2, 0.3, 0.9, 0.1, 0.0, -0.2, 1.4);
    auto nodes = unitCell(type);
    for (auto& n : nodes) n = a * n + glm::dvec3(5, -2, 1);
    std::vector<double> values;
    for (const auto& n : nodes) values.push_back(field(n));
    for (int k = 0; k < 50; ++k) {
      const glm::dvec3 p = randomParametric(type, rng);
      INFO(cellTypeName(type));
      CHECK(interpolate(type, values, p) == Approx(field(toPhysical(type, nodes, p))).margin(1e-12));
    }
  }
}

TEST_CASE("Unit cells have their exact volumes", "[cell_geometry]") {
  for (CellType type : kAllTypes) {
    INFO(cellTypeName(type));
    CHECK(volume(type, unitCell(type)) == Approx(unitVolume(type)).epsilon(1e-14));
    CHECK(isValid(type, unitCell(type)));
  }
}

TEST_CASE("Affine images of straight-sided cells have volume det(A) times the unit volume",
          "[cell_geometry]") {
  const glm::dmat3 a(2.0, 0.3, 0.1, -0.4, 1.5, 0.2, 0.3, 0.1, 0.7);
  const double det_a = glm::determinant(a);
  for (CellType type : kAllTypes) {
    auto nodes = unitCell(type);
    for (auto& n : nodes) n = a * n + glm::dvec3(-3, 4, 10);
    INFO(cellTypeName(type));
    CHECK(volume(type, nodes) == Approx(det_a * unitVolume(type)).epsilon(1e-13));
  }
  SECTION("a pyramid with an off-centre apex has volume base area x height / 3") {
    const std::vector<glm::dvec3> nodes{{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}, {5, -1, 4}};
    CHECK(volume(CellType::Pyramid, nodes) == Approx(2.0 * 3.0 * 4.0 / 3.0).epsilon(1e-14));
  }
  SECTION("a wedge with a slanted top has the volume of its tetrahedral decomposition") {
    const std::vector<glm::dvec3> n{{0, 0, 0},     {0, 2, 0},     {1, 0, 0},
                                    {0.2, 0.1, 1}, {0.2, 2.1, 1}, {1.2, 0.1, 1}};
    // A prism with translated (planar, parallel) ends is exactly three tetrahedra; its volume is
    // also base area (1) x height (1).
    const double ref = std::abs(signedTetVolume(n[0], n[1], n[2], n[3])) +
                       std::abs(signedTetVolume(n[1], n[2], n[3], n[4])) +
                       std::abs(signedTetVolume(n[2], n[3], n[4], n[5]));
    CHECK(ref == Approx(1.0).epsilon(1e-14));
    CHECK(volume(CellType::Wedge, n) == Approx(ref).epsilon(1e-13));
  }
}

TEST_CASE("A distorted hexahedron's volume matches a fine tetrahedral subdivision", "[cell_geometry]") {
  // Non-planar faces: the Gauss rule must still be exact; the reference is an independent
  // computation that splits the parametric cube into n^3 sub-cubes of 6 tetrahedra each, mapped
  // corner by corner (error O(1/n^2) from the curved faces).
  const std::vector<glm::dvec3> nodes{{0, 0, 0},        {1.3, 0.1, -0.2}, {1.1, 1.2, 0.3}, {-0.1, 0.9, 0.1},
                                      {0.2, -0.1, 1.1}, {0.9, 0.2, 0.8},  {1.4, 1.3, 1.5}, {0.1, 1.1, 0.9}};
  const double v = volume(CellType::Hexahedron, nodes);
  auto reference = [&](int n) {
    auto at = [&](int i, int j, int k) {
      return toPhysical(CellType::Hexahedron, nodes, glm::dvec3(i, j, k) / double(n));
    };
    double sum = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const glm::dvec3 c[8] = {
              at(i, j, k),     at(i + 1, j, k),     at(i + 1, j + 1, k),     at(i, j + 1, k),
              at(i, j, k + 1), at(i + 1, j, k + 1), at(i + 1, j + 1, k + 1), at(i, j + 1, k + 1)};
          // Six tetrahedra around the diagonal 0-6.
          sum += signedTetVolume(c[0], c[1], c[2], c[6]) + signedTetVolume(c[0], c[2], c[3], c[6]) +
                 signedTetVolume(c[0], c[3], c[7], c[6]) + signedTetVolume(c[0], c[7], c[4], c[6]) +
                 signedTetVolume(c[0], c[4], c[5], c[6]) + signedTetVolume(c[0], c[5], c[1], c[6]);
        }
    return sum;
  };
  const double r32 = reference(32), r64 = reference(64);
  // Richardson extrapolation of the O(1/n^2) subdivision error.
  const double extrapolated = (4 * r64 - r32) / 3;
  INFO("gauss " << v << " n=32 " << r32 << " n=64 " << r64 << " extrapolated " << extrapolated);
  CHECK(std::abs(v - r64) < 1e-4 * v);
  CHECK(std::abs(v - extrapolated) < 1e-8 * v);
}

TEST_CASE("Mirrored (inverted) cells have negative volume and are not valid", "[cell_geometry]") {
  for (CellType type : kAllTypes) {
    auto nodes = unitCell(type);
    for (auto& n : nodes) n.x = -n.x;
    INFO(cellTypeName(type));
    CHECK(volume(type, nodes) == Approx(-unitVolume(type)).epsilon(1e-14));
    CHECK_FALSE(isValid(type, nodes));
  }
  SECTION("a hexahedron with one corner pushed through the opposite face is not valid") {
    auto nodes = unitCell(CellType::Hexahedron);
    nodes[6] = {-0.5, -0.5, -0.5};
    CHECK_FALSE(isValid(CellType::Hexahedron, nodes));
  }
}

TEST_CASE("Flattened cells are not valid and have zero volume", "[cell_geometry]") {
  for (CellType type : kAllTypes) {
    auto nodes = unitCell(type);
    for (auto& n : nodes) n.z = 0.25;
    INFO(cellTypeName(type));
    CHECK(volume(type, nodes) == Approx(0.0).margin(1e-15));
    CHECK_FALSE(isValid(type, nodes));
  }
  SECTION("collapsed to a point") {
    const std::vector<glm::dvec3> nodes(8, glm::dvec3(1, 2, 3));
    CHECK_FALSE(isValid(CellType::Hexahedron, nodes));
  }
}

TEST_CASE("Small and far-away cells stay valid: the check is relative to the cell size", "[cell_geometry]") {
  // Edge 2^-20 (about 1e-6) at an offset of 1e7: the node coordinates are exact in double, so the
  // volume must be exact up to the round-off of differences taken relative to one node.
  const double size = 0x1p-20;
  for (CellType type : kAllTypes) {
    auto nodes = unitCell(type);
    for (auto& n : nodes) n = n * size + glm::dvec3(1e7, -1e7, 1e7);
    INFO(cellTypeName(type));
    CHECK(isValid(type, nodes));
    CHECK(volume(type, nodes) == Approx(unitVolume(type) * size * size * size).epsilon(1e-12));
  }
}

TEST_CASE("toParametric inverts toPhysical on distorted cells", "[cell_geometry]") {
  std::mt19937_64 rng(5);
  for (CellType type : kAllTypes) {
    for (int c = 0; c < 20; ++c) {
      const auto nodes = distortedCell(type, rng, 0.15);
      REQUIRE(isValid(type, nodes));
      for (int k = 0; k < 50; ++k) {
        const glm::dvec3 p = randomParametric(type, rng);
        glm::dvec3 q(-1);
        INFO(cellTypeName(type) << " p " << p.x << " " << p.y << " " << p.z);
        REQUIRE(toParametric(type, nodes, toPhysical(type, nodes, p), q));
        // The pyramid's (u, v) are undetermined at the apex; elsewhere the map is one-to-one.
        CHECK(glm::length(q - p) < 1e-9 / std::max(1e-3, 1 - p.z));
      }
    }
  }
  SECTION("with coordinates offset by 1e7") {
    auto nodes = distortedCell(CellType::Hexahedron, rng, 0.15);
    for (auto& n : nodes) n += glm::dvec3(1e7, 1e7, -1e7);
    const glm::dvec3 p(0.3, 0.7, 0.2);
    glm::dvec3 q;
    REQUIRE(toParametric(CellType::Hexahedron, nodes, toPhysical(CellType::Hexahedron, nodes, p), q));
    CHECK(glm::length(q - p) < 1e-8);
  }
}

TEST_CASE("toParametric rejects points outside the cell", "[cell_geometry]") {
  std::mt19937_64 rng(6);
  for (CellType type : kAllTypes) {
    for (int c = 0; c < 20; ++c) {
      const auto nodes = distortedCell(type, rng, 0.1);
      // Parametric points 0.03 to 0.3 outside the domain, where the map is still one-to-one.
      std::uniform_real_distribution<double> near(-0.3, 1.3);
      for (int k = 0; k < 50; ++k) {
        const glm::dvec3 p(near(rng), near(rng), near(rng));
        if (insideParametric(type, p, 0.03)) continue;
        glm::dvec3 q;
        INFO(cellTypeName(type) << " p " << p.x << " " << p.y << " " << p.z);
        CHECK_FALSE(toParametric(type, nodes, toPhysical(type, nodes, p), q));
      }
      glm::dvec3 q;
      CHECK_FALSE(toParametric(type, nodes, glm::dvec3(100, -50, 30), q));
      CHECK_FALSE(toParametric(type, nodes, glm::dvec3(1e9, 1e9, 1e9), q));
    }
  }
}

TEST_CASE("The tetrahedra of a cell's split fill an affine cell exactly", "[cell_geometry]") {
  const glm::dmat3 a(2.0, 0.3, 0.1, -0.4, 1.5, 0.2, 0.3, 0.1, 0.7);
  for (CellType type : kAllTypes) {
    INFO(cellTypeName(type));
    auto nodes = unitCell(type);
    for (auto& n : nodes) n = a * n + glm::dvec3(1e3, -2, 7);
    double sum = 0;
    for (const TetCorners& t : tetDecomposition(type)) {
      const double v =
          signedTetVolume(nodes[size_t(t[0])], nodes[size_t(t[1])], nodes[size_t(t[2])], nodes[size_t(t[3])]);
      CHECK(std::abs(v) == Approx(tetVolume(nodes[size_t(t[0])], nodes[size_t(t[1])], nodes[size_t(t[2])],
                                            nodes[size_t(t[3])])));
      sum += std::abs(v);
    }
    CHECK(sum == Approx(volume(type, nodes)).epsilon(1e-12));
  }
}

TEST_CASE("The Bernstein bounds of det J hold everywhere in distorted cells of every type",
          "[cell_geometry]") {
  std::mt19937_64 rng(17);
  for (CellType type : kAllTypes) {
    INFO(cellTypeName(type));
    for (int trial = 0; trial < 200; ++trial) {
      const auto nodes = distortedCell(type, rng, 0.3);
      const JacobianBounds b = jacobianBounds(type, nodes);
      double lo = INFINITY, hi = -INFINITY;
      for (int i = 0; i < 2000; ++i) {
        const double d = glm::determinant(jacobian(type, nodes, randomParametric(type, rng)));
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      // Rigorous: no sampled value outside (a relative 1e-12 for round-off).
      CHECK(b.lo <= lo + 1e-12 * std::abs(lo));
      CHECK(b.hi >= hi - 1e-12 * std::abs(hi));
      // And useful: the upper bound is within 2x of the sampled maximum for these moderate distortions.
      CHECK(b.hi <= 2.0 * hi);
    }
  }
}

TEST_CASE("Hadamard's bound of a hexahedron's det J holds everywhere and is exact for a box",
          "[cell_geometry]") {
  std::mt19937_64 rng(41);
  for (const double distortion : {0.05, 0.3, 0.6}) {
    INFO("distortion " << distortion);
    for (int trial = 0; trial < 200; ++trial) {
      const auto nodes = distortedCell(CellType::Hexahedron, rng, distortion);
      const double bound = hexDetBound(nodes);
      double hi = 0;
      for (int i = 0; i < 2000; ++i)
        hi = std::max(hi, std::abs(glm::determinant(jacobian(CellType::Hexahedron, nodes,
                                                             randomParametric(CellType::Hexahedron, rng)))));
      for (int c = 0; c < 8; ++c)
        hi = std::max(hi, std::abs(glm::determinant(
                              jacobian(CellType::Hexahedron, nodes, {c & 1, (c >> 1) & 1, (c >> 2) & 1}))));
      CHECK(bound >= hi * (1 - 1e-12));
    }
  }
  // A box, rotated and moved: the bound is det J (its volume), to rounding.
  const double angle = 0.7;
  const glm::dmat3 rotation(std::cos(angle), std::sin(angle), 0, -std::sin(angle), std::cos(angle), 0, 0, 0,
                            1);
  auto box = unitCell(CellType::Hexahedron);
  for (auto& n : box) n = rotation * (n * glm::dvec3(2.0, 0.5, 3.0)) + glm::dvec3(10, -4, 2);
  CHECK(hexDetBound(box) == Approx(3.0).epsilon(1e-12));
  // A sheared cell: the bound exceeds det J by the edges' lack of orthogonality.
  auto sheared = unitCell(CellType::Hexahedron);
  for (auto& n : sheared) n.x += n.z;  // dx/dw = (1, 0, 1): det J = 1, |e_w| = sqrt 2
  CHECK(hexDetBound(sheared) == Approx(std::sqrt(2.0)).epsilon(1e-12));
}

TEST_CASE("A tangled hexahedron with positive corners and centre is not valid", "[cell_geometry]") {
  // det J > 0.05 at the 8 corners and 1.39 at the centre, but -0.023 inside (found by a random
  // search): checking corners and centre only called it valid, and both renderers drew a cell whose
  // volume integrals mix positive and negative parts.
  const std::vector<glm::dvec3> tangled = {
      {0.000, 0.000, 0.000},  {1.356, 0.268, -0.324}, {1.394, 1.821, -0.404}, {-0.469, 0.611, 0.541},
      {-0.366, 0.747, 1.318}, {1.331, -0.576, 1.062}, {0.835, 0.585, 1.555},  {0.274, 0.898, 0.537}};
  double corner_min = INFINITY, inner_min = INFINITY;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    corner_min = std::min(corner_min, glm::determinant(jacobian(CellType::Hexahedron, tangled, p)));
  }
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int k = 0; k <= 10; ++k)
        inner_min = std::min(
            inner_min, glm::determinant(jacobian(CellType::Hexahedron, tangled, glm::dvec3(i, j, k) / 10.0)));
  REQUIRE(corner_min > 0.3);
  REQUIRE(glm::determinant(jacobian(CellType::Hexahedron, tangled, {0.5, 0.5, 0.5})) > 1.0);
  REQUIRE(inner_min < -0.02);
  CHECK_FALSE(isValid(CellType::Hexahedron, tangled));
  CHECK(jacobianBounds(CellType::Hexahedron, tangled).lo < 0);

  // Moderately distorted cells stay valid (the subdivision settles what the Bernstein bound leaves open).
  std::mt19937_64 rng(3);
  int valid = 0;
  for (int trial = 0; trial < 100; ++trial)
    valid += isValid(CellType::Hexahedron, distortedCell(CellType::Hexahedron, rng, 0.15));
  CHECK(valid == 100);
}

TEST_CASE("The hexahedron's fast Jacobian grid agrees with the generic Jacobian", "[cell_geometry]") {
  // jacobianBounds uses edge blends for hexahedra; its corner coefficients are det J's values.
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 100; ++trial) {
    const auto nodes = distortedCell(CellType::Hexahedron, rng, 0.3);
    double lo = INFINITY, hi = -INFINITY;
    for (int c = 0; c < 8; ++c) {
      const double d =
          glm::determinant(jacobian(CellType::Hexahedron, nodes, {c & 1, (c >> 1) & 1, (c >> 2) & 1}));
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    const JacobianBounds b = jacobianBounds(CellType::Hexahedron, nodes);
    CHECK(b.lo <= lo + 1e-12 * std::abs(lo) + 1e-14);
    CHECK(b.hi >= hi - 1e-12 * std::abs(hi) - 1e-14);
  }
}

TEST_CASE("jacobianDeterminant equals the determinant of the Jacobian for every cell type",
          "[cell_geometry]") {
  std::mt19937_64 rng(29);
  for (CellType type : kAllTypes)
    for (int trial = 0; trial < 50; ++trial) {
      const auto nodes = distortedCell(type, rng, 0.3);
      const glm::dvec3 p = randomParametric(type, rng);
      const double generic = glm::determinant(jacobian(type, nodes, p));
      CHECK(jacobianDeterminant(type, nodes, p) == Approx(generic).epsilon(1e-12).margin(1e-14));
    }
}
