#include "display/presenters/poster.h"

#include <algorithm>
#include <map>

#include "common/base/error.h"
#include "common/io/png_stream.h"
#include "common/model/subpixel_buffer.h"
#include "common/protocol/control_messages.h"
#include "common/protocol/message_kind.h"

namespace tessera {

PngFilter posterRowFilter(const wall::PosterLayout& poster, int y) {
  if (y == 0) return PngFilter::None;
  for (const wall::PosterPiece& p : poster.pieces)
    if (p.dest_y == y || p.dest_y + p.source.height == y) return PngFilter::None;
  return PngFilter::Up;
}

namespace {

// The background's bytes of `pixels` pixels as a row with `filter` writes them, deflated (cached: the
// same few gaps and bezels recur on every row).
class BackgroundSegments {
 public:
  explicit BackgroundSegments(uint32_t rgb) : rgb_{uint8_t(rgb >> 16), uint8_t(rgb >> 8), uint8_t(rgb)} {}
  struct Segment {
    std::vector<uint8_t> bytes;
    uint32_t adler = 1;
  };
  const Segment& get(PngFilter filter, int pixels) {
    Segment& s = cache_[{uint8_t(filter), pixels}];
    if (s.bytes.empty()) {
      std::vector<uint8_t> raw(size_t(pixels) * 3, 0);  // up: the background minus itself
      if (filter == PngFilter::None)
        for (size_t i = 0; i < raw.size(); i += 3) std::copy_n(rgb_, 3, raw.data() + i);
      s.adler = deflater_.deflate(raw.data(), raw.size(), s.bytes);
    }
    return s;
  }
  const Segment& filterByte(PngFilter filter) {
    Segment& s = cache_[{uint8_t(filter), -1}];
    if (s.bytes.empty()) {
      const uint8_t type = uint8_t(filter);
      s.adler = deflater_.deflate(&type, 1, s.bytes);
    }
    return s;
  }

 private:
  uint8_t rgb_[3];
  RowDeflater deflater_;
  std::map<std::pair<uint8_t, int>, Segment> cache_;
};

}  // namespace

void assemblePoster(Communicator& comm, const wall::WallConfig& wall, const wall::RankLayout& ranks,
                    const std::string& path, const glm::dvec3& background, uint64_t frame_id, int strip_rows,
                    double timeout_s, const std::function<void(uint64_t, uint64_t)>& progress) {
  if (!path.empty()) {
    const wall::TileLayout layout(wall);
    const wall::PosterLayout poster = wall::posterLayout(layout, wall.poster_bezels);
    // Strips of about 16 MB of pixels: the display ranks compress a strip while the master writes the
    // one before (the master holds only compressed bytes).
    const int strip =
        strip_rows > 0 ? strip_rows : std::max(1, int((16u << 20) / (size_t(poster.width) * 3)));
    PngStreamWriter writer(path, poster.width, poster.height);
    BackgroundSegments bg(packRgb(background));
    auto request = [&](int y0, int y1) {
      int expected = 0;
      std::vector<bool> asked(size_t(ranks.displayCount()), false);
      for (const wall::PosterPiece& piece : poster.pieces) {
        if (std::max(y0, piece.dest_y) >= std::min(y1, piece.dest_y + piece.source.height)) continue;
        ++expected;
        asked[size_t(wall.displays.ownerOf(piece.tile).value)] = true;
      }
      const PosterRequest req{frame_id, y0, y1};
      for (int d = 0; d < ranks.displayCount(); ++d)
        if (asked[size_t(d)])
          comm.send(ranks.displayRank(wall::DisplayIndex{d}).value, kTagToDisplay, req.encode());
      return expected;
    };
    // The next strip is asked for before this one is written, so compression and writing overlap.
    int expected = request(0, std::min(poster.height, strip));
    for (int y0 = 0; y0 < poster.height; y0 += strip) {
      const int y1 = std::min(poster.height, y0 + strip);
      std::vector<PosterSegments> pieces;
      for (int got = 0; got < expected; ++got) {
        const Message m = receiveOrThrow(comm, kTagToMaster, timeout_s, "poster rows");
        PosterSegments s = PosterSegments::decode(m.payload);
        if (s.frame_id != frame_id || s.y0 < y0 || s.y0 + s.rows > y1 || s.x + s.width > poster.width)
          throw RuntimeError("poster rows from rank " + std::to_string(m.source) +
                             " fall outside the strip or the frame");
        pieces.push_back(std::move(s));
      }
      if (y1 < poster.height) expected = request(y1, std::min(poster.height, y1 + strip));
      std::sort(pieces.begin(), pieces.end(),
                [](const PosterSegments& a, const PosterSegments& b) { return a.x < b.x; });
      // Per piece, where its next row's segment starts in its data.
      std::vector<size_t> offset(pieces.size(), 0);
      for (int y = y0; y < y1; ++y) {
        const PngFilter filter = posterRowFilter(poster, y);
        const auto& f = bg.filterByte(filter);
        writer.append(f.bytes.data(), f.bytes.size(), f.adler, 1);
        int x = 0;
        for (size_t i = 0; i < pieces.size(); ++i) {
          const PosterSegments& s = pieces[i];
          if (y < s.y0 || y >= s.y0 + s.rows) continue;
          if (s.x > x) {
            const auto& gap = bg.get(filter, s.x - x);
            writer.append(gap.bytes.data(), gap.bytes.size(), gap.adler, uint64_t(s.x - x) * 3);
          }
          const size_t row = size_t(y - s.y0);
          writer.append(s.data.data() + offset[i], s.sizes[row], s.adlers[row], uint64_t(s.width) * 3);
          offset[i] += s.sizes[row];
          x = s.x + s.width;
        }
        if (x < poster.width) {
          const auto& gap = bg.get(filter, poster.width - x);
          writer.append(gap.bytes.data(), gap.bytes.size(), gap.adler, uint64_t(poster.width - x) * 3);
        }
      }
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
  RowDeflater deflater;
  std::vector<uint8_t> filtered;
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
      PosterSegments s;
      s.frame_id = frame_id;
      s.tile = uint32_t(piece.tile.value);
      s.x = piece.dest_x;
      s.y0 = y0;
      s.width = piece.source.width;
      s.rows = y1 - y0;
      const size_t bytes = size_t(s.width) * 3;
      filtered.resize(bytes);
      for (int y = y0; y < y1; ++y) {
        // piece.source is in tile-local pixels; an up row's row above is in the same piece (the filter
        // rule starts rows with None wherever a piece begins or ends).
        const int ty = piece.source.y + (y - piece.dest_y), tx = piece.source.x;
        const PngFilter filter = posterRowFilter(poster, y);
        filterRow(filter, image.pixel(tx, ty), filter == PngFilter::Up ? image.pixel(tx, ty - 1) : nullptr,
                  bytes, filtered.data());
        const size_t before = s.data.size();
        s.adlers.push_back(deflater.deflate(filtered.data(), bytes, s.data));
        s.sizes.push_back(uint32_t(s.data.size() - before));
      }
      comm.send(0, kTagToMaster, s.encode());
    }
  }
}

}  // namespace tessera
