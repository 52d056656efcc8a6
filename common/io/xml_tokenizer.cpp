#include "common/io/xml_tokenizer.h"

#include <cstring>

#include "common/io/reader_support.h"

namespace tessera::reader {
namespace {

bool isXmlSpace(char c) {
  return c == ' ' || c == '\n' || c == '\r' || c == '\t';
}
bool isNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.' || c == ':';
}

std::string decodeEntities(std::string_view v) {
  std::string s;
  s.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] != '&') {
      s += v[i];
      continue;
    }
    const size_t semi = v.find(';', i);
    const std::string_view ent =
        semi == std::string_view::npos ? std::string_view() : v.substr(i + 1, semi - i - 1);
    if (ent == "amp")
      s += '&';
    else if (ent == "lt")
      s += '<';
    else if (ent == "gt")
      s += '>';
    else if (ent == "quot")
      s += '"';
    else if (ent == "apos")
      s += '\'';
    else {
      s += '&';  // not an entity we know: keep the text as written
      continue;
    }
    i = semi;
  }
  return s;
}

}  // namespace

const std::string* XmlTag::attribute(std::string_view key) const {
  for (const auto& [k, v] : attributes)
    if (k == key) return &v;
  return nullptr;
}

FileLoc XmlTokenizer::locAt(size_t offset) const {
  FileLoc loc = fileLoc(path_);
  loc.line = lineOf(text_, offset);
  return loc;
}

void XmlTokenizer::fail(size_t offset, const std::string& message) const {
  throw InputError(locAt(offset), message);
}

bool XmlTokenizer::next(XmlTag& tag, std::string_view& between) {
  for (;;) {
    const size_t start = pos_;
    const void* lt = std::memchr(text_.data() + pos_, '<', text_.size() - pos_);
    if (!lt) {
      between = text_.substr(start);
      pos_ = text_.size();
      return false;
    }
    const size_t b = size_t(static_cast<const char*>(lt) - text_.data());
    between = text_.substr(start, b - start);
    const std::string_view rest = text_.substr(b);
    if (rest.starts_with("<!--")) {
      const size_t e = rest.find("-->");
      if (e == std::string_view::npos) fail(b, "unterminated XML comment");
      pos_ = b + e + 3;
      continue;
    }
    if (rest.starts_with("<?") || rest.starts_with("<!")) {
      const size_t e = rest.find('>');
      if (e == std::string_view::npos) fail(b, "unterminated XML declaration");
      pos_ = b + e + 1;
      continue;
    }
    tag = XmlTag{};
    tag.begin = b;
    size_t i = b + 1;
    if (i < text_.size() && text_[i] == '/') {
      tag.end_tag = true;
      ++i;
    }
    const size_t name_begin = i;
    while (i < text_.size() && isNameChar(text_[i])) ++i;
    if (i == name_begin) fail(b, "expected an element name after '<'");
    tag.name = std::string(text_.substr(name_begin, i - name_begin));
    for (;;) {
      while (i < text_.size() && isXmlSpace(text_[i])) ++i;
      if (i >= text_.size()) fail(b, "unterminated tag <" + tag.name + ">");
      const char c = text_[i];
      if (c == '>') {
        ++i;
        break;
      }
      if (c == '/' && i + 1 < text_.size() && text_[i + 1] == '>' && !tag.end_tag) {
        tag.self_closing = true;
        i += 2;
        break;
      }
      if (tag.end_tag) fail(i, "unexpected '" + std::string(1, c) + "' in the end tag </" + tag.name + ">");
      const size_t key_begin = i;
      while (i < text_.size() && isNameChar(text_[i])) ++i;
      if (i == key_begin)
        fail(i, "unexpected character '" + std::string(1, c) + "' in the tag <" + tag.name + ">");
      std::string key(text_.substr(key_begin, i - key_begin));
      while (i < text_.size() && isXmlSpace(text_[i])) ++i;
      if (i >= text_.size() || text_[i] != '=')
        fail(i, "expected '=' after the attribute " + key + " of <" + tag.name + ">");
      ++i;
      while (i < text_.size() && isXmlSpace(text_[i])) ++i;
      if (i >= text_.size() || (text_[i] != '"' && text_[i] != '\''))
        fail(i, "expected a quoted value for the attribute " + key + " of <" + tag.name + ">");
      const char quote = text_[i++];
      const size_t value_end = text_.find(quote, i);
      if (value_end == std::string_view::npos)
        fail(i, "unterminated value of the attribute " + key + " of <" + tag.name + ">");
      tag.attributes.emplace_back(std::move(key), decodeEntities(text_.substr(i, value_end - i)));
      i = value_end + 1;
    }
    tag.end = i;
    pos_ = i;
    return true;
  }
}

}  // namespace tessera::reader
