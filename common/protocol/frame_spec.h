// What the master sends every other rank at the start of every frame (docs/PROTOCOL.md): everything a
// compute rank needs to generate and project the frame's particles, and a display rank to resolve and
// present it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "common/comm/communicator.h"
#include "common/model/camera.h"
#include "common/model/count_mode.h"
#include "common/model/transfer_function.h"

namespace tessera {

struct FrameSpec {
  uint64_t frame_id = 0;
  bool quit = false;  // the last message of a run: ranks leave their frame loop
  Camera camera;
  TransferFunction tf;       // resolved (data units)
  std::string field;         // the field the compute ranks must have loaded
  int level = 1;             // L
  int repetitions = 1;       // repetitions rendered in this frame: [first_repetition, + repetitions)
  int first_repetition = 0;  // the repetitions' indices (their random numbers) start here
  // Display ranks add this frame's repetitions to the previous frame's (progressive refinement of one
  // view at one L): the image then equals one frame of all those repetitions, bit for bit. A frame
  // that accumulates may have 0 repetitions (present the same image again, and write outputs).
  bool accumulate = false;
  uint64_t seed = 1;
  CountMode count = CountMode::Poisson;  // how cells' counts are drawn
  double dt = 1;
  glm::dvec3 background{0, 0, 0};
  std::string tiles_dir;  // display ranks write their tile PNGs here (empty: none)
  // Display ranks send the master a copy of their tiles scaled by this factor (0 < s <= 1) for the
  // control window's preview; 0: none.
  double preview_scale = 0;
  // Display ranks track the noise of their pixels across repetitions (the reference-free error
  // estimate; 12 bytes per pixel more); set by a fresh frame, kept by the frames accumulating onto it.
  bool track_noise = false;
};

std::vector<uint8_t> encodeFrameSpec(const FrameSpec& spec);
// Throws RuntimeError for a malformed message (the kind byte, sizes, counts, values).
FrameSpec decodeFrameSpec(std::span<const uint8_t> bytes);

// The master sends each frame spec to every other rank on kTagFrame, in frame order.
void sendFrameSpec(Communicator& comm, const FrameSpec& spec);
// The next frame spec from the master; throws RuntimeError if none comes within timeout_s.
FrameSpec receiveFrameSpec(Communicator& comm, double timeout_s);

}  // namespace tessera
