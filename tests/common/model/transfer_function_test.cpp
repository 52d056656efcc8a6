// Transfer functions: interpolation, range resolution, presets, the project's JSON, ParaView's JSON and
// every validation message.
#include "common/model/transfer_function.h"

#include "support/catch.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "common/base/error.h"
#include "common/model/color_space.h"
#include "tests/support/test_paths.h"

using Catch::Matchers::Contains;
using tessera::InputError;
using tessera::TransferFunction;

namespace {

// The InputError message for `text` parsed as file "tf.json".
std::string errorFor(const std::string& text, const std::string& source = "tf.json") {
  try {
    TransferFunction::fromJson(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("expected an InputError for: " << text);
  return "";
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = tessera::test::binaryPath("test_output/transfer_function_test");
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const char* const kRamp = R"({"color": [[0, 0, 0, 0], [1, 1, 0.5, 0]], "opacity": [[0, 0], [1, 0.8]]})";

}  // namespace

TEST_CASE("Colour and opacity interpolate linearly between points and are exact at them", "[tf]") {
  const TransferFunction tf = TransferFunction::fromJson(kRamp, "ramp.json");
  CHECK(tf.name == "ramp");
  CHECK(tf.relative);
  CHECK(tf.alphaAt(0.0) == 0.0);
  CHECK(tf.alphaAt(1.0) == 0.8);
  CHECK(tf.alphaAt(0.25) == Approx(0.2));
  const glm::dvec3 c = tf.colorAt(0.25);
  CHECK(c.r == Approx(0.25));
  CHECK(c.g == Approx(0.125));
  CHECK(c.b == 0.0);
  CHECK(tf.colorAt(1.0) == glm::dvec3(1.0, 0.5, 0.0));
}

TEST_CASE("Values outside the first and last point take the end values", "[tf]") {
  const TransferFunction tf = TransferFunction::fromJson(kRamp, "ramp.json");
  CHECK(tf.alphaAt(-5.0) == 0.0);
  CHECK(tf.alphaAt(7.0) == 0.8);
  CHECK(tf.colorAt(-1.0) == glm::dvec3(0.0));
  CHECK(tf.colorAt(2.0) == glm::dvec3(1.0, 0.5, 0.0));
}

TEST_CASE("A NaN scalar is transparent", "[tf]") {
  const TransferFunction tf = TransferFunction::preset("step");
  CHECK(tf.alphaAt(std::numeric_limits<double>::quiet_NaN()) == 0.0);
}

TEST_CASE("Two points at the same value make a jump whose value at the point is the right-hand one", "[tf]") {
  TransferFunction tf = TransferFunction::fromJson(
      R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [0.5, 0], [0.5, 0.5], [1, 0.5]]})", "step.json");
  CHECK(tf.alphaAt(0.5) == 0.5);
  CHECK(tf.alphaAt(std::nextafter(0.5, 0.0)) == 0.0);
  CHECK(tf.alphaAt(0.25) == 0.0);
  CHECK(tf.alphaAt(0.75) == 0.5);
  CHECK(tf.opacityKnots() == std::vector<double>{0.0, 0.5, 1.0});

  SECTION("and so does the step preset") {
    const TransferFunction step = TransferFunction::preset("step");
    CHECK(step.alphaAt(0.5) == 0.5);
    CHECK(step.alphaAt(0.4999) == 0.0);
    CHECK(step.alphaAt(1.0) == 0.5);
  }
  SECTION("also after the range is resolved") {
    tf.resolveRange(10.0, 20.0);
    CHECK(tf.alphaAt(15.0) == 0.5);
    CHECK(tf.alphaAt(std::nextafter(15.0, 0.0)) == 0.0);
  }
}

TEST_CASE("resolveRange maps relative points onto the field's range exactly at the ends", "[tf]") {
  TransferFunction tf = TransferFunction::fromJson(kRamp, "ramp.json");
  tf.resolveRange(-0.1, 0.7);
  CHECK_FALSE(tf.relative);
  CHECK(tf.opacity.front().s == -0.1);
  CHECK(tf.opacity.back().s == 0.7);
  CHECK(tf.alphaAt(0.3) == Approx(0.4));
  CHECK(tf.opacityKnots() == std::vector<double>{-0.1, 0.7});

  SECTION("a second call is a no-op because the points are in data units now") {
    tf.resolveRange(100.0, 200.0);
    CHECK(tf.opacity.back().s == 0.7);
  }
}

TEST_CASE("resolveRange on a constant field centres the value in a unit range", "[tf]") {
  TransferFunction tf = TransferFunction::preset("default");
  tf.resolveRange(3.0, 3.0);
  CHECK(tf.opacity.front().s == 2.5);
  CHECK(tf.opacity.back().s == 3.5);
  // The default ramp's middle, and the same one ulp either side (no jump between first and last point).
  CHECK(tf.alphaAt(3.0) == Approx(0.3));
  CHECK(tf.alphaAt(std::nextafter(3.0, 0.0)) == Approx(0.3));
  CHECK(tf.alphaAt(std::nextafter(3.0, 4.0)) == Approx(0.3));
}

TEST_CASE("resolveRange leaves data-unit transfer functions alone", "[tf]") {
  TransferFunction tf = TransferFunction::fromJson(
      R"({"space": "data", "color": [[100, 0, 0, 1]], "opacity": [[100, 0], [300, 1]]})", "data.json");
  CHECK_FALSE(tf.relative);
  tf.resolveRange(0.0, 1.0);
  CHECK(tf.opacity.back().s == 300.0);
  CHECK(tf.alphaAt(200.0) == Approx(0.5));
}

TEST_CASE("The project's format reads name, space, dt and background", "[tf][json]") {
  const TransferFunction tf = TransferFunction::fromJson(
      R"({"name": "mine", "space": "data", "comment": "for the jet", "dt": 0.05, "background": [0.1, 0.2, 0.3],
          "color": [[-1, 0, 0, 1], [2, 1, 0, 0]], "opacity": [[-1, 0], [2, 0.5]]})",
      "x/y/whatever.json");
  CHECK(tf.name == "mine");
  CHECK_FALSE(tf.relative);
  CHECK(tf.dt == 0.05);
  REQUIRE(tf.background.has_value());
  CHECK(*tf.background == glm::dvec3(0.1, 0.2, 0.3));
  CHECK(tf.alphaAt(0.5) == Approx(0.25));

  const TransferFunction unnamed = TransferFunction::fromJson(kRamp, "x/y/whatever.json");
  CHECK(unnamed.name == "whatever");
  CHECK(unnamed.dt == 0.0);
  CHECK_FALSE(unnamed.background.has_value());
}

