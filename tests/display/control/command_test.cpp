// The control channel's command language: every command, every malformed form, and the round trip
// through formatCommand.
#include "display/control/command.h"

#include "support/catch.h"

#include <string>

using namespace tessera;
using namespace tessera::control;
using Catch::Contains;
using Catch::StartsWith;

namespace {

// The command a line parses to; fails the test (showing the error) if it is not one.
Command command(const std::string& line) {
  const ParsedLine parsed = parseLine(line);
  if (const auto* e = std::get_if<ParseError>(&parsed)) FAIL("'" << line << "' was refused: " << e->message);
  REQUIRE(std::holds_alternative<Command>(parsed));
  return std::get<Command>(parsed);
}

template <typename T>
T commandOf(const std::string& line) {
  const Command c = command(line);
  INFO(line);
  REQUIRE(std::holds_alternative<T>(c));
  return std::get<T>(c);
}

// The error message a line gets; fails the test if the line parses.
std::string error(const std::string& line) {
  const ParsedLine parsed = parseLine(line);
  INFO(line);
  REQUIRE(std::holds_alternative<ParseError>(parsed));
  return std::get<ParseError>(parsed).message;
}

}  // namespace

TEST_CASE("the framing camera's parameters are set by absolute values") {
  CHECK(commandOf<CameraAzimuth>("camera azimuth 30").deg == 30);
  CHECK(commandOf<CameraAzimuth>("camera azimuth -712.5").deg == -712.5);
  CHECK(commandOf<CameraElevation>("camera elevation 1e1").deg == 10);
  CHECK(commandOf<CameraZoom>("camera zoom 2.5").factor == 2.5);
  CHECK(commandOf<CameraZoom>("camera zoom 1e-3").factor == 1e-3);
  CHECK(commandOf<CameraOrbit>("camera orbit +15").deg == 15);
  CHECK(commandOf<CameraTilt>("camera tilt -5").deg == -5);
  CHECK(std::holds_alternative<CameraReset>(command("camera reset")));
}

TEST_CASE("words are separated by any run of spaces and tabs, and a trailing carriage return is ignored") {
  CHECK(commandOf<CameraAzimuth>("  camera \t azimuth   30  ").deg == 30);
  CHECK(commandOf<CameraAzimuth>("camera azimuth 30\r").deg == 30);
  CHECK(commandOf<Snapshot>("snapshot\tout/a.png\r").path == "out/a.png");
}

TEST_CASE("camera set reads eye, center, up and fovy, in any order") {
  const auto c = commandOf<CameraSet>("camera set eye 1 2 3 center 4 5 6 up 0 0 1 fovy 40");
  CHECK(c.eye == glm::dvec3(1, 2, 3));
  CHECK(c.center == glm::dvec3(4, 5, 6));
  CHECK(c.up == glm::dvec3(0, 0, 1));
  CHECK(c.fovy_deg == 40);
  CHECK(commandOf<CameraSet>("camera set fovy 40 up 0 0 1 center 4 5 6 eye 1 2 3") == c);
  const Camera cam = c.camera();
  CHECK(cam.eye == c.eye);
  CHECK(cam.center == c.center);
  CHECK(cam.up == c.up);
  CHECK(cam.fovy_deg == 40);
  CHECK(!cam.orthographic);
  CHECK(cam.near_dist == 0);
  // Up need only not be parallel to the view direction, not perpendicular to it.
  CHECK(commandOf<CameraSet>("camera set eye 0 0 5 center 0 0 0 up 0 1 1 fovy 179.9").fovy_deg == 179.9);
  // Huge and tiny coordinates are fine as long as the geometry is.
  CHECK_NOTHROW(commandOf<CameraSet>("camera set eye 1e300 0 0 center -1e300 0 0 up 0 1e-300 0 fovy 10"));
}

