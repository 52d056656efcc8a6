// The reference renderer: emission-absorption ray casting through the unstructured grid with the
// same transfer function and dt convention as the particle model (DESIGN.md section 7). Slow and
// simple on purpose: it is the ground truth the particle images are measured against.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "common/model/camera.h"
#include "common/model/image.h"
#include "common/model/mesh.h"
#include "common/model/transfer_function.h"

namespace tessera {

struct ReferenceOptions {
  double step = 0;      // object-space sampling step; 0: a quarter of the median cell edge
  int supersample = 1;  // n x n rays per pixel on a regular sub-grid, averaged
  int threads = 0;      // 0: one per hardware thread
};

// Linear pixel values before quantisation, row-major, top row first.
struct RadianceImage {
  int width = 0, height = 0;
  std::vector<glm::dvec3> rgb;
  uint64_t cells_invalid = 0;  // inverted, degenerate or tangled cells left out (as PBVR leaves them out)
};

// Renders the partitions seen through `view`. Along each ray, from the near plane to where it
// leaves the scene's bounds, in n equal steps of length h <= step:
//   a_k = 1 - exp(-tau_k h / dt), tau(s) = -ln(1 - alpha(s))  (alpha = 1: a_k = 1),
//   pixel = sum_k colour_k a_k T_k + T_end background,  T_k = prod_{j<k} (1 - a_j),
// which is the convention of the particle model (alpha is the opacity of a segment of length dt).
// tau_k is tau at the step's midpoint scalar, or, where transfer-function points lie between the
// scalars at the step's ends (a feature narrower than the step), the mean of tau over that scalar
// interval, integrated piece by piece (colour_k then the tau-weighted mean colour). Steps with an
// end outside every cell use the midpoint sample; samples outside every cell, or with a non-finite
// scalar, contribute nothing. Invalid cells are left out (geom::isValid, as in PBVR) and counted.
// Rays stop early once T < 1e-6.
RadianceImage renderReferenceRadiance(std::span<const Partition> parts, const TransferFunction& tf,
                                      const View& view, const glm::dvec3& background, double dt,
                                      const ReferenceOptions& options);

// 8-bit image of the same: clamp to [0, 1], then value * 255 + 0.5 truncated.
Image renderReference(std::span<const Partition> parts, const TransferFunction& tf, const View& view,
                      const glm::dvec3& background, double dt, const ReferenceOptions& options);

// The default step: a quarter of the median over cells of the length of the edge from node 0 to
// node 1 (an edge in every cell type). 0 for a scene without cells.
double defaultReferenceStep(std::span<const Partition> parts);

// Clamp and round one linear value to 8 bits (shared so that tests and tools quantise alike).
uint8_t quantize(double value);
Image quantize(const RadianceImage& image);

}  // namespace tessera