TEST_CASE("Every preset loads, is relative and has its documented shape", "[tf][preset]") {
  const auto names = TransferFunction::presetNames();
  CHECK(names == std::vector<std::string>{"default", "grayscale", "pressure", "spike", "step"});
  for (const auto& name : names) {
    const TransferFunction tf = TransferFunction::preset(name);
    CHECK(tf.name == name);
    CHECK(tf.relative);
    CHECK_FALSE(tf.color.empty());
    CHECK_FALSE(tf.opacity.empty());
    // load() accepts the preset name too.
    CHECK(TransferFunction::load(name).opacity.size() == tf.opacity.size());
  }
  const TransferFunction def = TransferFunction::preset("default");
  CHECK(def.alphaAt(0.0) == 0.0);
  CHECK(def.alphaAt(0.5) == Approx(0.3));
  CHECK(def.alphaAt(1.0) == Approx(0.6));
  // Cool to warm: blue at the bottom, red at the top, nearly neutral grey in the middle.
  CHECK(def.colorAt(0.0).b > def.colorAt(0.0).r);
  CHECK(def.colorAt(1.0).r > def.colorAt(1.0).b);
  const glm::dvec3 mid = def.colorAt(0.5);
  CHECK(std::fabs(mid.r - mid.b) < 0.03);

  const TransferFunction gray = TransferFunction::preset("grayscale");
  CHECK(gray.colorAt(0.25) == glm::dvec3(0.25));

  const TransferFunction pressure = TransferFunction::preset("pressure");
  CHECK(pressure.alphaAt(0.3) == 0.0);
  CHECK(pressure.alphaAt(0.95) > 0.5);

  const TransferFunction spike = TransferFunction::preset("spike");
  CHECK(spike.alphaAt(0.5) == Approx(0.8));
  CHECK(spike.alphaAt(0.44) == 0.0);
  CHECK(spike.alphaAt(0.56) == 0.0);
}