TEST_CASE("camera set refuses a camera that cannot look anywhere") {
  CHECK_THAT(error("camera set eye 1 2 3 center 1 2 3 up 0 1 0 fovy 30"), Contains("eye and center"));
  CHECK_THAT(error("camera set eye 0 0 5 center 0 0 0 up 0 0 1 fovy 30"), Contains("not parallel"));
  CHECK_THAT(error("camera set eye 0 0 5 center 0 0 0 up 0 0 -3 fovy 30"), Contains("not parallel"));
  CHECK_THAT(error("camera set eye 0 0 5 center 0 0 0 up 0 0 0 fovy 30"), Contains("non-zero up"));
  CHECK_THAT(error("camera set eye 1e308 0 0 center -1e308 0 0 up 0 1 0 fovy 30"), Contains("too far apart"));
  for (const char* fovy : {"0", "180", "-10", "200"})
    CHECK_THAT(error(std::string("camera set eye 0 0 5 center 0 0 0 up 0 1 0 fovy ") + fovy),
               Contains("0 < fovy < 180"));
}

TEST_CASE("camera set names what is missing, repeated or not a number") {
  const std::string form = "camera set eye X Y Z center X Y Z up X Y Z fovy F";
  CHECK_THAT(error("camera set"), Contains("'camera set' expects 14 arguments (" + form + "), found 0"));
  CHECK_THAT(error("camera set eye 1 2 3 center 4 5 6 up 0 1 0"), Contains("found 12"));
  CHECK_THAT(error("camera set eye 1 2 3 center 4 5 6 up 0 1 0 fovy 30 7"), Contains("found 15"));
  CHECK_THAT(error("camera set eye 1 2 3 eye 4 5 6 up 0 1 0 fovy 30"), Contains("'eye' twice"));
  CHECK_THAT(error("camera set eye 1 2 3 centre 4 5 6 up 0 1 0 fovy 30"),
             Contains("keyword (eye, center, up or fovy) at argument 5, found 'centre'"));
  CHECK_THAT(error("camera set eye 1 2 center 4 5 6 7 up 0 1 0 fovy 30"),
             Contains("eye's numbers to be a finite number, found 'center'"));
  CHECK_THAT(error("camera set eye 1 2 3 center 4 5 6 up 0 1 0 30 fovy"),
             Contains("at argument 13, found '30'"));
  CHECK_THAT(error("camera set eye 1 2 3 center 4 5 6 fovy 30 up 0 1 fovy"),
             Contains("up's numbers to be a finite number, found 'fovy'"));
  CHECK_THAT(error("camera set eye 1 2 nan center 4 5 6 up 0 1 0 fovy 30"),
             Contains("finite number, found 'nan'"));
  CHECK_THAT(error("camera set eye 1 2 3 center 4 5 6 up 0 1 0 fovy inf"),
             Contains("finite number, found 'inf'"));
}

TEST_CASE("numbers must be finite and parse completely") {
  for (const char* bad : {"30deg", "3 0", "nan", "NaN", "inf", "-inf", "infinity", "1e400", "0x10", "", "+",
                          "+-3", "--3", "1..2", "1,5", "30°", "ten"}) {
    const std::string line = std::string("camera azimuth ") + bad;
    const ParsedLine parsed = parseLine(line);
    INFO(line);
    REQUIRE(std::holds_alternative<ParseError>(parsed));
  }
  CHECK_THAT(error("camera azimuth 30deg"),
             Contains("'camera azimuth' expects DEG to be a finite number, found '30deg'"));
  CHECK_THAT(error("camera tilt 1e400"), Contains("found '1e400'"));
}

TEST_CASE("camera zoom must be positive") {
  CHECK_THAT(error("camera zoom 0"), Contains("'camera zoom' expects F > 0"));
  CHECK_THAT(error("camera zoom -2"), Contains("found '-2'"));
  CHECK_THAT(error("camera zoom -0"), Contains("F > 0"));
}

