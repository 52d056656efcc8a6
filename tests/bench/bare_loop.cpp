// bare_loop: the machine's limit for PBVR's inner loops on one core, the yardstick of
// docs/BENCHMARKS.md ("Generation speed (issue 8)").
//
// Two loops with nothing of the model around them: (a) generation: a point uniform in a tetrahedron
// (barycentric: the spacings of three sorted uniforms), its scalar interpolated, its colour looked up
// in a 256-entry table; (b) projection + depth test: perspective divide, floor to a sub-pixel of a
// 4096 x 4096 buffer (flat arrays, no blocks), keep the nearer (depth, colour). The cells are the 6
// tetrahedra of each cube of a slab of N x N x 4 cubes seen face on (N = 512: a cube covers 8 x 8
// sub-pixels, L = 4 on a 1024^2 image), generated on the fly in grid order (spatial order, the best
// case for the depth buffer; a real generator gathers its nodes too). Random numbers: a splitmix64
// stream (the bare limit), or one Philox4x64-10 block per particle from CellRandom (the particle
// generator's streams took that much until its candidates took two to a block). Times are thread CPU
// time (a shared machine's wall clock counts other processes' time too), medians of the runs. Not a
// test: it asserts nothing.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "common/base/counter_rng.h"

namespace {

double cpuNow() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Point {
  double x, y, z;
  uint32_t rgb;
};

// splitmix64: a fast non-cryptographic stream (the bare loop's random numbers).
struct SplitMix {
  uint64_t state;
  double uniform() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double(z >> 12) + 0.5) * (1.0 / 4503599627370496.0);
  }
};

constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int kSplit[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                              {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};

}  // namespace

int main(int argc, char** argv) {
  // bare_loop [N (cubes per side)] [particles per tetrahedron] [runs]
  const int grid = argc > 1 ? std::atoi(argv[1]) : 512;
  const int per_tet = argc > 2 ? std::atoi(argv[2]) : 4;
  const int runs = argc > 3 ? std::atoi(argv[3]) : 5;
  constexpr int kLayers = 4;
  if (grid < 1 || per_tet < 1 || runs < 1) {
    std::fprintf(stderr, "usage: bare_loop [N >= 1] [particles per tetrahedron >= 1] [runs >= 1]\n");
    return 2;
  }
  uint32_t lut[256];
  for (int i = 0; i < 256; ++i) lut[i] = uint32_t(i) << 16 | uint32_t(255 - i) << 8 | 128u;

  // The slab [0, 1]^2 x [0, 4 / N] seen face on from z = 2 (forward -z), filling the 4096^2 buffer.
  constexpr int kSide = 4096;
  const double h = 1.0 / grid, eye[3] = {0.5, 0.5, 2.0}, focal = kSide * 2.0 / 1.0 / 1.02;
  std::vector<float> depth(size_t(kSide) * kSide);
  std::vector<uint32_t> color(size_t(kSide) * kSide);
  constexpr size_t kBatch = 8192;
  std::vector<Point> batch(kBatch + 6 * size_t(per_tet));
  const size_t cubes = size_t(grid) * grid * kLayers, total = cubes * 6 * size_t(per_tet);
  std::printf("bare_loop: %zu tetrahedra, %d particles each (%.1f M), %dx%d buffer, %d runs, 1 thread\n",
              cubes * 6, per_tet, double(total) * 1e-6, kSide, kSide, runs);

  for (const bool philox : {false, true}) {
    std::vector<double> t_gen, t_proj;
    uint64_t written = 0;
    for (int r = 0; r < runs; ++r) {
      std::fill(depth.begin(), depth.end(), INFINITY);
      std::fill(color.begin(), color.end(), 0u);
      double gen = 0, proj = 0;
      SplitMix rng{uint64_t(r) + 1};
      size_t n = 0;
      double t0 = cpuNow();
      auto project = [&] {
        const double t1 = cpuNow();
        gen += t1 - t0;
        for (size_t i = 0; i < n; ++i) {
          const Point& p = batch[i];
          const double z = eye[2] - p.z;  // depth along -z
          const double inv = focal / z;
          const double px = kSide / 2 + (p.x - eye[0]) * inv, py = kSide / 2 - (p.y - eye[1]) * inv;
          if (!(px >= 0 && py >= 0 && px < kSide && py < kSide)) continue;
          const size_t at = size_t(int(py)) * kSide + size_t(int(px));
          const float d = float(z);
          if (d < depth[at] || (d == depth[at] && p.rgb < color[at])) {
            depth[at] = d;
            color[at] = p.rgb;
          }
        }
        n = 0;
        t0 = cpuNow();
        proj += t0 - t1;
      };
      uint64_t cell = 0;
      for (int k = 0; k < kLayers; ++k)
        for (int j = 0; j < grid; ++j)
          for (int i = 0; i < grid; ++i)
            for (const auto& sp : kSplit) {
              double x[4][3], s[4];
              for (int v = 0; v < 4; ++v) {
                const int* c = kCorner[sp[v]];
                x[v][0] = (i + c[0]) * h;
                x[v][1] = (j + c[1]) * h;
                x[v][2] = (k + c[2]) * h;
                s[v] = x[v][0] + x[v][1];
              }
              for (int q = 0; q < per_tet; ++q) {
                double a, b, c;
                if (philox) {
                  tessera::CellRandom stream(1, cell, uint32_t(r), uint64_t(q));
                  a = stream.uniform(), b = stream.uniform(), c = stream.uniform();
                } else {
                  a = rng.uniform(), b = rng.uniform(), c = rng.uniform();
                }
                const double lo = std::min(a, b), hi = std::max(a, b);
                const double q0 = std::min(lo, c), q2 = std::max(hi, c), mid = a + b + c - q0 - q2;
                const double u = q0, v = mid - q0, w = q2 - mid, t = 1.0 - q2;
                Point& p = batch[n++];
                p.x = t * x[0][0] + u * x[1][0] + v * x[2][0] + w * x[3][0];
                p.y = t * x[0][1] + u * x[1][1] + v * x[2][1] + w * x[3][1];
                p.z = t * x[0][2] + u * x[1][2] + v * x[2][2] + w * x[3][2];
                const double sv = t * s[0] + u * s[1] + v * s[2] + w * s[3];
                p.rgb = lut[std::clamp(int(sv * 127.5), 0, 255)];
              }
              ++cell;
              if (n >= kBatch) project();
            }
      project();
      t_gen.push_back(gen);
      t_proj.push_back(proj);
      written = 0;
      for (float d : depth) written += d < INFINITY;
    }
    const double g = median(t_gen), p = median(t_proj), mp = double(total) * 1e-6;
    std::printf(
        "%-8s generate %.3f s %6.1f M/s | project+depth %.3f s %6.1f M/s | both %6.1f M/s"
        "  (%llu of %d^2 sub-pixels written)\n",
        philox ? "philox" : "splitmix", g, mp / g, p, mp / p, mp / (g + p), (unsigned long long)written,
        kSide);
  }
  return 0;
}
