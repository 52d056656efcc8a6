// The single-process PBVR pipeline: every role in one process (the quick demo, `tessera render`
// without a wall, and the oracle the distributed pipeline is compared with bit for bit).
//
// The canvas is one tile of the shared particle pipeline (compute/work/particle_pipeline.h); each
// repetition's merged buffer goes into the pixel accumulator, which resolves the image.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "common/model/camera.h"
#include "common/model/image.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"
#include "compute/sampling/particle_generator.h"
#include "compute/sampling/plan_cache.h"

namespace tessera {

struct PbvrOptions {
  int level = 1;        // sub-pixel level L
  int repetitions = 1;  // R
  uint64_t seed = 1;
  double dt = 1;
  int threads = 0;  // 0: hardware concurrency
  CountMode count = CountMode::Poisson;
};

struct PbvrResult {
  Image image;
  GenerationStats stats;
  uint64_t active_subpixels = 0;   // summed over repetitions
  uint64_t partitions_culled = 0;  // whole partitions outside the view (their cells not looked at)
  double seconds_generate_project = 0;
  double seconds_resolve = 0;
  // The reference-free RMSE estimate of the image in 8-bit units, from the spread of the repetitions
  // (NaN for R = 1): what noise remains; it cannot see bias.
  double error_estimate = 0;
};

// `cells`: summaries kept across calls (the same partitions from call to call; prepared here for the
// TF, compute/sampling/plan_cache.h). The image is the same with or without it.
PbvrResult renderPbvr(std::span<const Partition> parts, const TransferFunction& tf, const View& view,
                      const glm::dvec3& background, const PbvrOptions& options, CellCache* cells = nullptr);

}  // namespace tessera
