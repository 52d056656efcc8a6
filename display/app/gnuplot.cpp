#include "display/app/gnuplot.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <sys/wait.h>

#include "common/base/error.h"

namespace tessera::cli {

namespace {

// A word for sh, in single quotes.
std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

bool gnuplotAvailable() {
  return std::system("command -v gnuplot > /dev/null 2>&1") == 0;
}

void runGnuplot(const std::string& dir, const std::string& script) {
  const std::string cmd =
      "cd " + shellQuote(dir) + " && gnuplot " + shellQuote(script) + " > gnuplot.log 2>&1";
  const int status = std::system(cmd.c_str());
  if (status != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream log(dir + "/gnuplot.log");
    std::stringstream text;
    text << log.rdbuf();
    throw RuntimeError("gnuplot failed on " + dir + "/" + script + " (exit status " +
                       std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "): " + text.str());
  }
}

}  // namespace tessera::cli
