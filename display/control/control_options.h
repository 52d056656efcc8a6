// The command channel's two options as the command line gives them: --control HOST:PORT and
// --token-file F (docs/CONTROL.md). Parsing only; CommandServer checks what may be bound.
#pragma once

#include <string>
#include <string_view>

namespace tessera::control {

inline constexpr const char* kDefaultControlHost = "127.0.0.1";
inline constexpr int kDefaultControlPort = 7878;

struct ControlEndpoint {
  std::string host = kDefaultControlHost;
  int port = kDefaultControlPort;
  bool operator==(const ControlEndpoint&) const = default;
};

// "HOST:PORT", with an IPv6 address in brackets ("[::1]:7878"); PORT in [0, 65535] (0: any free port).
// Throws InputError naming --control and showing the expected form.
ControlEndpoint parseControlEndpoint(std::string_view text);

// The token in the file: its content without surrounding whitespace (a trailing newline is the usual
// way such files end). Throws InputError naming the file if it cannot be read, is empty, or holds more
// than one word.
std::string readTokenFile(const std::string& path);

}  // namespace tessera::control
