// Parametric subdivision of cells into straight tetrahedra (see cell_subdivision.h).
#include "compute/model/cell_subdivision.h"

#include "common/base/error.h"

namespace tessera {

void refineTet(const SubTet& t, SubTet out[8]) {
  glm::dvec3 m[4][4];
  double ms[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      m[i][j] = m[j][i] = 0.5 * (t.x[size_t(i)] + t.x[size_t(j)]);
      ms[i][j] = ms[j][i] = 0.5 * (t.s[size_t(i)] + t.s[size_t(j)]);
    }
  auto mk = [&](int k, std::array<int, 4> a, std::array<int, 4> b) {
    // Vertex v is corner a[v] if b[v] < 0, otherwise the midpoint of edge (a[v], b[v]).
    for (size_t v = 0; v < 4; ++v) {
      out[k].x[v] = b[v] < 0 ? t.x[size_t(a[v])] : m[a[v]][b[v]];
      out[k].s[v] = b[v] < 0 ? t.s[size_t(a[v])] : ms[a[v]][b[v]];
    }
  };
  mk(0, {0, 0, 0, 0}, {-1, 1, 2, 3});
  mk(1, {0, 1, 1, 1}, {1, -1, 2, 3});
  mk(2, {0, 1, 2, 2}, {2, 2, -1, 3});
  mk(3, {0, 1, 2, 3}, {3, 3, 3, -1});
  // The inner octahedron, cut along its diagonal m02-m13.
  mk(4, {0, 0, 0, 1}, {1, 2, 3, 3});
  mk(5, {0, 0, 1, 1}, {1, 2, 2, 3});
  mk(6, {0, 0, 1, 2}, {2, 3, 3, 3});
  mk(7, {0, 1, 1, 2}, {2, 2, 3, 3});
}

namespace {

void refineRecursively(const SubTet& t, int levels, void (*fn)(const SubTet&, void*), void* context) {
  if (levels == 0) {
    fn(t, context);
    return;
  }
  SubTet children[8];
  refineTet(t, children);
  for (const SubTet& c : children) refineRecursively(c, levels - 1, fn, context);
}

// A point of the parametric grid: position and field value.
struct GridPoint {
  glm::dvec3 x;
  double s;
};

}  // namespace

void forEachSubTet(CellType type, std::span<const glm::dvec3> nodes, std::span<const double> values, int k,
                   void (*fn)(const SubTet&, void*), void* context) {
  TESSERA_CHECK(k >= 1 && k <= kMaxSubdivision && (k & (k - 1)) == 0);
  auto point = [&](const glm::dvec3& p) {
    return GridPoint{geom::toPhysical(type, nodes, p), geom::interpolate(type, values, p)};
  };
  switch (type) {
    case CellType::Tetra: {
      SubTet t;
      for (size_t v = 0; v < 4; ++v) {
        t.x[v] = nodes[v];
        t.s[v] = values[v];
      }
      int levels = 0;
      while ((1 << levels) < k) ++levels;
      refineRecursively(t, levels, fn, context);
      return;
    }
    case CellType::Hexahedron:
    case CellType::Pyramid: {
      // The (k+1)^3 grid of the unit cube, then 6 tetrahedra per sub-cube (the hexahedron's split).
      constexpr int kMax = kMaxSubdivision + 1;
      static_assert(kMax * kMax * kMax * sizeof(GridPoint) < 32 * 1024, "grid on the stack");
      GridPoint grid[kMax * kMax * kMax];
      const int n = k + 1;
      auto at = [&](int a, int b, int c) -> const GridPoint& { return grid[(c * n + b) * n + a]; };
      for (int c = 0; c < n; ++c)
        for (int b = 0; b < n; ++b)
          for (int a = 0; a < n; ++a) grid[(c * n + b) * n + a] = point(glm::dvec3(a, b, c) / double(k));
      constexpr int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                    {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
      for (int c = 0; c < k; ++c)
        for (int b = 0; b < k; ++b)
          for (int a = 0; a < k; ++a)
            for (const geom::TetCorners& tc : geom::tetDecomposition(CellType::Hexahedron)) {
              SubTet t;
              for (size_t v = 0; v < 4; ++v) {
                const int* o = corner[tc[v]];
                const GridPoint& g = at(a + o[0], b + o[1], c + o[2]);
                t.x[v] = g.x;
                t.s[v] = g.s;
              }
              fn(t, context);
            }
      return;
    }
    case CellType::Wedge: {
      // The triangle u, v >= 0, u + v <= 1 in k^2 sub-triangles (upward and downward), times k layers
      // in w; each sub-wedge split as the wedge is (corresponding vertices 0-3, 1-4, 2-5).
      for (int l = 0; l < k; ++l) {
        const double w0 = double(l) / k, w1 = double(l + 1) / k;
        for (int i = 0; i < k; ++i)
          for (int j = 0; i + j < k; ++j) {
            // Sub-triangles as (u, v) index triples: upward (i,j), (i+1,j), (i,j+1); downward when room.
            const int tris[2][3][2] = {{{i, j}, {i + 1, j}, {i, j + 1}},
                                       {{i + 1, j}, {i + 1, j + 1}, {i, j + 1}}};
            for (int t = 0; t < (i + j + 1 < k ? 2 : 1); ++t) {
              GridPoint p[6];
              for (int v = 0; v < 3; ++v) {
                const double u = double(tris[t][v][0]) / k, vv = double(tris[t][v][1]) / k;
                p[v] = point({u, vv, w0});
                p[v + 3] = point({u, vv, w1});
              }
              for (const geom::TetCorners& tc : geom::tetDecomposition(CellType::Wedge)) {
                SubTet st;
                for (size_t v = 0; v < 4; ++v) {
                  st.x[v] = p[tc[v]].x;
                  st.s[v] = p[tc[v]].s;
                }
                fn(st, context);
              }
            }
          }
      }
      return;
    }
  }
}

}  // namespace tessera
