// Frame sequences: the orbit's azimuths and the frame-numbered output paths.
#include "display/frame_source.h"

#include "support/catch.h"

#include "common/base/error.h"

using namespace tessera;
using Catch::Contains;

TEST_CASE("frame paths take one printf-style frame number") {
  CHECK(framePath("out/p%04d.png", 7) == "out/p0007.png");
  CHECK(framePath("out/p%d.png", 12345) == "out/p12345.png");
  CHECK(framePath("f%3d", 5) == "f  5");
  CHECK(framePath("100%%/f%02d.png", 3) == "100%/f03.png");
  CHECK(framePath("plain.png", 3) == "plain.png");
  CHECK(hasFrameNumber("a%04d.png", "poster"));
  CHECK(!hasFrameNumber("a.png", "poster"));
  CHECK(!hasFrameNumber("100%%.png", "poster"));
  for (const char* bad : {"a%s.png", "a%d%d.png", "a%", "a%123d.png", "a%x"})
    CHECK_THROWS_WITH(hasFrameNumber(bad, "poster"), Contains("'--poster' takes one frame number"));
}

TEST_CASE("an orbit advances the azimuth by k * degrees / N and ends after N frames") {
  OrbitFrames orbit(Framing{10, 20, 1.5, false}, 4, 90, "p%02d.png", "tiles/%04d");
  for (int k = 0; k < 4; ++k) {
    const auto r = orbit.next(uint64_t(k));
    REQUIRE(r);
    CHECK(r->framing.azimuth_deg == 10 + k * 22.5);
    CHECK(r->framing.elevation_deg == 20);
    CHECK(r->framing.zoom == 1.5);
    CHECK(r->poster_path == "p0" + std::to_string(k) + ".png");
    CHECK(r->tiles_dir == "tiles/000" + std::to_string(k));
  }
  CHECK(!orbit.next(4));
  OrbitFrames quiet(Framing{}, 1, 0, "", "");
  CHECK(quiet.next(0)->poster_path.empty());
}
