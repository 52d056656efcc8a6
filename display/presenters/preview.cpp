#include "display/presenters/preview.h"

#include <algorithm>
#include <cmath>

#include "common/base/error.h"

namespace tessera {

int previewSide(int canvas_side, double scale) {
  return std::max(1, int(std::ceil(canvas_side * scale)));
}

std::optional<PosterRows> tilePreview(const wall::TileLayout& layout, int tile, const Image& image,
                                      double scale, uint64_t frame_id) {
  TESSERA_CHECK(scale > 0 && scale <= 1);
  const wall::PixelRect& r = layout.tileRectAt(tile);
  const int pw = previewSide(layout.canvasWidth(), scale), ph = previewSide(layout.canvasHeight(), scale);
  // Canvas pixel where preview pixel u's square starts, and the preview pixels starting in [a, b).
  auto start = [scale](int u) { return int(std::ceil(u / scale - 1e-9)); };
  auto first = [scale](int a) { return int(std::ceil(a * scale - 1e-9)); };
  const int u0 = first(r.x), u1 = std::min(pw, first(r.x + r.width));
  const int v0 = first(r.y), v1 = std::min(ph, first(r.y + r.height));
  PosterRows rows;
  rows.preview = true;
  rows.frame_id = frame_id;
  rows.tile = uint32_t(tile);
  rows.x = u0;
  rows.y0 = v0;
  rows.width = u1 - u0;
  rows.rows = v1 - v0;
  if (rows.width < 1 || rows.rows < 1) return std::nullopt;
  rows.rgb.resize(size_t(rows.width) * size_t(rows.rows) * 3);
  uint8_t* out = rows.rgb.data();
  for (int v = v0; v < v1; ++v) {
    // Canvas rows [y_a, y_b) of this preview row, clipped to the tile, owned by it or not.
    const int ya = std::max(r.y, start(v)), yb = std::min(r.y + r.height, std::max(ya + 1, start(v + 1)));
    for (int u = u0; u < u1; ++u, out += 3) {
      const int xa = std::max(r.x, start(u)), xb = std::min(r.x + r.width, std::max(xa + 1, start(u + 1)));
      uint32_t sum[3] = {0, 0, 0}, n = 0;
      for (int y = ya; y < yb; ++y)
        for (int x = xa; x < xb; ++x, ++n) {
          const uint8_t* p = image.pixel(x - r.x, y - r.y);
          sum[0] += p[0], sum[1] += p[1], sum[2] += p[2];
        }
      for (int c = 0; c < 3; ++c) out[c] = uint8_t((sum[c] + n / 2) / std::max(n, 1u));
    }
  }
  return rows;
}

void placePreview(Image& preview, const PosterRows& rows) {
  for (int y = 0; y < rows.rows; ++y) {
    const int py = rows.y0 + y;
    if (py < 0 || py >= preview.height) continue;
    const int x0 = std::max(0, rows.x), x1 = std::min(preview.width, rows.x + rows.width);
    if (x0 >= x1) continue;
    std::copy_n(rows.rgb.data() + (size_t(y) * size_t(rows.width) + size_t(x0 - rows.x)) * 3,
                size_t(x1 - x0) * 3, preview.pixel(x0, py));
  }
}

}  // namespace tessera