TEST_CASE("An unknown preset or missing file lists the presets", "[tf][preset]") {
  CHECK_THROWS_WITH(TransferFunction::preset("fancy"), Contains("fancy") && Contains("grayscale"));
  CHECK_THROWS_WITH(TransferFunction::load("no/such/file.json"),
                    Contains("no/such/file.json") && Contains("presets: default"));
}

TEST_CASE("Validation errors name the file and the key and say what was expected and found", "[tf][json]") {
  SECTION("unknown key, with the valid keys") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacty": [[0,0]]})");
    CHECK_THAT(e, Contains("tf.json") && Contains("key 'opacty'") && Contains("unknown key") &&
                      Contains("\"opacity\""));
  }
  SECTION("wrong type for the colour list") {
    const std::string e = errorFor(R"({"color": "red", "opacity": [[0,0]]})");
    CHECK_THAT(
        e, Contains("tf.json: key 'color'") && Contains("expected a list") && Contains("a string \"red\""));
  }
  SECTION("invalid space, with the valid choices") {
    const std::string e = errorFor(R"({"space": "absolute", "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'space'") && Contains("\"relative\" or \"data\"") && Contains("absolute"));
  }
  SECTION("unsorted opacity points") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": [[0,0], [0.6,0.1], [0.4,0.2]]})");
    CHECK_THAT(e, Contains("key 'opacity[2]'") && Contains("sorted") && Contains("0.4") && Contains("0.6"));
  }
  SECTION("unsorted colour points") {
    const std::string e = errorFor(R"({"color": [[0.5,0,0,0], [0.2,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'color[1]'") && Contains("sorted"));
  }
  SECTION("alpha outside [0, 1]") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": [[0,0], [1,1.5]]})");
    CHECK_THAT(e, Contains("key 'opacity[1]'") && Contains("[0, 1]") && Contains("1.5"));
  }
  SECTION("colour component outside [0, 1]") {
    const std::string e = errorFor(R"({"color": [[0,0,-0.2,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'color[0]'") && Contains("colour component") && Contains("-0.2"));
  }
  SECTION("empty list") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": []})");
    CHECK_THAT(e, Contains("key 'opacity'") && Contains("at least one point") && Contains("empty"));
  }
  SECTION("missing list") {
    const std::string e = errorFor(R"({"opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'color'") && Contains("missing"));
  }
  SECTION("point of the wrong shape") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": [[0.5]]})");
    CHECK_THAT(e, Contains("key 'opacity[0]'") && Contains("[s, alpha]") && Contains("an array of 1"));
  }
  SECTION("a number that is a string") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": [["0",0]]})");
    CHECK_THAT(e, Contains("key 'opacity[0]'") && Contains("a number") && Contains("a string"));
  }
  SECTION("three points at one value") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0]], "opacity": [[0.5,0], [0.5,1], [0.5,0.3]]})");
    CHECK_THAT(e, Contains("key 'opacity[2]'") && Contains("at most two"));
  }
  SECTION("relative point outside [0, 1]") {
    const std::string e = errorFor(R"({"color": [[0,0,0,0], [1.5,1,1,1]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'color[1]'") && Contains("relative") && Contains("1.5") &&
                      Contains("\"space\": \"data\""));
  }
  SECTION("non-positive dt") {
    const std::string e = errorFor(R"({"dt": -1, "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'dt'") && Contains("positive") && Contains("-1"));
  }
  SECTION("dt of the wrong type") {
    const std::string e = errorFor(R"({"dt": "small", "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'dt'") && Contains("a number") && Contains("small"));
  }
  SECTION("overflowing number") {
    const std::string e = errorFor(R"({"dt": 1e999, "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("tf.json") && Contains("overflow") && Contains("1e999"));
  }
  SECTION("background of the wrong length") {
    const std::string e = errorFor(R"({"background": [1, 1], "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'background'") && Contains("[r, g, b]"));
  }
  SECTION("name of the wrong type") {
    const std::string e = errorFor(R"({"name": 3, "color": [[0,0,0,0]], "opacity": [[0,0]]})");
    CHECK_THAT(e, Contains("key 'name'") && Contains("a string") && Contains("a number 3"));
  }
  SECTION("top level that is not an object") {
    const std::string e = errorFor(R"("hello")");
    CHECK_THAT(e, Contains("tf.json") && Contains("expected a transfer function object"));
  }
  SECTION("a colour-map name on a file of our own format") {
    const std::string e = errorFor(kRamp, "tf.json#Viridis");
    CHECK_THAT(e, Contains("tf.json") && Contains("Viridis") && Contains("ParaView"));
  }
}

TEST_CASE("JSON syntax errors report the line and column", "[tf][json]") {
  const std::string text = "{\n  \"color\": [[0, 0, 0, 0]],\n  \"opacity\": [[0, 0]]\n  \"dt\": 1\n}\n";
  const std::string e = errorFor(text);
  // nlohmann reports the end of the offending token: the closing quote of "dt".
  CHECK_THAT(e, Contains("tf.json:4:") && Contains("column 6") && Contains("invalid JSON") &&
                    Contains("expected '}'"));

  const std::string empty = errorFor("");
  CHECK_THAT(empty, Contains("tf.json:1:") && Contains("invalid JSON"));
}

namespace {
const char* const kParaView = R"([
  {
    "Creator": "Generated by a test",
    "ColorSpace": "RGB",
    "Name": "Ramp",
    "NanColor": [1, 1, 0],
    "RGBPoints": [0, 0, 0, 1,  0.5, 0, 1, 0,  1, 1, 0, 0],
    "Points": [0, 0, 0.5, 0,  1, 1, 0.5, 0]
  },
  {
    "ColorSpace": "RGB",
    "Name": "Pressure Pa",
    "RGBPoints": [90000, 0, 0, 0,  110000, 1, 1, 1]
  }
])";
}  // namespace

