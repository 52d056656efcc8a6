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

nlohmann::json parseJsonTextStrict(std::string_view text, const std::string& source) {
  using json = nlohmann::json;
  struct Level {
    explicit Level(bool is_array) : array(is_array) {}
    bool array;
    long index = -1;
    std::string key;
    std::vector<std::string> keys;
  };
  std::vector<Level> stack;
  std::string duplicate;  // path of the first duplicate key
  auto path = [&] {
    std::string p;
    // Appended piece by piece (GCC 12's -Wrestrict false positive on "literal" + std::string&&).
    for (const Level& l : stack) {
      if (l.array)
        p.append("[").append(std::to_string(std::max(l.index, 0L))).append("]");
      else
        p.append(p.empty() ? "" : ".").append(l.key);
    }
    return p;
  };
  auto element = [&] {
    if (!stack.empty() && stack.back().array) ++stack.back().index;
  };
  json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        element();
        stack.emplace_back(event == json::parse_event_t::array_start);
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case json::parse_event_t::key: {
        Level& l = stack.back();
        l.key = parsed.get<std::string>();
        if (duplicate.empty() && std::find(l.keys.begin(), l.keys.end(), l.key) != l.keys.end())
          duplicate = path();
        l.keys.push_back(l.key);
        break;
      }
      case json::parse_event_t::value:
        element();
        break;
    }
    return true;
  };
  json doc;
  try {
    doc = json::parse(text.begin(), text.end(), callback);
  } catch (const json::exception& e) {
    throwJsonSyntaxError(e, text, source);
  }
  if (!duplicate.empty())
    throw InputError(
        FileLoc{source, -1, -1, duplicate},
        "duplicate key; each key may be given once in an object (JSON parsers would silently keep one)");
  return doc;
}

std::string describeJson(const nlohmann::json& v) {
  std::string dumped = v.dump();
  if (dumped.size() > 40) dumped = dumped.substr(0, 37) + "...";
  switch (v.type()) {
    case nlohmann::json::value_t::string:
      return "the string " + dumped;
    case nlohmann::json::value_t::array:
      return "an array " + dumped;
    case nlohmann::json::value_t::object:
      return "an object " + dumped;
    default:
      return dumped;
  }
}

namespace {
size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}
}  // namespace

std::string closestName(std::string_view name, const std::vector<std::string_view>& valid) {
  std::string best;
  size_t best_d = std::max<size_t>(2, name.size() / 3) + 1;
  for (std::string_view v : valid)
    if (const size_t d = editDistance(name, v); d < best_d) best_d = d, best = std::string(v);
  return best;
}

}  // namespace tessera
