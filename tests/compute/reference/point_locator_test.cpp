// Tests of point location: the uniform grid must find exactly the cells a brute-force search finds.
#include "compute/reference/point_locator.h"

#include <random>
#include <vector>

#include "support/catch.h"

#include "compute/model/cell_geometry.h"
#include "tests/support/box_mesh.h"

using namespace tessera;

namespace {

double linearField(const glm::dvec3& x) {
  return x.x + 2 * x.y + 3 * x.z;
}

// All cells of a partition that contain x, by testing every one.
std::vector<uint64_t> bruteForce(const Partition& part, const glm::dvec3& x) {
  std::vector<uint64_t> found;
  for (size_t c = 0; c < part.cellCount(); ++c) {
    std::vector<glm::dvec3> nodes;
    for (uint32_t id : part.cellNodes(c)) nodes.push_back(part.points[id]);
    glm::dvec3 p;
    if (geom::toParametric(part.types[c], nodes, x, p)) found.push_back(c);
  }
  return found;
}

}  // namespace

TEST_CASE("The point locator finds the cells brute force finds in a distorted mixed mesh",
          "[point_locator]") {
  const Partition part =
      test::boxMesh(test::BrickSplit::Mixed, {-1, 0, 2}, {2, 1, 3.5}, {6, 4, 5}, linearField, 0, 0.2, 7);
  for (size_t c = 0; c < part.cellCount(); ++c) {
    std::vector<glm::dvec3> nodes;
    for (uint32_t id : part.cellNodes(c)) nodes.push_back(part.points[id]);
    REQUIRE(geom::isValid(part.types[c], nodes));
  }
  const PointLocator locator(part);
  std::mt19937_64 rng(11);
  // Sample a box a little larger than the mesh, so some points are outside.
  std::uniform_real_distribution<double> ux(-1.2, 2.2), uy(-0.2, 1.2), uz(1.8, 3.7);
  int inside = 0, outside = 0;
  for (int k = 0; k < 3000; ++k) {
    const glm::dvec3 x(ux(rng), uy(rng), uz(rng));
    const auto expected = bruteForce(part, x);
    uint64_t cell = 0;
    glm::dvec3 p;
    const bool found = locator.locate(x, cell, p);
    INFO("point " << x.x << " " << x.y << " " << x.z);
    REQUIRE(found == !expected.empty());
    if (!found) {
      ++outside;
      continue;
    }
    ++inside;
    CHECK(std::find(expected.begin(), expected.end(), cell) != expected.end());
    // The parametric coordinates map back to the point.
    std::vector<glm::dvec3> nodes;
    for (uint32_t id : part.cellNodes(cell)) nodes.push_back(part.points[id]);
    CHECK(glm::length(geom::toPhysical(part.types[cell], nodes, p) - x) < 1e-9);
  }
  // Both outcomes were exercised.
  CHECK(inside > 1000);
  CHECK(outside > 300);
}

TEST_CASE("The scene locator searches every partition and uses the hint only when it holds",
          "[point_locator]") {
  std::vector<Partition> parts;
  parts.push_back(test::boxMesh(test::BrickSplit::Tetra, {0, 0, 0}, {1, 1, 1}, {3, 3, 3}, linearField, 0));
  parts.push_back(test::boxMesh(test::BrickSplit::Wedge, {1, 0, 0}, {2, 1, 1}, {3, 3, 3}, linearField, 1));
  const SceneLocator locator(parts);
  CHECK(locator.bounds().lo == glm::dvec3(0, 0, 0));
  CHECK(locator.bounds().hi == glm::dvec3(2, 1, 1));

  CellHit first;
  REQUIRE(locator.locate({0.4, 0.5, 0.6}, first));
  CHECK(first.part == 0);
  CHECK(locator.scalarAt(first) == Approx(linearField({0.4, 0.5, 0.6})).epsilon(1e-6));

  // A hint from the other partition does not hold; the search still finds the right cell.
  CellHit second;
  REQUIRE(locator.locate({1.7, 0.2, 0.9}, second, &first));
  CHECK(second.part == 1);
  CHECK(locator.scalarAt(second) == Approx(linearField({1.7, 0.2, 0.9})).epsilon(1e-6));

  // A hint that holds is returned as is.
  CellHit third;
  const glm::dvec3 near_second(1.7, 0.2 + 1e-6, 0.9);
  REQUIRE(locator.locate(near_second, third, &second));
  CHECK(third.part == second.part);
  CHECK(third.cell == second.cell);

  CellHit none;
  CHECK_FALSE(locator.locate({2.5, 0.5, 0.5}, none));
  CHECK_FALSE(locator.locate({1.0, 0.5, -0.01}, none));
}

TEST_CASE("An empty partition locates nothing", "[point_locator]") {
  const Partition empty;
  const PointLocator locator(empty);
  uint64_t cell = 0;
  glm::dvec3 p;
  CHECK_FALSE(locator.locate({0, 0, 0}, cell, p));
  CHECK(locator.bounds().empty());
}
