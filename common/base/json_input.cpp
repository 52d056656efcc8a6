#include "common/base/json_input.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "common/base/error.h"

namespace tessera {

std::string readTextFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(FileLoc{path, -1, -1, ""}, "cannot open the " + what);
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(FileLoc{path, -1, -1, ""}, "cannot read the " + what);
  return ss.str();
}

void throwJsonSyntaxError(const nlohmann::json::exception& e, std::string_view text,
                          const std::string& source) {
  std::string detail = e.what();
  // Drop nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: " prefix.
  if (auto p = detail.find("parse error"); p != std::string::npos) {
    if (auto colon = detail.find(": ", p); colon != std::string::npos) detail = detail.substr(colon + 2);
  } else if (auto q = detail.find("] "); q != std::string::npos) {
    detail = detail.substr(q + 2);
  }
  const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&e);
  if (!parse) throw InputError(FileLoc{source, -1, -1, ""}, "invalid JSON: " + detail);  // e.g. 1e999
  // nlohmann counts the bytes read; the offending character is the last one.
  const size_t bad = parse->byte == 0 ? 0 : std::min<size_t>(parse->byte - 1, text.size());
  const int64_t line = 1 + std::count(text.begin(), text.begin() + int64_t(bad), '\n');
  const size_t line_start = text.rfind('\n', bad == 0 ? 0 : bad - 1);
  const size_t column = line_start == std::string_view::npos || bad == 0 ? bad + 1 : bad - line_start;
  throw InputError(FileLoc{source, line, int64_t(bad), ""},
                   "invalid JSON at column " + std::to_string(column) + ": " + detail);
}

nlohmann::json parseJsonText(std::string_view text, const std::string& source) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    throwJsonSyntaxError(e, text, source);
  }
}

}  // namespace tessera