TEST_CASE("a camera command with the wrong argument count names its form") {
  CHECK_THAT(error("camera azimuth"),
             Contains("'camera azimuth' expects 1 argument (camera azimuth DEG), found 0"));
  CHECK_THAT(error("camera elevation 1 2"), Contains("(camera elevation DEG), found 2"));
  CHECK_THAT(error("camera zoom"), Contains("(camera zoom F), found 0"));
  CHECK_THAT(error("camera orbit"), Contains("(camera orbit DEG)"));
  CHECK_THAT(error("camera tilt 1 2 3"), Contains("(camera tilt DEG), found 3"));
  CHECK_THAT(error("camera reset now"),
             Contains("'camera reset' expects 0 arguments (camera reset), found 1"));
  CHECK_THAT(error("camera"), Contains("'camera' needs a subcommand: camera azimuth DEG | "));
  CHECK_THAT(error("camera spin 3"), Contains("unknown camera command 'spin'; expected camera azimuth DEG"));
}

TEST_CASE("field, tf, snapshot and play take one word") {
  CHECK(commandOf<SetField>("field pressure").name == "pressure");
  CHECK(commandOf<SetTransferFunction>("tf viridis").name_or_file == "viridis");
  CHECK(commandOf<SetTransferFunction>("tf tfs/hot.json").name_or_file == "tfs/hot.json");
  CHECK(commandOf<Snapshot>("snapshot /tmp/now.png").path == "/tmp/now.png");
  CHECK(commandOf<Play>("play examples/paths/flythrough.json").path == "examples/paths/flythrough.json");
  // Bytes above ASCII are part of a name (UTF-8 paths), not junk.
  CHECK(commandOf<Snapshot>("snapshot bild-\xc3\xbc.png").path == "bild-\xc3\xbc.png");
  CHECK_THAT(error("field"), Contains("'field' expects 1 argument (field NAME), found 0"));
  CHECK_THAT(error("field a b"), Contains("found 2"));
  CHECK_THAT(error("tf"), Contains("(tf NAME_OR_FILE)"));
  CHECK_THAT(error("snapshot"), Contains("(snapshot PATH)"));
  CHECK_THAT(error("snapshot my file.png"),
             Contains("'snapshot' expects 1 argument (snapshot PATH), found 2"));
  CHECK_THAT(error("play"), Contains("(play PATH)"));
}

TEST_CASE("quality takes L and R as integers within the scene's limits") {
  CHECK(commandOf<SetQuality>("quality 4 16") == SetQuality{4, 16});
  CHECK(commandOf<SetQuality>("quality 1 1") == SetQuality{1, 1});
  CHECK(commandOf<SetQuality>("quality 64 4112") == SetQuality{64, 4112});  // 64^2 * 4112 = 16842752
  CHECK(commandOf<SetQuality>("quality 1 1000000") == SetQuality{1, 1000000});
  // 4^2 * 1052688 is within L^2 R but R is over its own limit.
  CHECK_THAT(error("quality 4 1052688"), Contains("R to be an integer in [1, 1000000], found '1052688'"));
  CHECK_THAT(error("quality 64 4113"),
             Contains("averages 16846848 samples per pixel (L*L*R); at most 16843009"));
  CHECK_THAT(error("quality 0 1"), Contains("'quality' expects L to be an integer in [1, 64], found '0'"));
  CHECK_THAT(error("quality 65 1"), Contains("found '65'"));
  CHECK_THAT(error("quality 4 0"), Contains("R to be an integer in [1, 1000000], found '0'"));
  CHECK_THAT(error("quality 4.0 16"), Contains("found '4.0'"));
  CHECK_THAT(error("quality 4 1e3"), Contains("found '1e3'"));
  CHECK_THAT(error("quality 4 99999999999999999999999"), Contains("R to be an integer"));
  CHECK_THAT(error("quality -4 16"), Contains("found '-4'"));
  CHECK_THAT(error("quality 4"), Contains("'quality' expects 2 arguments (quality L R), found 1"));
  CHECK_THAT(error("quality 4 16 2"), Contains("found 3"));
}

TEST_CASE("stats, stop and quit take nothing") {
  CHECK(std::holds_alternative<Stats>(command("stats")));
  CHECK(std::holds_alternative<Stop>(command("stop")));
  CHECK(std::holds_alternative<Quit>(command("quit")));
  CHECK_THAT(error("stats now"), Contains("'stats' expects 0 arguments (stats), found 1"));
  CHECK_THAT(error("stop 1"), Contains("'stop' expects 0 arguments"));
  CHECK_THAT(error("quit now please"), Contains("'quit' expects 0 arguments (quit), found 2"));
}

