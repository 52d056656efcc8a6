// pbvr_bench: single-threaded throughput of particle generation and of projection, measured apart.
//
// `tessera render` reports one "generate+project" rate; to know where the time goes (DESIGN.md section
// 10 sets targets for each stage separately) this program times (a) generation alone, the sink only
// counting particles, and (b) generation followed by projection into a SubpixelBuffer, on the same
// cells, view and seed. The projection rate is particles / (t_b - t_a); (c) projects a stored sample of
// the particles alone, as a cross-check of that difference. Each stage runs --runs times; the median is
// reported, because the machine is shared. Not a test: it asserts nothing and is not
// registered with CTest (docs/BENCHMARKS.md has the commands and the figures).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "common/model/camera.h"
#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"
#include "compute/model/optical_depth_table.h"
#include "compute/projection/projector.h"
#include "compute/sampling/particle_generator.h"
#include "display/app/args.h"

namespace {

using namespace tessera;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Peak resident set size of this process so far, in MiB (Linux reports ru_maxrss in KiB).
double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

// One pass over every cell of every partition (repetition 0), each particle handed to `sink`.
template <class Sink>
GenerationStats generateAll(const std::vector<Partition>& parts, const ParticleGenerator& generator,
                            Sink&& sink) {
  GenerationStats stats;
  for (const Partition& part : parts)
    for (size_t c = 0; c < part.cellCount(); ++c) generator.generate(part, c, 0, stats, sink);
  return stats;
}

int run(int argc, char** argv) {
  cli::Args args(
      "pbvr_bench",
      "pbvr_bench --data PATH [--field NAME] [--tf TF] [--size WxH] [--level L] [--runs N] "
      "[--azimuth DEG] [--elevation DEG] [--seed N] [--stored N]",
      "Times, on one thread, particle generation alone and generation + projection into a sub-pixel\n"
      "buffer, with the scene set up as `tessera render` sets it up (framing camera, dt = the TF's or\n"
      "the bounding-box diagonal / 100). Prints the median of --runs runs of each, the projection rate\n"
      "particles / (t_gen+proj - t_gen), the peak resident set size, and then (--stored) the rate of\n"
      "projection alone over particles kept in memory.");
  args.option("data", "PATH", "a .vtk/.vtu/.pvtu file or a directory of partition files (repeatable)", "",
              true)
      .option("field", "NAME", "field to render (vectors as magnitude); required")
      .option("tf", "NAME|FILE", "transfer function: a preset name or a JSON file", "default")
      .option("size", "WxH", "image size in pixels", "1024x768")
      .option("level", "L", "sub-pixel level", "2")
      .option("runs", "N", "runs of each stage; the median is reported", "3")
      .option("azimuth", "DEG", "framing camera azimuth", "0")
      .option("elevation", "DEG", "framing camera elevation", "0")
      .option("seed", "N", "random seed", "1")
      .option("stored", "N", "also time projection alone over the first N particles kept in memory (0: skip)",
              "4000000");
  if (!args.parse(argc, argv, 1)) return 0;
  if (!args.has("data")) throw InputError("pbvr_bench: option '--data PATH' is required");
  if (!args.has("field")) throw InputError("pbvr_bench: option '--field NAME' is required");
  const long long level = args.getInt("level"), runs = args.getInt("runs");
  if (level < 1 || level > 64)
    throw InputError("pbvr_bench: option '--level' expects an integer in [1, 64], found " +
                     args.get("level"));
  if (runs < 1 || runs > 1000)
    throw InputError("pbvr_bench: option '--runs' expects an integer in [1, 1000], found " +
                     args.get("runs"));
  const auto [width, height] = args.getSize("size");

  // Load only the requested field, as the renderer does.
  const auto t_load = Clock::now();
  std::vector<Partition> parts;
  ReadOptions read;
  read.field = args.get("field");
  for (const PartitionSource& source : resolveDataset(args.getAll("data")))
    parts.push_back(readPartition(source, read));
  const double load_s = std::chrono::duration<double>(Clock::now() - t_load).count();

  Bounds bounds;
  double smin = INFINITY, smax = -INFINITY;
  size_t cells = 0, mesh_bytes = 0;
  for (const Partition& p : parts) {
    bounds.extend(p.bounds());
    cells += p.cellCount();
    mesh_bytes += p.memoryBytes();
    for (float v : p.scalars)
      if (std::isfinite(v)) smin = std::min(smin, double(v)), smax = std::max(smax, double(v));
  }
  if (bounds.empty()) throw InputError("pbvr_bench: the dataset given by --data has no cells");
  if (smin > smax) smin = smax = 0;

  TransferFunction tf = TransferFunction::load(args.get("tf"));
  tf.resolveRange(smin, smax);
  const Camera camera = Camera::framing(bounds, double(width) / double(height), args.getDouble("azimuth"),
                                        args.getDouble("elevation"));
  const View view(camera, width, height, bounds);
  const OpticalDepthTable tau(tf);
  GeneratorSettings settings;
  settings.level = int(level);
  settings.dt = tf.dt > 0 ? tf.dt : bounds.diagonal() / 100.0;
  settings.seed = uint64_t(args.getInt("seed"));
  const ParticleGenerator generator(tau, view, settings);
  const Projector projector(view, int(level), tf);
  SubpixelBuffer buffer(0, 0, int64_t(width) * level, int64_t(height) * level);

  std::printf("dataset   %zu partitions, %zu cells, field %s [%g, %g], mesh %.1f MiB, load %.2f s\n",
              parts.size(), cells, read.field.c_str(), smin, smax, double(mesh_bytes) / (1 << 20), load_s);
  std::printf("scene     %dx%d, L=%lld, dt %g, tf %s, %lld runs per stage, 1 thread\n", width, height, level,
              settings.dt, tf.name.c_str(), runs);

  std::vector<double> t_gen, t_both;
  uint64_t particles = 0, active = 0;
  size_t buffer_bytes = 0;
  GenerationStats first;
  for (long long r = 0; r < runs; ++r) {
    uint64_t counted = 0;
    const auto t0 = Clock::now();
    const GenerationStats s = generateAll(parts, generator, [&](const Particle&) { ++counted; });
    t_gen.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    TESSERA_CHECK_EQ(counted, s.particles);
    if (r == 0) first = s;
    particles = s.particles;

    buffer.clear();
    const auto t1 = Clock::now();
    const GenerationStats s2 =
        generateAll(parts, generator, [&](const Particle& p) { projector.project(p, buffer); });
    t_both.push_back(std::chrono::duration<double>(Clock::now() - t1).count());
    // Same seed, same repetition: the same particles (the counter-based RNG makes the runs identical).
    TESSERA_CHECK_EQ(s2.particles, particles);
    active = buffer.activeCount();
    buffer_bytes = std::max(buffer_bytes, buffer.memoryBytes());
  }

  const double tg = median(t_gen), tb = median(t_both);
  const double mp = double(particles) * 1e-6;
  std::printf("cells     visited %llu: empty %llu, culled %llu, invalid %llu, non-finite %llu\n",
              (unsigned long long)first.cells, (unsigned long long)first.cells_empty,
              (unsigned long long)first.cells_culled, (unsigned long long)first.cells_invalid,
              (unsigned long long)first.cells_nonfinite);
  std::printf("particles %llu (expected %.0f), given up %llu\n", (unsigned long long)particles,
              first.expected_particles, (unsigned long long)first.particles_given_up);
  std::printf("generate          median %.3f s  (runs:", tg);
  for (double t : t_gen) std::printf(" %.3f", t);
  std::printf(")  %.2f M particles/s\n", mp / tg);
  std::printf("generate+project  median %.3f s  (runs:", tb);
  for (double t : t_both) std::printf(" %.3f", t);
  std::printf(")  %.2f M particles/s\n", mp / tb);
  if (tb > tg)
    std::printf("project           %.3f s  %.1f M particles/s (particles / (t_b - t_a))\n", tb - tg,
                mp / (tb - tg));
  else
    std::printf("project           not measurable: t_b <= t_a (noise larger than the projection time)\n");
  std::printf("buffer    %llu active sub-pixels, %.1f MiB of blocks\n", (unsigned long long)active,
              double(buffer_bytes) / (1 << 20));
  std::printf("peak RSS  %.1f MiB (stages a and b)\n", peakRssMiB());

  // (c) A cross-check of the difference above, which is noisy when projection is a small part of
  // t_b: the first --stored particles are kept in memory and projected alone. Run last, because the
  // stored particles (32 bytes each) raise the peak RSS reported above.
  const long long stored_max = args.getInt("stored");
  if (stored_max > 0) {
    std::vector<Particle> stored;
    stored.reserve(size_t(std::min<long long>(stored_max, (long long)particles)));
    generateAll(parts, generator, [&](const Particle& p) {
      if (stored.size() < stored.capacity()) stored.push_back(p);
    });
    std::vector<double> t_proj;
    for (long long r = 0; r < runs; ++r) {
      buffer.clear();
      const auto t2 = Clock::now();
      for (const Particle& p : stored) projector.project(p, buffer);
      t_proj.push_back(std::chrono::duration<double>(Clock::now() - t2).count());
    }
    const double tp = median(t_proj);
    std::printf("project (stored)  median %.3f s  (runs:", tp);
    for (double t : t_proj) std::printf(" %.3f", t);
    std::printf(")  %.1f M particles/s over the first %zu particles\n", double(stored.size()) * 1e-6 / tp,
                stored.size());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const tessera::InputError& e) {
    std::fprintf(stderr, "pbvr_bench: error: %s\n", e.what());
    return tessera::kExitInputError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pbvr_bench: error: %s\n", e.what());
    return tessera::kExitRuntimeError;
  }
}
