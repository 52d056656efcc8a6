// The command language of the control channel (docs/CONTROL.md): one line of text parsed into a typed
// command, or into an error reply that says what was expected. Pure: no sockets, no scene state.
#pragma once

#include <string>
#include <string_view>
#include <variant>

#include <glm/vec3.hpp>

#include "common/model/camera.h"

namespace tessera::control {

// Longest line accepted, without its "\n" or "\r\n" (the 4 KiB).
inline constexpr size_t kMaxLineBytes = 4096;

// The framing camera's parameters, set exactly as --azimuth, --elevation and --zoom set them.
struct CameraAzimuth {
  double deg = 0;
  bool operator==(const CameraAzimuth&) const = default;
};
struct CameraElevation {
  double deg = 0;
  bool operator==(const CameraElevation&) const = default;
};
struct CameraZoom {
  double factor = 1;  // > 0; > 1 moves closer
  bool operator==(const CameraZoom&) const = default;
};
// Turns relative to the current view: orbit about the vertical axis (adds to the azimuth), tilt up or
// down (adds to the elevation).
struct CameraOrbit {
  double deg = 0;
  bool operator==(const CameraOrbit&) const = default;
};
struct CameraTilt {
  double deg = 0;
  bool operator==(const CameraTilt&) const = default;
};
// Back to the framing camera the service started with.
struct CameraReset {
  bool operator==(const CameraReset&) const = default;
};
// A free perspective camera. The parser guarantees finite components, eye != center, up not parallel
// to the view direction and 0 < fovy < 180.
struct CameraSet {
  glm::dvec3 eye{0, 0, 1}, center{0, 0, 0}, up{0, 1, 0};
  double fovy_deg = 30;
  Camera camera() const;  // perspective, near plane derived from the scene (near_dist = 0)
  bool operator==(const CameraSet&) const = default;
};
struct SetField {
  std::string name;
  bool operator==(const SetField&) const = default;
};
// A preset name or a transfer-function file, resolved as --tf resolves it.
struct SetTransferFunction {
  std::string name_or_file;
  bool operator==(const SetTransferFunction&) const = default;
};
// Sub-pixel level and repetitions, within the scene's limits (kMaxLevel, kMaxRepetitions, and
// L^2 R <= kMaxSamplesPerPixel, common/scene/scene.h).
struct SetQuality {
  int level = 1, repetitions = 1;
  bool operator==(const SetQuality&) const = default;
};
// Write the poster once the current view has reached its requested R; the reply is "ok PATH".
struct Snapshot {
  std::string path;
  bool operator==(const Snapshot&) const = default;
};
struct Stats {
  bool operator==(const Stats&) const = default;
};
struct Play {
  std::string path;
  bool operator==(const Play&) const = default;
};
struct Stop {
  bool operator==(const Stop&) const = default;
};
struct Quit {
  bool operator==(const Quit&) const = default;
};

// What the master acts on. Every Command taken from the server gets exactly one reply.
using Command =
    std::variant<CameraAzimuth, CameraElevation, CameraZoom, CameraOrbit, CameraTilt, CameraReset, CameraSet,
                 SetField, SetTransferFunction, SetQuality, Snapshot, Stats, Play, Stop, Quit>;

// Lines the server answers itself and never passes to the master.
struct Authenticate {
  std::string token;
  bool operator==(const Authenticate&) const = default;
};
struct Help {
  bool operator==(const Help&) const = default;
};
// A line that is not a command. message is the reason, without the leading "error ".
struct ParseError {
  std::string message;
  bool operator==(const ParseError&) const = default;
};

using ParsedLine = std::variant<Command, Authenticate, Help, ParseError>;

// Parses one line (without its terminator; a trailing '\r' is ignored). Words are separated by spaces
// or tabs, so a path or name is one word without spaces. Numbers must be finite and parse completely.
// Errors name the command and its expected form, or list the commands when the first word is unknown.
ParsedLine parseLine(std::string_view line);

// The command as a line that parseLine reads back to the same command (numbers with 17 digits), for
// logs and for the master's replies.
std::string formatCommand(const Command& command);

// The one-line answer to "help" (without "ok "): every command and its form.
std::string helpText();

}  // namespace tessera::control
