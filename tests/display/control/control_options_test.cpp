// --control HOST:PORT and --token-file F as the command line gives them.
#include "display/control/control_options.h"

#include "support/catch.h"

#include <filesystem>
#include <fstream>

#include "common/base/error.h"

using namespace tessera;
using namespace tessera::control;
using Catch::Contains;

namespace {

std::string writeFile(const std::string& name, const std::string& content) {
  const auto dir = std::filesystem::path(TESSERA_BINARY_DIR) / "test-output" / "control_options";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

}  // namespace

TEST_CASE("the default endpoint is 127.0.0.1:7878") {
  CHECK(ControlEndpoint{} == ControlEndpoint{"127.0.0.1", 7878});
}

TEST_CASE("--control takes HOST:PORT, with IPv6 in brackets") {
  CHECK(parseControlEndpoint("127.0.0.1:7878") == ControlEndpoint{"127.0.0.1", 7878});
  CHECK(parseControlEndpoint("localhost:0") == ControlEndpoint{"localhost", 0});
  CHECK(parseControlEndpoint("wall-master.example.org:65535") ==
        ControlEndpoint{"wall-master.example.org", 65535});
  CHECK(parseControlEndpoint("[::1]:7878") == ControlEndpoint{"::1", 7878});
  CHECK(parseControlEndpoint("[::]:9000") == ControlEndpoint{"::", 9000});
}

TEST_CASE("a malformed --control says what it expects") {
  const auto fails = [](const char* text, const char* why) {
    INFO(text);
    CHECK_THROWS_AS(parseControlEndpoint(text), InputError);
    CHECK_THROWS_WITH(
        parseControlEndpoint(text),
        Contains("option '--control' expects HOST:PORT (e.g. 127.0.0.1:7878, [::1]:7878), found '" +
                 std::string(text) + "'") &&
            Contains(why));
  };
  fails("7878", "no ':PORT'");
  fails("127.0.0.1", "no ':PORT'");
  fails(":7878", "no host");
  fails("[]:7878", "no host");
  fails("127.0.0.1:", "[0, 65535]");
  fails("127.0.0.1:http", "[0, 65535]");
  fails("127.0.0.1:65536", "[0, 65535]");
  fails("127.0.0.1:-1", "[0, 65535]");
  fails("127.0.0.1:78 ", "[0, 65535]");
  fails("::1:7878", "IPv6 address in brackets");
  fails("[::1]7878", "no ':PORT' after ']'");
  fails("[::1", "no ']'");
}

TEST_CASE("the token file holds one word; surrounding whitespace is not part of it") {
  CHECK(readTokenFile(writeFile("plain", "s3cr3t")) == "s3cr3t");
  CHECK(readTokenFile(writeFile("newline", "s3cr3t\n")) == "s3cr3t");
  CHECK(readTokenFile(writeFile("crlf", "  s3cr3t\r\n\n")) == "s3cr3t");
  CHECK_THROWS_WITH(readTokenFile(writeFile("empty", "")), Contains("token file is empty"));
  CHECK_THROWS_WITH(readTokenFile(writeFile("blank", " \n\t\n")), Contains("token file is empty"));
  CHECK_THROWS_WITH(readTokenFile(writeFile("two", "one two\n")), Contains("one word"));
  CHECK_THROWS_WITH(readTokenFile(writeFile("lines", "one\ntwo\n")), Contains("one word"));
  CHECK_THROWS_WITH(readTokenFile(writeFile("nul", std::string("a\0b", 3))), Contains("one word"));
  const std::string missing = writeFile("plain", "x") + ".missing";
  CHECK_THROWS_WITH(readTokenFile(missing), Contains(missing) && Contains("cannot read the token file"));
}
