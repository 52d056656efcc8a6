#include "common/base/error.h"

#include "support/catch.h"

using namespace tessera;

TEST_CASE("an input error names the file and the place") {
  FileLoc loc{"data/a.vtk", 12, -1, ""};
  InputError e(loc, "expected 8 node indices, found 7");
  CHECK(std::string(e.what()) == "data/a.vtk:12: expected 8 node indices, found 7");
  FileLoc byte{"b.vtu", -1, 4096, ""};
  CHECK(std::string(InputError(byte, "truncated").what()) == "b.vtu: byte 4096: truncated");
  FileLoc key{"wall.json", -1, -1, "tiles[2].x"};
  CHECK(std::string(InputError(key, "must be >= 0").what()) == "wall.json: key 'tiles[2].x': must be >= 0");
}

TEST_CASE("a failed check reports both operands") {
  try {
    TESSERA_CHECK_EQ(1 + 1, 3);
    FAIL("check did not throw");
  } catch (const RuntimeError& e) {
    CHECK(std::string(e.what()).find("with values 2 and 3") != std::string::npos);
  }
}
