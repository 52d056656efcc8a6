// A pull tokenizer for the XML subset VTK writes (.vtu, .pvtu): elements with attributes, the text
// between them, comments and the <?xml ...?> declaration. No DTDs, namespaces or CDATA. Text is not
// copied: callers get views into the file, so megabytes of inline array data cost nothing to skip.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/base/error.h"

namespace tessera::reader {

struct XmlTag {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;  // entity references decoded
  bool end_tag = false;                                         // </name>
  bool self_closing = false;                                    // <name ... />
  size_t begin = 0;                                             // offset of '<'
  size_t end = 0;                                               // offset just past '>'

  const std::string* attribute(std::string_view key) const;
};

class XmlTokenizer {
 public:
  XmlTokenizer(std::string_view text, std::string path) : text_(text), path_(std::move(path)) {}

  // Reads the next tag. `between` is set to the text from the end of the previous tag to this one.
  // Returns false at the end of the text (`between` then holds the trailing text).
  bool next(XmlTag& tag, std::string_view& between);
  size_t position() const { return pos_; }

  FileLoc locAt(size_t offset) const;  // file and line
  [[noreturn]] void fail(size_t offset, const std::string& message) const;

 private:
  std::string_view text_;
  std::string path_;
  size_t pos_ = 0;
};

}  // namespace tessera::reader