TEST_CASE("A ParaView colour map spanning [0, 1] is read as a relative map", "[tf][paraview]") {
  const TransferFunction tf = TransferFunction::fromJson(kParaView, "maps.json");
  CHECK(tf.name == "Ramp");
  CHECK(tf.relative);
  CHECK(tf.colorAt(0.5) == glm::dvec3(0, 1, 0));
  CHECK(tf.colorAt(0.25).g == Approx(0.5));
  CHECK(tf.colorAt(0.25).b == Approx(0.5));
  CHECK(tf.alphaAt(0.5) == Approx(0.5));
  CHECK(tf.alphaAt(1.0) == 1.0);
}

TEST_CASE("A single ParaView preset object is read like a one-entry array", "[tf][paraview]") {
  const TransferFunction tf = TransferFunction::fromJson(
      R"({"Name": "One", "RGBPoints": [0, 0, 0, 0,  1, 1, 1, 1]})", "one.json#One");
  CHECK(tf.name == "One");
  CHECK(tf.relative);
  CHECK(tf.colorAt(0.5) == glm::dvec3(0.5));
}

TEST_CASE("A ParaView map in data units without opacity gets a usable ramp", "[tf][paraview]") {
  const TransferFunction tf = TransferFunction::fromJson(kParaView, "maps.json#Pressure Pa");
  CHECK(tf.name == "Pressure Pa");
  CHECK_FALSE(tf.relative);
  CHECK(tf.alphaAt(90000) == 0.0);
  CHECK(tf.alphaAt(110000) == Approx(0.6));
  CHECK(tf.alphaAt(100000) == Approx(0.3));
  CHECK(tf.colorAt(100000).r == Approx(0.5));
}

TEST_CASE("A ParaView entry name that is not in the file is an error listing the names", "[tf][paraview]") {
  const std::string e = errorFor(kParaView, "maps.json#Viridis");
  CHECK_THAT(
      e, Contains("maps.json") && Contains("Viridis") && Contains("\"Ramp\"") && Contains("\"Pressure Pa\""));
}

TEST_CASE("load() reads ParaView files from disk and selects entries with #Name", "[tf][paraview]") {
  const std::string path = writeTemp("maps.json", kParaView);
  CHECK(TransferFunction::load(path).name == "Ramp");
  CHECK(TransferFunction::load(path + "#Pressure Pa").name == "Pressure Pa");
}

