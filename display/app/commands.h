// The tessera commands. Each returns the process exit status; errors are thrown and turned into
// messages and exit codes in main().
#pragma once

namespace tessera::cli {

int runGenerate(int argc, char** argv);   // cmd_generate.cpp
int runInfo(int argc, char** argv);       // cmd_info.cpp
int runRender(int argc, char** argv);     // cmd_render.cpp
int runReference(int argc, char** argv);  // cmd_reference.cpp
int runCompare(int argc, char** argv);    // cmd_compare.cpp
int runServe(int argc, char** argv);      // cmd_serve.cpp
int runPlay(int argc, char** argv);       // cmd_play.cpp
int runBench(int argc, char** argv);      // cmd_bench.cpp

}  // namespace tessera::cli
