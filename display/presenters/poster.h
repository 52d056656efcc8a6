// The poster of a frame, assembled strip by strip so that no process holds the whole image
// (docs/PROTOCOL.md, section 3): the master asks the display ranks for the rows of each strip; each
// display rank answers from its resolved tiles with its rows PNG-filtered and deflated (in parallel
// with the other display ranks); the master joins the pieces in row order, with the background in
// gaps and bezels, into the PNG's one compressed stream (common/io/png_stream.h).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "common/comm/communicator.h"
#include "common/io/png_stream.h"
#include "common/model/image.h"
#include "wallconfig/rank_assignment.h"
#include "wallconfig/tile_layout.h"
#include "wallconfig/wall_config.h"

namespace tessera {

// The PNG filter of poster row y: None for the first row and wherever a piece begins or ends (the row
// above belongs to something else there), else Up. Both sides compute it from the layout.
PngFilter posterRowFilter(const wall::PosterLayout& poster, int y);

// Master: writes frame `frame_id`'s poster to `path`, `strip_rows` rows at a time (0: about 16 MB of
// pixels), background where no tile shows. Then sends every display rank the end marker (also
// when `path` is empty: then nothing is written).
// `progress(rows_written, rows)` is called after every strip.
void assemblePoster(Communicator& comm, const wall::WallConfig& wall, const wall::RankLayout& ranks,
                    const std::string& path, const glm::dvec3& background, uint64_t frame_id, int strip_rows,
                    double timeout_s, const std::function<void(uint64_t, uint64_t)>& progress = {});

// Display rank: answers the master's requests for frame `frame_id` from `images` (one per tile of
// `tiles`, in order) until the end marker.
void servePosterRequests(Communicator& comm, const wall::WallConfig& wall,
                         std::span<const wall::TileId> tiles, const std::vector<Image>& images,
                         uint64_t frame_id, double timeout_s);

}  // namespace tessera
