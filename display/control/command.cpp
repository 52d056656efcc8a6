// The control channel's command language (command.h): words, numbers and the rules of each command.
#include "display/control/command.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <span>
#include <vector>

#include <glm/geometric.hpp>

#include "common/scene/scene.h"

namespace tessera::control {
namespace {

// Every form, in the order help lists them. Errors quote these so the reply shows what to type.
constexpr std::string_view kCameraForms[] = {"camera azimuth DEG",
                                             "camera elevation DEG",
                                             "camera zoom F",
                                             "camera orbit DEG",
                                             "camera tilt DEG",
                                             "camera reset",
                                             "camera set eye X Y Z center X Y Z up X Y Z fovy F"};
constexpr std::string_view kOtherForms[] = {
    "field NAME", "tf NAME_OR_FILE", "quality L R", "snapshot PATH", "stats", "play PATH", "stop",
    "quit",       "token VALUE",     "help"};
constexpr std::string_view kCommandWords =
    "camera, field, tf, quality, snapshot, stats, play, stop, quit, token, help";

// A word of the client's line inside an error reply: quoted, shortened, and with anything that is not
// printable ASCII escaped, so the reply stays one readable line whatever the client sent.
std::string quoted(std::string_view word) {
  constexpr size_t kMaxShown = 40;
  std::string out = "'";
  for (size_t i = 0; i < word.size() && i < kMaxShown; ++i) {
    const auto c = static_cast<unsigned char>(word[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += char(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  if (word.size() > kMaxShown) out += "...";
  return out + "'";
}

std::string number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// from_chars rejects a leading '+'; an operator typing "camera orbit +10" means 10.
std::string_view withoutPlus(std::string_view word) {
  if (word.size() > 1 && word[0] == '+' && word[1] != '+' && word[1] != '-') return word.substr(1);
  return word;
}

// The whole word as a finite double, else nothing (trailing junk, NaN, Inf, out of range).
std::optional<double> parseFinite(std::string_view word) {
  word = withoutPlus(word);
  double v = 0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
  if (ec != std::errc() || end != word.data() + word.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long long> parseInteger(std::string_view word) {
  word = withoutPlus(word);
  long long v = 0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
  if (ec != std::errc() || end != word.data() + word.size()) return std::nullopt;
  return v;
}

// Thrown inside the parser only; parseLine turns it into a ParseError.
struct Malformed {
  std::string message;
};

// Checks the argument count of a command whose form is `form` (e.g. "camera zoom F").
void expectArgs(std::span<const std::string_view> args, size_t count, std::string_view name,
                std::string_view form) {
  if (args.size() == count) return;
  throw Malformed{"'" + std::string(name) + "' expects " + std::to_string(count) +
                  (count == 1 ? " argument" : " arguments") + " (" + std::string(form) + "), found " +
                  std::to_string(args.size())};
}

double finiteArg(std::string_view word, std::string_view name, std::string_view what) {
  if (const auto v = parseFinite(word)) return *v;
  throw Malformed{"'" + std::string(name) + "' expects " + std::string(what) +
                  " to be a finite number, found " + quoted(word)};
}

long long integerArg(std::string_view word, std::string_view name, std::string_view what, long long lo,
                     long long hi) {
  const auto v = parseInteger(word);
  if (!v || *v < lo || *v > hi)
    throw Malformed{"'" + std::string(name) + "' expects " + std::string(what) + " to be an integer in [" +
                    std::to_string(lo) + ", " + std::to_string(hi) + "], found " + quoted(word)};
  return *v;
}

std::string cameraFormsText() {
  std::string s;
  for (const std::string_view form : kCameraForms) s += (s.empty() ? "" : " | ") + std::string(form);
  return s;
}

// The largest component's magnitude, to compare directions without overflow or underflow.
double maxAbs(const glm::dvec3& v) {
  return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

Command parseCameraSet(std::span<const std::string_view> args) {
  constexpr std::string_view kName = "camera set";
  constexpr std::string_view kForm = "camera set eye X Y Z center X Y Z up X Y Z fovy F";
  expectArgs(args, 14, kName, kForm);
  // The four groups in any order, each once: "camera set fovy 40 eye ..." reads as well.
  struct Group {
    std::string_view keyword;
    size_t count;
    double values[3];
    bool seen;
  };
  Group groups[] = {
      {"eye", 3, {}, false}, {"center", 3, {}, false}, {"up", 3, {}, false}, {"fovy", 1, {}, false}};
  size_t i = 0;
  while (i < args.size()) {
    Group* group = nullptr;
    for (Group& g : groups)
      if (args[i] == g.keyword) group = &g;
    if (!group)
      throw Malformed{"'camera set' expects a keyword (eye, center, up or fovy) at argument " +
                      std::to_string(i + 1) + ", found " + quoted(args[i]) + "; the form is " +
                      std::string(kForm)};
    if (group->seen) throw Malformed{"'camera set' was given '" + std::string(group->keyword) + "' twice"};
    group->seen = true;
    if (i + group->count >= args.size())
      throw Malformed{"'camera set' expects " + std::to_string(group->count) + " numbers after '" +
                      std::string(group->keyword) + "'; the form is " + std::string(kForm)};
    for (size_t k = 0; k < group->count; ++k)
      group->values[k] = finiteArg(args[i + 1 + k], kName, std::string(group->keyword) + "'s numbers");
    i += 1 + group->count;
  }
  // 14 words in groups of 4, 4, 4 and 2 with no keyword twice means all four were given.
  CameraSet c;
  c.eye = {groups[0].values[0], groups[0].values[1], groups[0].values[2]};
  c.center = {groups[1].values[0], groups[1].values[1], groups[1].values[2]};
  c.up = {groups[2].values[0], groups[2].values[1], groups[2].values[2]};
  c.fovy_deg = groups[3].values[0];

  const glm::dvec3 view = c.center - c.eye;
  if (view == glm::dvec3(0)) throw Malformed{"'camera set' needs eye and center at different points"};
  if (!std::isfinite(view.x) || !std::isfinite(view.y) || !std::isfinite(view.z))
    throw Malformed{"'camera set' has eye and center too far apart to represent their distance"};
  if (c.up == glm::dvec3(0)) throw Malformed{"'camera set' needs a non-zero up vector"};
  // The sine of the angle between up and the view direction, on rescaled vectors so that huge or tiny
  // components cannot overflow; below 1e-9 the camera's basis would be meaningless.
  const glm::dvec3 d = glm::normalize(view / maxAbs(view));
  const glm::dvec3 u = glm::normalize(c.up / maxAbs(c.up));
  if (glm::length(glm::cross(d, u)) < 1e-9)
    throw Malformed{
        "'camera set' needs an up vector that is not parallel to the view direction (center - eye)"};
  if (!(c.fovy_deg > 0 && c.fovy_deg < 180))
    throw Malformed{"'camera set' expects fovy in degrees with 0 < fovy < 180, found " + number(c.fovy_deg)};
  return c;
}

Command parseCamera(std::span<const std::string_view> args) {
  if (args.empty()) throw Malformed{"'camera' needs a subcommand: " + cameraFormsText()};
  const std::string_view sub = args[0];
  const auto rest = args.subspan(1);
  const auto angle = [&](std::string_view name) {
    expectArgs(rest, 1, name, std::string(name) + " DEG");
    return finiteArg(rest[0], name, "DEG");
  };
  if (sub == "azimuth") return CameraAzimuth{angle("camera azimuth")};
  if (sub == "elevation") return CameraElevation{angle("camera elevation")};
  if (sub == "orbit") return CameraOrbit{angle("camera orbit")};
  if (sub == "tilt") return CameraTilt{angle("camera tilt")};
  if (sub == "zoom") {
    expectArgs(rest, 1, "camera zoom", "camera zoom F");
    const double f = finiteArg(rest[0], "camera zoom", "F");
    if (!(f > 0)) throw Malformed{"'camera zoom' expects F > 0 (> 1 moves closer), found " + quoted(rest[0])};
    return CameraZoom{f};
  }
  if (sub == "reset") {
    expectArgs(rest, 0, "camera reset", "camera reset");
    return CameraReset{};
  }
  if (sub == "set") return parseCameraSet(rest);
  throw Malformed{"unknown camera command " + quoted(sub) + "; expected " + cameraFormsText()};
}

// A command of one word argument (a name or a path).
std::string oneWord(std::span<const std::string_view> args, std::string_view name, std::string_view form) {
  expectArgs(args, 1, name, form);
  return std::string(args[0]);
}

ParsedLine parseWords(std::span<const std::string_view> words) {
  const std::string_view cmd = words[0];
  const auto args = words.subspan(1);
  if (cmd == "camera") return parseCamera(args);
  if (cmd == "field") return Command{SetField{oneWord(args, "field", "field NAME")}};
  if (cmd == "tf") return Command{SetTransferFunction{oneWord(args, "tf", "tf NAME_OR_FILE")}};
  if (cmd == "snapshot") return Command{Snapshot{oneWord(args, "snapshot", "snapshot PATH")}};
  if (cmd == "play") return Command{Play{oneWord(args, "play", "play PATH")}};
  if (cmd == "token") return Authenticate{oneWord(args, "token", "token VALUE")};
  if (cmd == "quality") {
    expectArgs(args, 2, "quality", "quality L R");
    const long long level = integerArg(args[0], "quality", "L", 1, kMaxLevel);
    const long long reps = integerArg(args[1], "quality", "R", 1, kMaxRepetitions);
    const auto samples = static_cast<uint64_t>(level * level * reps);
    if (samples > kMaxSamplesPerPixel)
      throw Malformed{"'quality " + std::to_string(level) + " " + std::to_string(reps) + "' averages " +
                      std::to_string(samples) + " samples per pixel (L*L*R); at most " +
                      std::to_string(kMaxSamplesPerPixel) + " are supported"};
    return Command{SetQuality{int(level), int(reps)}};
  }
  const auto bare = [&](std::string_view name, auto value) -> ParsedLine {
    expectArgs(args, 0, name, name);
    return value;
  };
  if (cmd == "stats") return bare("stats", Command{Stats{}});
  if (cmd == "stop") return bare("stop", Command{Stop{}});
  if (cmd == "quit") return bare("quit", Command{Quit{}});
  if (cmd == "help") return bare("help", Help{});
  throw Malformed{"unknown command " + quoted(cmd) + "; commands: " + std::string(kCommandWords) +
                  " ('help' shows their forms)"};
}

}  // namespace

Camera CameraSet::camera() const {
  Camera c;
  c.eye = eye;
  c.center = center;
  c.up = up;
  c.fovy_deg = fovy_deg;
  return c;
}

ParsedLine parseLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > kMaxLineBytes)
    return ParseError{"line too long (limit " + std::to_string(kMaxLineBytes) + " bytes)"};
  // Commands are text: a control byte (NUL, escape, a stray '\r') means junk or a confused client, and
  // would make the echo in an error reply unreadable.
  for (size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      return ParseError{"the line contains the control byte " + std::string(hex) + " at byte " +
                        std::to_string(i + 1) + "; commands are text ('help' lists them)"};
    }
  }
  const std::vector<std::string_view> words = splitWords(line);
  if (words.empty()) return ParseError{"empty line; 'help' lists the commands"};
  try {
    return parseWords(words);
  } catch (const Malformed& m) {
    return ParseError{m.message};
  }
}

std::string formatCommand(const Command& command) {
  struct Formatter {
    std::string operator()(const CameraAzimuth& c) const { return "camera azimuth " + number(c.deg); }
    std::string operator()(const CameraElevation& c) const { return "camera elevation " + number(c.deg); }
    std::string operator()(const CameraZoom& c) const { return "camera zoom " + number(c.factor); }
    std::string operator()(const CameraOrbit& c) const { return "camera orbit " + number(c.deg); }
    std::string operator()(const CameraTilt& c) const { return "camera tilt " + number(c.deg); }
    std::string operator()(const CameraReset&) const { return "camera reset"; }
    std::string operator()(const CameraSet& c) const {
      const auto v = [](const glm::dvec3& p) { return number(p.x) + " " + number(p.y) + " " + number(p.z); };
      return "camera set eye " + v(c.eye) + " center " + v(c.center) + " up " + v(c.up) + " fovy " +
             number(c.fovy_deg);
    }
    std::string operator()(const SetField& c) const { return "field " + c.name; }
    std::string operator()(const SetTransferFunction& c) const { return "tf " + c.name_or_file; }
    std::string operator()(const SetQuality& c) const {
      return "quality " + std::to_string(c.level) + " " + std::to_string(c.repetitions);
    }
    std::string operator()(const Snapshot& c) const { return "snapshot " + c.path; }
    std::string operator()(const Stats&) const { return "stats"; }
    std::string operator()(const Play& c) const { return "play " + c.path; }
    std::string operator()(const Stop&) const { return "stop"; }
    std::string operator()(const Quit&) const { return "quit"; }
  };
  return std::visit(Formatter{}, command);
}

std::string helpText() {
  std::string s = "commands: ";
  bool first = true;
  for (const std::string_view form : kCameraForms) {
    s += (first ? "" : " | ") + std::string(form);
    first = false;
  }
  for (const std::string_view form : kOtherForms) s += " | " + std::string(form);
  return s;
}

}  // namespace tessera::control
