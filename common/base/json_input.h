// Reading JSON inputs (transfer functions, cameras, wall configurations, partition maps) with errors
// that name the file and the line and column of a syntax error.
#pragma once

#include <string>
#include <string_view>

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

}  // namespace tessera
