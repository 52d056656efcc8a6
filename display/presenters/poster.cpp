#include "display/presenters/poster.h"

#include <algorithm>
#include <map>

#include "common/base/error.h"
#include "common/io/png_strip_writer.h"
#include "common/model/subpixel_buffer.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/message_kind.h"

namespace tessera {

void assemblePoster(Communicator& comm, const wall::WallConfig& wall, const wall::RankLayout& ranks,
                    const std::string& path, const glm::dvec3& background, uint64_t frame_id, int strip_rows,
                    double timeout_s, const std::function<void(uint64_t, uint64_t)>& progress) {
  if (!path.empty()) {
    const wall::TileLayout layout(wall);
    const wall::PosterLayout poster = wall::posterLayout(layout, wall.poster_bezels);
    const int strip =
        strip_rows > 0 ? strip_rows : std::max(1, int((64u << 20) / (size_t(poster.width) * 3)));
    PngStripWriter writer(path, poster.width, poster.height);
    const uint32_t bg_rgb = packRgb(background);
    const uint8_t bg[3] = {uint8_t((bg_rgb >> 16) & 0xff), uint8_t((bg_rgb >> 8) & 0xff),
                           uint8_t(bg_rgb & 0xff)};
    std::vector<uint8_t> rows;
    for (int y0 = 0; y0 < poster.height; y0 += strip) {
      const int y1 = std::min(poster.height, y0 + strip);
      rows.resize(size_t(poster.width) * size_t(y1 - y0) * 3);
      for (size_t i = 0; i < rows.size(); i += 3) std::copy_n(bg, 3, rows.data() + i);
      int expected = 0;
      std::vector<bool> asked(size_t(ranks.displayCount()), false);
      for (const wall::PosterPiece& piece : poster.pieces) {
        if (std::max(y0, piece.dest_y) >= std::min(y1, piece.dest_y + piece.source.height)) continue;
        ++expected;
        asked[size_t(wall.displays.ownerOf(piece.tile).value)] = true;
      }
      const PosterRequest request{frame_id, y0, y1};
      for (int d = 0; d < ranks.displayCount(); ++d)
        if (asked[size_t(d)])
          comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, request.encode());
      for (int got = 0; got < expected; ++got) {
        const Message m = receiveOrThrow(comm, kTagToMaster, timeout_s, "poster rows");
        const PosterRows r = PosterRows::decode(m.payload);
        if (r.frame_id != frame_id || r.y0 < y0 || r.y0 + r.rows > y1 || r.x < 0 ||
            r.x + r.width > poster.width)
          throw RuntimeError("poster rows from rank " + std::to_string(m.source) +
                             " fall outside the strip or the frame");
        for (int y = 0; y < r.rows; ++y)
          std::copy_n(r.rgb.data() + size_t(y) * size_t(r.width) * 3, size_t(r.width) * 3,
                      rows.data() + (size_t(r.y0 - y0 + y) * size_t(poster.width) + size_t(r.x)) * 3);
      }
      writer.writeRows(rows.data(), y1 - y0);
      if (progress) progress(uint64_t(y1), uint64_t(poster.height));
    }
    writer.finish();
  }
  const std::vector<uint8_t> end = PosterRequest::end(frame_id).encode();
  for (int d = 0; d < ranks.displayCount(); ++d)
    comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, end);
}

void servePosterRequests(Communicator& comm, const wall::WallConfig& wall,
                         std::span<const wall::TileId> tiles, const std::vector<Image>& images,
                         uint64_t frame_id, double timeout_s) {
  const wall::TileLayout layout(wall);
  const wall::PosterLayout poster = wall::posterLayout(layout, wall.poster_bezels);
  std::map<int, size_t> slot;
  for (size_t i = 0; i < tiles.size(); ++i) slot[tiles[i].value] = i;
  for (;;) {
    const Message m = receiveOrThrow(comm, kTagToDisplay, timeout_s,
                                     "poster requests of frame " + std::to_string(frame_id));
    const PosterRequest request = PosterRequest::decode(m.payload);
    if (request.frame_id != frame_id)
      throw RuntimeError("display rank " + std::to_string(comm.rank()) + " got a poster request of frame " +
                         std::to_string(request.frame_id) + " while showing frame " +
                         std::to_string(frame_id));
    if (request.isEnd()) return;
    for (const wall::PosterPiece& piece : poster.pieces) {
      const auto it = slot.find(piece.tile.value);
      if (it == slot.end()) continue;
      const int y0 = std::max(request.y0, piece.dest_y),
                y1 = std::min(request.y1, piece.dest_y + piece.source.height);
      if (y0 >= y1) continue;
      const Image& image = images[it->second];
      PosterRows rows;
      rows.frame_id = frame_id;
      rows.tile = uint32_t(piece.tile.value);
      rows.x = piece.dest_x;
      rows.y0 = y0;
      rows.width = piece.source.width;
      rows.rows = y1 - y0;
      rows.rgb.resize(size_t(rows.width) * size_t(rows.rows) * 3);
      for (int y = y0; y < y1; ++y) {
        // piece.source is in tile-local pixels.
        const int ty = piece.source.y + (y - piece.dest_y), tx = piece.source.x;
        std::copy_n(image.pixel(tx, ty), size_t(rows.width) * 3,
                    rows.rgb.data() + size_t(y - y0) * size_t(rows.width) * 3);
      }
      comm.send(0, kTagToMaster, rows.encode());
    }
  }
}

}  // namespace tessera
