// What the master broadcasts at the start of every frame (docs/PROTOCOL.md): everything a compute rank
// needs to generate and project the frame's particles, and a display rank to resolve it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/camera.h"
#include "common/model/transfer_function.h"

namespace tessera {

struct FrameSpec {
  uint64_t frame_id = 0;
  bool quit = false;  // the last message of a run: ranks leave their frame loop
  Camera camera;
  TransferFunction tf;  // resolved (data units)
  std::string field;    // the field the compute ranks must have loaded
  int level = 1;        // L
  int repetitions = 1;  // R
  uint64_t seed = 1;
  double dt = 1;
  glm::dvec3 background{0, 0, 0};
};

std::vector<uint8_t> encodeFrameSpec(const FrameSpec& spec);
// Throws RuntimeError for a malformed message.
FrameSpec decodeFrameSpec(std::span<const uint8_t> bytes);

}  // namespace tessera
