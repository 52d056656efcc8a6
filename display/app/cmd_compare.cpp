// `tessera compare A.png B.png`: image error for people and scripts (pbrt's `imgtool diff`). Prints one
// "name value" pair per line so that scripts can grep or split it.
#include <cmath>
#include <cstdio>

#include "common/base/error.h"
#include "common/model/image.h"
#include "display/app/args.h"
#include "display/app/commands.h"

namespace tessera::cli {

int runCompare(int argc, char** argv) {
  Args args("compare", "tessera compare A.png B.png [--diff D.png] [--gain G] [--max-rmse X]",
            "Compare two PNG images of the same size. Prints rmse, psnr (dB; inf for identical images), "
            "max_abs and mean_abs, in 8-bit units over all colour channels, one per line.");
  args.positional("A.png", "first image")
      .positional("B.png", "second image")
      .option("diff", "D.png", "write |A - B| per channel, multiplied by --gain, as a PNG")
      .option("gain", "G", "scale of the difference image", "4")
      .option("max-rmse", "X", "exit with status 1 when the RMSE exceeds X (for scripts and tests)");
  if (!args.parse(argc, argv, 2)) return 0;
  if (args.positionals().size() != 2)
    throw InputError("compare: expected two images A.png B.png, found " +
                     std::to_string(args.positionals().size()) + " arguments");
  const double gain = args.getDouble("gain");
  if (!(gain >= 0.0) || !std::isfinite(gain))
    throw InputError("compare: option '--gain' expects a non-negative number, found '" + args.get("gain") +
                     "'");
  double max_rmse = -1.0;
  if (args.has("max-rmse")) {
    max_rmse = args.getDouble("max-rmse");
    if (!(max_rmse >= 0.0))
      throw InputError("compare: option '--max-rmse' expects a non-negative number, found '" +
                       args.get("max-rmse") + "'");
  }

  const std::string& path_a = args.positionals()[0];
  const std::string& path_b = args.positionals()[1];
  const Image a = readPng(path_a);
  const Image b = readPng(path_b);
  if (a.width != b.width || a.height != b.height)
    throw InputError("compare: " + path_a + " is " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " but " + path_b + " is " + std::to_string(b.width) + "x" +
                     std::to_string(b.height));
  const ImageDifference d = compareImages(a, b);
  if (args.has("diff")) writePng(args.get("diff"), differenceImage(a, b, gain));

  std::printf("rmse %.6g\n", d.rmse);
  if (std::isinf(d.psnr)) {
    std::printf("psnr inf\n");
  } else {
    std::printf("psnr %.4f\n", d.psnr);
  }
  std::printf("max_abs %d\n", d.max_abs);
  std::printf("mean_abs %.6g\n", d.mean_abs);
  std::fflush(stdout);
  if (max_rmse >= 0.0 && d.rmse > max_rmse) {
    std::fprintf(stderr, "tessera compare: rmse %.6g exceeds --max-rmse %.6g\n", d.rmse, max_rmse);
    return 1;
  }
  return 0;
}

}  // namespace tessera::cli
