// Plots through gnuplot (Debian's gnuplot-nox, which the launcher installs): a generated script run as a
// subprocess in the directory of its data, so the script and data stay beside the PNG for anyone to rerun.
#pragma once

#include <string>

namespace tessera::cli {

// Whether a `gnuplot` is on PATH.
bool gnuplotAvailable();
// Runs `gnuplot SCRIPT` in `dir` (its output in dir/gnuplot.log). Throws RuntimeError naming the script
// and the log when gnuplot fails.
void runGnuplot(const std::string& dir, const std::string& script);

}  // namespace tessera::cli
