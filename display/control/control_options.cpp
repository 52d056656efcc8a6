// --control HOST:PORT and --token-file F (control_options.h).
#include "display/control/control_options.h"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <iterator>

#include "common/base/error.h"

namespace tessera::control {
namespace {

[[noreturn]] void badEndpoint(std::string_view text, const std::string& why) {
  throw InputError("option '--control' expects HOST:PORT (e.g. 127.0.0.1:7878, [::1]:7878), found '" +
                   std::string(text) + "': " + why);
}

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

}  // namespace

ControlEndpoint parseControlEndpoint(std::string_view text) {
  ControlEndpoint e;
  std::string_view port;
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string_view::npos) badEndpoint(text, "no ']' after the IPv6 address");
    e.host = std::string(text.substr(1, close - 1));
    if (close + 1 >= text.size() || text[close + 1] != ':') badEndpoint(text, "no ':PORT' after ']'");
    port = text.substr(close + 2);
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) badEndpoint(text, "no ':PORT'");
    e.host = std::string(text.substr(0, colon));
    if (e.host.find(':') != std::string::npos) badEndpoint(text, "write an IPv6 address in brackets");
    port = text.substr(colon + 1);
  }
  if (e.host.empty()) badEndpoint(text, "no host");
  int value = -1;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value < 0 || value > 65535)
    badEndpoint(text, "the port must be an integer in [0, 65535]");
  e.port = value;
  return e;
}

std::string readTokenFile(const std::string& path) {
  const FileLoc loc{path, -1, -1, ""};
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(loc, std::string("cannot read the token file: ") + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(loc, "cannot read the token file");
  size_t begin = 0, end = text.size();
  while (begin < end && isSpace(text[begin])) ++begin;
  while (end > begin && isSpace(text[end - 1])) --end;
  const std::string token = text.substr(begin, end - begin);
  if (token.empty()) throw InputError(loc, "the token file is empty; it must hold the token, one word");
  for (const char c : token) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f)
      throw InputError(loc,
                       "the token file must hold one word of printable characters (no spaces, no lines)");
  }
  return token;
}

}  // namespace tessera::control