TEST_CASE("ParaView's diverging colour space is followed, not blended in RGB", "[tf][paraview]") {
  const TransferFunction tf = TransferFunction::fromJson(
      R"([{"Name": "Cool to Warm", "ColorSpace": "Diverging",
           "RGBPoints": [0, 0.231373, 0.298039, 0.752941, 1, 0.705882, 0.0156863, 0.14902]}])",
      "cw.json");
  // Moreland's cool-to-warm map passes through a light grey near 0.865 (ParaView's own 3-point
  // version of the map); an RGB blend of the ends would give (0.47, 0.16, 0.45).
  const glm::dvec3 mid = tf.colorAt(0.5);
  CHECK(mid.r == Approx(0.865).margin(0.02));
  CHECK(mid.g == Approx(0.865).margin(0.02));
  CHECK(mid.b == Approx(0.865).margin(0.02));
  // End points survive exactly.
  CHECK(tf.colorAt(0.0) == glm::dvec3(0.231373, 0.298039, 0.752941));
  // The piecewise-linear approximation stays within a quarter of an 8-bit step of the exact path
  // everywhere, including the sharp turn at the white midpoint.
  const glm::dvec3 cool(0.231373, 0.298039, 0.752941), warm(0.705882, 0.0156863, 0.14902);
  double worst = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    const double s = i / 2000.0;
    const glm::dvec3 exact = tessera::interpolateColor(tessera::ColorSpace::Diverging, cool, warm, s);
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(tf.colorAt(s)[c] - exact[c]));
  }
  CHECK(worst < 0.5 / 255.0);
}

TEST_CASE("ParaView's Step colour space gives each interval its right-hand colour", "[tf][paraview]") {
  const TransferFunction tf = TransferFunction::fromJson(
      R"([{"Name": "s", "ColorSpace": "Step", "RGBPoints": [0, 1, 0, 0,  1, 0, 0, 1]}])", "step.json");
  CHECK(tf.colorAt(0.5) == glm::dvec3(0, 0, 1));
  CHECK(tf.colorAt(-1.0) == glm::dvec3(1, 0, 0));
}

TEST_CASE("ParaView opacity midpoint and sharpness shape the segment", "[tf][paraview]") {
  SECTION("sharpness 1 is a step at the midpoint") {
    const TransferFunction tf = TransferFunction::fromJson(
        R"([{"Name": "s", "RGBPoints": [0, 1, 1, 1, 10, 1, 1, 1], "Points": [0, 0, 0.3, 1,  10, 1, 0.5, 0]}])",
        "o.json");
    CHECK(tf.alphaAt(2.9) == 0.0);
    CHECK(tf.alphaAt(3.0) == 1.0);
  }
  SECTION("sharpness 0 with the midpoint moved is two linear pieces meeting at half height") {
    const TransferFunction tf = TransferFunction::fromJson(
        R"([{"Name": "s", "RGBPoints": [0, 1, 1, 1, 10, 1, 1, 1], "Points": [0, 0, 0.2, 0,  10, 1, 0.5, 0]}])",
        "o.json");
    CHECK(tf.alphaAt(2.0) == Approx(0.5));
    CHECK(tf.alphaAt(1.0) == Approx(0.25));
    CHECK(tf.alphaAt(6.0) == Approx(0.75));
  }
  SECTION("intermediate sharpness stays within the end values and is monotonic") {
    const TransferFunction tf = TransferFunction::fromJson(
        R"([{"Name": "s", "RGBPoints": [0, 1, 1, 1, 1, 1, 1, 1], "Points": [0, 0.1, 0.5, 0.5,  1, 0.9, 0.5, 0]}])",
        "o.json");
    double previous = 0.0;
    for (int i = 0; i <= 100; ++i) {
      const double a = tf.alphaAt(i / 100.0);
      CHECK(a >= previous);
      CHECK(a >= 0.1);
      CHECK(a <= 0.9);
      previous = a;
    }
    CHECK(tf.alphaAt(0.5) == Approx(0.5));
  }
}

