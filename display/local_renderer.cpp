#include "display/local_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "common/base/error.h"
#include "common/model/subpixel_buffer.h"
#include "compute/model/optical_depth_table.h"
#include "compute/projection/projector.h"
#include "display/compositing/pixel_accumulator.h"

namespace tessera {

uint32_t backgroundRgb(const glm::dvec3& background) {
  return packColor(background);
}

PbvrResult renderPbvr(std::span<const Partition> parts, const TransferFunction& tf, const View& view,
                      const glm::dvec3& background, const PbvrOptions& options) {
  TESSERA_CHECK(options.level >= 1 && options.repetitions >= 1);
  using Clock = std::chrono::steady_clock;
  const OpticalDepthTable tau(tf);
  GeneratorSettings gs;
  gs.level = options.level;
  gs.dt = options.dt;
  gs.seed = options.seed;
  const ParticleGenerator generator(tau, view, gs);
  const Projector projector(view, options.level, tf);
  const int L = options.level;
  const int threads =
      std::max(1, options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency()));

  // Work items: chunks of cells over all partitions.
  struct Chunk {
    size_t part, begin, end;
  };
  std::vector<Chunk> chunks;
  constexpr size_t kChunk = 512;
  for (size_t p = 0; p < parts.size(); ++p)
    for (size_t c = 0; c < parts[p].cellCount(); c += kChunk)
      chunks.push_back({p, c, std::min(parts[p].cellCount(), c + kChunk)});

  PixelAccumulator acc(0, 0, view.width(), view.height(), L);
  std::vector<std::unique_ptr<SubpixelBuffer>> buffers;
  for (int t = 0; t < threads; ++t)
    buffers.push_back(
        std::make_unique<SubpixelBuffer>(0, 0, int64_t(view.width()) * L, int64_t(view.height()) * L));

  PbvrResult result;
  for (int rep = 0; rep < options.repetitions; ++rep) {
    const auto t0 = Clock::now();
    std::atomic<size_t> next{0};
    std::vector<GenerationStats> stats(static_cast<size_t>(threads));
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&](int t) {
      try {
        SubpixelBuffer& buf = *buffers[size_t(t)];
        for (size_t i; (i = next.fetch_add(1)) < chunks.size();) {
          const Chunk& ch = chunks[i];
          for (size_t c = ch.begin; c < ch.end; ++c)
            generator.generate(parts[ch.part], c, uint32_t(rep), stats[size_t(t)],
                               [&](const Particle& particle) { projector.project(particle, buf); });
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    if (failure) std::rethrow_exception(failure);
    size_t bytes = 0;
    for (const auto& b : buffers) bytes += b->memoryBytes();
    result.peak_buffer_bytes = std::max(result.peak_buffer_bytes, bytes);
    for (int t = 1; t < threads; ++t) {
      buffers[0]->mergeFrom(*buffers[size_t(t)]);
      buffers[size_t(t)]->clear();
    }
    const auto t1 = Clock::now();
    result.active_subpixels += buffers[0]->activeCount();
    acc.add(*buffers[0]);
    buffers[0]->clear();
    for (const auto& s : stats) {
      if (rep == 0)
        result.stats.add(s);
      else
        result.stats.particles += s.particles;
    }
    result.seconds_generate_project += std::chrono::duration<double>(t1 - t0).count();
    result.seconds_resolve += std::chrono::duration<double>(Clock::now() - t1).count();
  }
  result.image = acc.resolve(backgroundRgb(background));
  return result;
}

}  // namespace tessera
