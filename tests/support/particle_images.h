// Mean images rendered straight from the particle generator, as floating-point values (no 8-bit
// rounding, which would bias a mean at the 1e-3 level), for statistical tests of the particle model.
// White particles on black: a pixel's value is the fraction of its L^2 R sub-pixel samples covered.
#pragma once

#include <span>
#include <vector>

#include "common/model/camera.h"
#include "common/model/mesh.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/model/optical_depth_table.h"
#include "compute/projection/projector.h"
#include "compute/sampling/particle_generator.h"
#include "display/compositing/pixel_accumulator.h"

namespace tessera::test {

struct CoverageImage {
  std::vector<double> value;  // per pixel, row-major: the covered fraction of its samples
  GenerationStats stats;      // of the first repetition, particles of all
};

inline CoverageImage renderCoverage(std::span<const Partition> parts, const TransferFunction& tf,
                                    const View& view, const GeneratorSettings& gs, int repetitions) {
  const OpticalDepthTable tau(tf);
  const ParticleGenerator gen(tau, view, gs);
  const Projector proj(view, gs.level, tf);
  PixelAccumulator acc(0, 0, view.width(), view.height(), gs.level);
  CoverageImage out;
  for (int r = 0; r < repetitions; ++r) {
    SubpixelBuffer buf(0, 0, int64_t(view.width()) * gs.level, int64_t(view.height()) * gs.level);
    GenerationStats stats;
    for (const Partition& part : parts)
      for (size_t c = 0; c < part.cellCount(); ++c)
        gen.generate(part, c, uint32_t(r), stats, [&](const Particle& p) { proj.project(p, buf); });
    acc.add(buf);
    if (r == 0)
      out.stats = stats;
    else
      out.stats.particles += stats.particles;
  }
  const std::vector<double> rgb = acc.mean(0x000000);
  for (size_t i = 0; i < rgb.size(); i += 3) out.value.push_back(rgb[i]);
  return out;
}

}  // namespace tessera::test
