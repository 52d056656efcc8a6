#include "compute/model/cell_map.h"

namespace tessera {

namespace {

// Monomial coefficients of the interpolant of node values f (positions or scalars).
template <class T>
void coefficients(CellType type, const T* f, std::array<T, 8>& c) {
  c.fill(T(0));
  c[0] = f[0];
  switch (type) {
    case CellType::Tetra:
      c[1] = f[1] - f[0];
      c[2] = f[2] - f[0];
      c[3] = f[3] - f[0];
      return;
    case CellType::Wedge:
      // N = (1-u-v)(1-w), v(1-w), u(1-w), (1-u-v)w, vw, uw (cell_geometry.cpp's u/v exchange).
      c[1] = f[2] - f[0];
      c[2] = f[1] - f[0];
      c[3] = f[3] - f[0];
      c[5] = f[0] - f[2] - f[3] + f[5];
      c[6] = f[0] - f[1] - f[3] + f[4];
      return;
    case CellType::Hexahedron:
    case CellType::Pyramid: {
      // The pyramid is the hexahedron whose top face is the apex.
      const bool pyramid = type == CellType::Pyramid;
      const T n0 = f[0], n1 = f[1], n2 = f[2], n3 = f[3];
      const T n4 = f[4], n5 = pyramid ? f[4] : f[5], n6 = pyramid ? f[4] : f[6], n7 = pyramid ? f[4] : f[7];
      c[1] = n1 - n0;
      c[2] = n3 - n0;
      c[3] = n4 - n0;
      c[4] = n2 - n1 - n3 + n0;
      c[5] = n5 - n1 - n4 + n0;
      c[6] = n7 - n3 - n4 + n0;
      c[7] = n6 - n2 - n5 - n7 + n1 + n3 + n4 - n0;
      return;
    }
  }
}

}  // namespace

CellMap makeCellMap(const GatheredCell& cell) {
  CellMap m;
  coefficients(cell.type, cell.local.data(), m.x);
  coefficients(cell.type, cell.values.data(), m.s);
  return m;
}

}  // namespace tessera