TEST_CASE("token and help are lines for the server, not commands for the master") {
  const ParsedLine token = parseLine("token s3cr3t-Value");
  REQUIRE(std::holds_alternative<Authenticate>(token));
  CHECK(std::get<Authenticate>(token).token == "s3cr3t-Value");
  CHECK(std::holds_alternative<Help>(parseLine("help")));
  CHECK_THAT(error("token"), Contains("'token' expects 1 argument (token VALUE), found 0"));
  CHECK_THAT(error("token a b"), Contains("found 2"));
  CHECK_THAT(error("help me"), Contains("'help' expects 0 arguments"));
}

TEST_CASE("help lists every form on one line") {
  const std::string help = helpText();
  CHECK(help.find('\n') == std::string::npos);
  for (const char* form :
       {"camera azimuth DEG", "camera elevation DEG", "camera zoom F", "camera orbit DEG", "camera tilt DEG",
        "camera reset", "camera set eye X Y Z center X Y Z up X Y Z fovy F", "field NAME", "tf NAME_OR_FILE",
        "quality L R", "snapshot PATH", "stats", "play PATH", "stop", "quit", "token VALUE", "help"})
    CHECK_THAT(help, Contains(form));
}

TEST_CASE("an unknown command lists the commands") {
  CHECK_THAT(error("zoom 2"), StartsWith("unknown command 'zoom'; commands: camera, field, tf, quality"));
  CHECK_THAT(error("CAMERA reset"), StartsWith("unknown command 'CAMERA'"));
  CHECK_THAT(error("snapshot.png"), StartsWith("unknown command 'snapshot.png'"));
}

TEST_CASE("empty lines, control bytes and junk are refused with a readable reason") {
  CHECK_THAT(error(""), Contains("empty line"));
  CHECK_THAT(error("   \t "), Contains("empty line"));
  CHECK_THAT(error("\r"), Contains("empty line"));
  CHECK_THAT(error(std::string("stats\0", 6)), Contains("control byte 0x00 at byte 6"));
  CHECK_THAT(error("camera\x1b[A azimuth 3"), Contains("control byte 0x1b at byte 7"));
  CHECK_THAT(error("stats\r\r"), Contains("control byte 0x0d at byte 6"));
  CHECK_THAT(error("\x7f"), Contains("control byte 0x7f"));
  // Junk above ASCII is echoed escaped and shortened, so the reply stays one short printable line.
  const std::string junk = error(std::string(200, '\xff'));
  CHECK_THAT(junk, StartsWith("unknown command '\\xff\\xff"));
  CHECK_THAT(junk, Contains("...'"));
  CHECK(junk.size() < 300);
  for (const char c : junk) CHECK((c >= 0x20 && c < 0x7f));
}

TEST_CASE("a line over the limit is refused even by the parser") {
  CHECK_THAT(error("field " + std::string(kMaxLineBytes, 'a')), Contains("line too long (limit 4096 bytes)"));
  CHECK(commandOf<SetField>("field " + std::string(kMaxLineBytes - 6, 'a')).name.size() == kMaxLineBytes - 6);
}

TEST_CASE("formatCommand writes a line that parses back to the same command") {
  const Command commands[] = {CameraAzimuth{0.1},
                              CameraElevation{-89.999999999999986},
                              CameraZoom{1.0 / 3},
                              CameraOrbit{1e-300},
                              CameraTilt{-45},
                              CameraReset{},
                              CameraSet{{1.0 / 7, 2, 3}, {0, 0, 0}, {0, 1, 0}, 33.3},
                              SetField{"velocity_magnitude"},
                              SetTransferFunction{"tf/a.json"},
                              SetQuality{8, 100},
                              Snapshot{"out/p.png"},
                              Stats{},
                              Play{"paths/a.json"},
                              Stop{},
                              Quit{}};
  for (const Command& c : commands) {
    const std::string line = formatCommand(c);
    INFO(line);
    CHECK(command(line) == c);
  }
}
