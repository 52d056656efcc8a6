// Reading JSON inputs (transfer functions, cameras, wall configurations, partition maps) with errors
// that name the file and the line and column of a syntax error.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace tessera {

// The whole file as text; InputError naming the path (and `what` it is) if it cannot be read.
std::string readTextFile(const std::string& path, const std::string& what);

// Parses JSON text; a syntax error is an InputError at `source`:line with the byte offset, the column
// and nlohmann's reason ("wall.json:2: byte 26: invalid JSON at column 25: syntax error ...").
nlohmann::json parseJsonText(std::string_view text, const std::string& source);

// The same conversion for a parse error caught elsewhere (e.g. parsing with a callback).
[[noreturn]] void throwJsonSyntaxError(const nlohmann::json::exception& e, std::string_view text,
                                       const std::string& source);

// parseJsonText that also refuses a key given twice in one object, which nlohmann::json would silently
// resolve to the last one (a block edited by copy and paste easily has two). The InputError's key is
// the duplicate's path, e.g. "keyframes[2].eye".
nlohmann::json parseJsonTextStrict(std::string_view text, const std::string& source);

// How a JSON value reads in a message of what was found: `the string "x"`, `an array [1,2]`, `3`,
// shortened to about 40 characters.
std::string describeJson(const nlohmann::json& value);

// The valid name closest to a misspelt one (Levenshtein distance at most a third of its length, at
// least 2), or empty: the "did you mean" of unknown keys and names.
std::string closestName(std::string_view name, const std::vector<std::string_view>& valid);

}  // namespace tessera