TEST_CASE("ParaView validation errors name the entry and the element", "[tf][paraview]") {
  SECTION("RGBPoints not a multiple of four") {
    const std::string e = errorFor(R"([{"Name": "x", "RGBPoints": [0, 0, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("pv.json") && Contains("key '[0].RGBPoints'") && Contains("multiple of 4") &&
                      Contains("found 3 numbers"));
  }
  SECTION("colour component out of range") {
    const std::string e = errorFor(R"([{"Name": "x", "RGBPoints": [0, 0, 0, 0,  1, 0, 2, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("key '[0].RGBPoints[6]'") && Contains("[0, 1]") && Contains("2"));
  }
  SECTION("opacity out of range") {
    const std::string e =
        errorFor(R"([{"Name": "x", "RGBPoints": [0, 0, 0, 0], "Points": [0, 1.2, 0.5, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("key '[0].Points[1]'") && Contains("opacity") && Contains("1.2"));
  }
  SECTION("unknown colour space, with the valid choices") {
    const std::string e =
        errorFor(R"([{"Name": "x", "ColorSpace": "XYZ", "RGBPoints": [0, 0, 0, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("key '[0].ColorSpace'") && Contains("\"Diverging\"") && Contains("XYZ"));
  }
  SECTION("categorical maps") {
    const std::string e = errorFor(R"([{"Name": "x", "IndexedColors": [1, 0, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("key '[0].RGBPoints'") && Contains("IndexedColors"));
  }
  SECTION("log scale") {
    const std::string e =
        errorFor(R"([{"Name": "x", "UseLogScale": true, "RGBPoints": [1, 0, 0, 0]}])", "pv.json");
    CHECK_THAT(e, Contains("key '[0].UseLogScale'") && Contains("log-scale"));
  }
  SECTION("entry that is not an object") {
    const std::string e = errorFor(R"([{"Name": "x", "RGBPoints": [0, 0, 0, 0]}, 5])", "pv.json#y");
    CHECK_THAT(e, Contains("key '[1]'") && Contains("a number 5"));
  }
  SECTION("a single preset object whose name has the wrong type") {
    const std::string e = errorFor(R"({"Name": 7, "RGBPoints": [0, 0, 0, 0]})", "pv.json");
    CHECK_THAT(e, Contains("key 'Name'") && Contains("a string") && Contains("a number 7"));
  }
  SECTION("empty array") {
    const std::string e = errorFor("[]", "pv.json");
    CHECK_THAT(e, Contains("pv.json") && Contains("empty array"));
  }
}

TEST_CASE("The example transfer functions in examples/tf all load", "[tf][examples]") {
  for (const char* name : {"default", "pressure", "velocity", "spike", "ramp-opaque", "paraview-coolwarm"}) {
    INFO(name);
    const TransferFunction tf =
        TransferFunction::load(tessera::test::sourcePath(std::string("examples/tf/") + name + ".json"));
    CHECK(tf.relative);
    CHECK(tf.opacity.size() >= 2);
  }
  const TransferFunction def = TransferFunction::load(tessera::test::sourcePath("examples/tf/default.json"));
  const TransferFunction preset = TransferFunction::preset("default");
  CHECK(def.alphaAt(0.5) == Approx(preset.alphaAt(0.5)));
  for (double s : {0.1, 0.3, 0.5, 0.77}) {
    for (int c = 0; c < 3; ++c) CHECK(def.colorAt(s)[c] == Approx(preset.colorAt(s)[c]).margin(1e-5));
  }
  const TransferFunction pv =
      TransferFunction::load(tessera::test::sourcePath("examples/tf/paraview-coolwarm.json"));
  CHECK(pv.name == "Cool to Warm");
}

TEST_CASE("Lab and HSV conversions round-trip", "[tf][color]") {
  for (const glm::dvec3 c : {glm::dvec3(0.2, 0.5, 0.9), glm::dvec3(1, 0, 0), glm::dvec3(0.5, 0.5, 0.5)}) {
    const glm::dvec3 lab_back = tessera::labToRgb(tessera::rgbToLab(c));
    const glm::dvec3 hsv_back = tessera::hsvToRgb(tessera::rgbToHsv(c));
    for (int i = 0; i < 3; ++i) {
      CHECK(lab_back[i] == Approx(c[i]).margin(1e-5));  // the sRGB matrices have 7 digits
      CHECK(hsv_back[i] == Approx(c[i]).margin(1e-12));
    }
  }
  // White is L = 100, a = b = 0.
  const glm::dvec3 white = tessera::rgbToLab(glm::dvec3(1.0));
  CHECK(white.x == Approx(100.0).margin(1e-3));
  CHECK(white.y == Approx(0.0).margin(1e-3));
}
