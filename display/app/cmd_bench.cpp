// `tessera bench`: image error against run time over the sub-pixel level L and the repetitions R (the
// sweep, bench.h), or with --model the measurements and fit of the paper's performance model extended
// to walls (bench_model.h).
#include "common/base/error.h"
#include "display/app/args.h"
#include "display/app/bench.h"
#include "display/app/bench_model.h"
#include "display/app/cache_options.h"
#include "display/app/commands.h"
#include "display/app/scene_options.h"

namespace tessera::cli {

int runBench(int argc, char** argv) {
  Args args(
      "bench",
      "tessera bench --data PATH [--field NAME] [--tf TF] [--size WxH] [--wall FILE] [--levels 1,2,4] "
      "[--repeats 1,4,16] --out DIR\n"
      "       tessera bench --model --data PATH [--field NAME] [--tf TF] --wall FILE [--wall FILE ...] --out "
      "DIR",
      "Sweeps the sub-pixel level L and the repetitions R, times every (L, R) and measures its error against "
      "the\n"
      "reference ray caster (computed once, cached in DIR): DIR/bench.csv, DIR/error_vs_time.png and\n"
      "DIR/error_vs_samples.png (gnuplot). Without --wall the single-process renderer is timed; with --wall "
      "the\n"
      "distributed pipeline (in one process, or one rank per process under mpirun).\n"
      "With --model: the per-unit costs and counts of the paper's performance model (eqs. 19-31) measured "
      "over\n"
      "compute-rank counts, the least-squares fit of T(n, D), and the predicted optimal rank counts.");
  addSceneOptions(args, false);
  addCacheOption(args);  // the wall sweep's compute ranks (render --wall reads it)
  args.option("size", "WxH", "image size in pixels (without --wall)", "512x512")
      .option("levels", "LIST", "sub-pixel levels to sweep", "1,2,3,4,6,8")
      .option("repeats", "LIST", "repetition counts to sweep", "1,4,16,64")
      .option("runs", "N", "runs of every (L, R); the CSV has their medians (and min, max of the frame time)",
              "1")
      .option("threads", "N", "worker threads of the process, or of every compute rank (0: one per core)",
              "0")
      .option("supersample", "N", "the reference: N x N rays per pixel", "2")
      .option("step", "LENGTH", "the reference: sampling step (0: a quarter of the median cell edge)", "0")
      .option(
          "wall", "FILE",
          "wall configuration: time the distributed pipeline (with --model: repeatable, the walls to model)",
          "", true)
      .option("ranks", "N|LIST",
              "with --wall in one process: compute ranks (0: one per core); with --model: the compute-rank "
              "counts to measure",
              "0")
      .option("timeout", "S", "with --wall: longest wait for any message", "1800")
      .option(
          "scale", "N",
          "with --model: measure the walls with every pixel size divided by N and scale the counts by N^2 "
          "(0: the smallest power of two that brings a canvas to at most 2^20 pixels)",
          "0")
      .option("title", "TEXT", "the plots' title (default: the dataset and field)")
      .option("out", "DIR", "output directory (created); the reference is cached here")
      .flag("no-plot", "write the CSV only (no gnuplot)")
      .flag("model", "measure and fit the performance model instead of sweeping L and R")
      .flag("quiet", "print nothing but errors");
  if (!args.parse(argc, argv, 2)) return 0;
  if (args.has("model")) return runBenchModel(args);
  if (args.has("scale")) throw InputError("option '--scale' needs '--model'");
  if (args.getAll("wall").size() > 1)
    throw InputError("option '--wall' is given more than once; only '--model' takes several walls");
  return runBenchSweep(args, argc, argv);
}

}  // namespace tessera::cli
