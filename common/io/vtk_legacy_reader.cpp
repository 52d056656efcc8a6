#include "common/io/vtk_legacy_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "common/base/error.h"
#include "common/io/cell_range.h"
#include "common/io/detail/array_cursor.h"
#include "common/io/reader_support.h"

namespace tessera {
namespace {

using reader::printable;
using reader::ValueType;

// A legacy data type: a number type, or one of the kinds VTK writes that are only ever skipped.
struct LegacyType {
  enum class Kind { Number, Bit, String, Variant };
  Kind kind = Kind::Number;
  ValueType number = ValueType::Int32;
  std::string name;  // as written, for messages
};

bool isSpace(char c) {
  return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v';
}

bool equalsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

// VTK encodes spaces and other special characters in array names as %XX.
std::string decodeName(std::string_view tok) {
  std::string s;
  for (size_t i = 0; i < tok.size(); ++i) {
    if (tok[i] == '%' && i + 2 < tok.size() && std::isxdigit(static_cast<unsigned char>(tok[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(tok[i + 2]))) {
      s += char(std::stoi(std::string(tok.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      s += tok[i];
    }
  }
  return s;
}

class LegacyReader {
 public:
  LegacyReader(const std::string& path, const ReadOptions& options, bool describe)
      : file_(path, /*prefault=*/!describe && options.wholeFile()),
        p_(file_.data()),
        end_(file_.end()),
        describe_(describe),
        ranged_(!describe && !options.wholeFile()),
        first_cell_(options.first_cell),
        cell_count_(options.cell_count),
        fields_(options) {}

  void run();
  // The CELLS line's cell count; stops reading there.
  uint64_t cellCount() {
    stop_after_cells_ = true;
    run();
    return ncells_;
  }
  Partition part;
  PartitionInfo info;

 private:
  enum class Attributes { None, Point, Cell };

  reader::MappedFile file_;
  const char* p_;
  const char* end_;
  bool describe_;
  // A cell-range read: the first pass only records where the arrays are (and skips them, which costs
  // nothing in BINARY files), then readRange() streams what the range needs.
  bool ranged_;
  uint64_t first_cell_, cell_count_;
  bool stop_after_cells_ = false;
  reader::FieldSelector fields_;
  struct ArraySpan {
    size_t begin = 0, end = 0;  // file offsets of the values
    ValueType type = ValueType::Int32;
    uint64_t values = 0;
  };
  ArraySpan points_span_, classic_span_, offsets_span_, conn_span_, types_span_;
  bool classic_cells_ = true;
  struct FieldSpan {
    FieldInfo info;
    ArraySpan span;
  };
  std::optional<FieldSpan> point_field_, cell_field_;
  bool binary_ = false;
  int version_major_ = 0;
  bool have_points_ = false, have_cells_ = false, have_types_ = false;
  uint64_t npoints_ = 0, ncells_ = 0;
  Attributes attributes_ = Attributes::None;
  uint64_t attribute_count_ = 0;

  FileLoc locAt(const char* pos) const {
    FileLoc loc = reader::fileLoc(file_.path());
    if (binary_)
      loc.byte_offset = pos - file_.data();
    else
      loc.line = reader::lineOf(file_.view(), size_t(pos - file_.data()));
    return loc;
  }
  [[noreturn]] void fail(const char* pos, const std::string& message) const {
    throw InputError(locAt(pos), message);
  }

  std::string_view nextToken() {
    while (p_ < end_ && isSpace(*p_)) ++p_;
    const char* b = p_;
    while (p_ < end_ && !isSpace(*p_)) ++p_;
    return {b, size_t(p_ - b)};
  }
  std::string_view requireToken(const std::string& what) {
    const auto tok = nextToken();
    if (tok.empty()) fail(p_, "unexpected end of file, expected " + what);
    return tok;
  }
  // A further token on the current line, if any (SCALARS' optional component count).
  std::optional<std::string_view> tokenOnSameLine() {
    const char* q = p_;
    while (q < end_ && (*q == ' ' || *q == '\t' || *q == '\r')) ++q;
    if (q == end_ || *q == '\n') return std::nullopt;
    return nextToken();
  }
  // In BINARY files the data starts right after the newline that ends a keyword line.
  void endHeaderLine() {
    if (!binary_) return;
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
    if (p_ == end_) fail(p_, "unexpected end of file after a keyword line, expected binary data");
    if (*p_ != '\n') fail(p_, "expected the end of the keyword line, found '" + printable({p_, 1}) + "'");
    ++p_;
  }
  // Whether the next keyword is `word` (binary files: without skipping data bytes), consuming it if so.
  bool acceptKeyword(std::string_view word) {
    const char* q = p_;
    if (!binary_)
      while (q < end_ && isSpace(*q)) ++q;
    if (size_t(end_ - q) < word.size() || !equalsNoCase({q, word.size()}, word)) return false;
    if (q + word.size() < end_ && !isSpace(q[word.size()])) return false;
    p_ = q + word.size();
    return true;
  }

  uint64_t parseCount(std::string_view tok, const std::string& what) {
    uint64_t v = 0;
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
      fail(tok.data(), "expected a non-negative integer for " + what + ", found '" + printable(tok) + "'");
    return v;
  }
  uint64_t requireCount(const std::string& what) { return parseCount(requireToken(what), what); }

  LegacyType parseType(std::string_view tok) {
    const std::string t = reader::lowercase(tok);
    LegacyType r;
    r.name = printable(tok);
    auto number = [&](ValueType v) {
      r.number = v;
      return r;
    };
    if (t == "float") return number(ValueType::Float32);
    if (t == "double") return number(ValueType::Float64);
    if (t == "int" || t == "vtktypeint32") return number(ValueType::Int32);
    if (t == "unsigned_int" || t == "vtktypeuint32") return number(ValueType::UInt32);
    if (t == "char" || t == "signed_char" || t == "vtktypeint8") return number(ValueType::Int8);
    if (t == "unsigned_char" || t == "vtktypeuint8") return number(ValueType::UInt8);
    if (t == "short" || t == "vtktypeint16") return number(ValueType::Int16);
    if (t == "unsigned_short" || t == "vtktypeuint16") return number(ValueType::UInt16);
    if (t == "long" || t == "vtktypeint64" || t == "long_long") return number(ValueType::Int64);
    if (t == "unsigned_long" || t == "vtktypeuint64" || t == "unsigned_long_long")
      return number(ValueType::UInt64);
    // vtkDataWriter writes vtkIdType arrays as 32-bit int.
    if (t == "vtkidtype") return number(ValueType::Int32);
    if (t == "bit")
      r.kind = LegacyType::Kind::Bit;
    else if (t == "string" || t == "utf8_string")
      r.kind = LegacyType::Kind::String;
    else if (t == "variant")
      r.kind = LegacyType::Kind::Variant;
    else
      fail(tok.data(),
           "unsupported data type '" + printable(tok) +
               "'; expected float, double, char, signed_char, unsigned_char, short, unsigned_short, "
               "int, unsigned_int, long, unsigned_long, vtktypeint8 ... vtktypeuint64, vtkIdType, "
               "bit, string, utf8_string or variant");
    return r;
  }
  // The type of an array that must hold numbers (points, cells, offsets).
  ValueType requireNumber(const LegacyType& t, const char* where, const std::string& what) {
    if (t.kind != LegacyType::Kind::Number)
      fail(where, what + " must have a number type, found '" + t.name + "'");
    return t.number;
  }

  // Rejects a declared count that cannot fit in the rest of the file before anything is allocated:
  // a corrupted header must give an error, not a 100 GB allocation.
  void ensureFits(uint64_t values, ValueType t, const std::string& what) {
    const uint64_t left = uint64_t(end_ - p_);
    // ASCII: every value takes at least one character and one separator.
    const uint64_t min_bytes = binary_ ? reader::valueSize(t) : 2;
    if (values > (left + 1) / min_bytes) {
      std::string msg = what + " declares " + std::to_string(values) + " values";
      if (binary_) msg += " of " + std::to_string(reader::valueSize(t)) + " bytes";
      msg += ", but only " + std::to_string(left) +
             " bytes are left in the file (truncated file or wrong count)";
      fail(p_, msg);
    }
  }

  // The n values of type t at the read position (after ensureFits), for a whole read;
  // endValues() then moves the read position past them.
  reader::ArrayCursor valuesHere(uint64_t n, ValueType t, const std::string& what) {
    ensureFits(n, t, what);
    const size_t begin = size_t(p_ - file_.data());
    if (!binary_) return reader::ArrayCursor::text(file_, begin, file_.size(), t, n, what);
    reader::ArrayCursor::Binary enc;
    enc.big_endian = true;
    return reader::ArrayCursor::binary(file_, begin, begin + n * reader::valueSize(t), t, n, enc, what);
  }
  void endValues(const reader::ArrayCursor& c) {
    if (binary_)
      p_ += c.size() * reader::valueSize(c.type());
    else
      p_ = file_.data() + c.textEnd();
  }

  // Skips n values, recording where they are for a range read.
  ArraySpan skipRecorded(uint64_t n, ValueType t, const std::string& what) {
    ArraySpan s{size_t(p_ - file_.data()), 0, t, n};
    skipValues(n, t, what);
    s.end = size_t(p_ - file_.data());
    return s;
  }
  reader::ArrayCursor cursor(const ArraySpan& s, const std::string& what) const {
    if (!binary_) return reader::ArrayCursor::text(file_, s.begin, s.end, s.type, s.values, what);
    reader::ArrayCursor::Binary enc;
    enc.big_endian = true;
    return reader::ArrayCursor::binary(file_, s.begin, s.end, s.type, s.values, enc, what);
  }
  void readRange();

  void skipValues(uint64_t n, ValueType t, const std::string& what) {
    if (binary_) {
      ensureFits(n, t, what);
      p_ += n * reader::valueSize(t);
      return;
    }
    reader::ArrayCursor c = valuesHere(n, t, what);
    c.skipTo(n);
    endValues(c);
  }
  // Skips an array of any type VTK writes: numbers, bits (packed 8 to a byte in BINARY files),
  // strings (one per line, or length-prefixed in BINARY files) and variants (type and text, as text).
  void skipArray(uint64_t n, const LegacyType& t, const std::string& what);
  void skipStrings(uint64_t n, const std::string& what);

  void parseHeader();
  void readPoints();
  void readCells();
  void readClassicCells(uint64_t ncells, uint64_t size, const char* where);
  void readOffsetCells(uint64_t noffsets, uint64_t nconn);
  void readCellTypes();
  void readAttributeHeader(Attributes kind, const char* where);
  void readArray(const FieldInfo& field, uint64_t tuples, const LegacyType& t, const char* where);
  void readFieldBlock();
  void skipMetadata();
  void requireAttributes(std::string_view keyword) {
    if (attributes_ == Attributes::None)
      fail(keyword.data(), std::string(keyword) + " must follow POINT_DATA or CELL_DATA");
  }
};

void LegacyReader::parseHeader() {
  // Line 1: "# vtk DataFile Version x.y".
  const char* nl = static_cast<const char*>(std::memchr(p_, '\n', size_t(end_ - p_)));
  const std::string_view first(p_, nl ? size_t(nl - p_) : size_t(end_ - p_));
  constexpr std::string_view magic = "# vtk DataFile Version";
  if (first.substr(0, magic.size()) != magic)
    fail(p_, "not a VTK legacy file: expected '# vtk DataFile Version x.y' on line 1, found '" +
                 printable(first) + "'");
  const std::string_view ver = first.substr(magic.size());
  const char* vb = ver.data();
  while (vb < ver.data() + ver.size() && *vb == ' ') ++vb;
  std::from_chars(vb, ver.data() + ver.size(), version_major_);
  if (!nl) fail(end_, "unexpected end of file after line 1");
  // Line 2: free-form title.
  p_ = nl + 1;
  nl = static_cast<const char*>(std::memchr(p_, '\n', size_t(end_ - p_)));
  if (!nl) fail(end_, "unexpected end of file in the title line (line 2)");
  p_ = nl + 1;
  const auto format = requireToken("ASCII or BINARY on line 3");
  if (equalsNoCase(format, "BINARY"))
    binary_ = true;
  else if (!equalsNoCase(format, "ASCII"))
    fail(format.data(), "expected ASCII or BINARY on line 3, found '" + printable(format) + "'");
  const auto dataset = requireToken("DATASET");
  if (!equalsNoCase(dataset, "DATASET"))
    fail(dataset.data(), "expected DATASET, found '" + printable(dataset) + "'");
  const auto type = requireToken("the dataset type");
  if (!equalsNoCase(type, "UNSTRUCTURED_GRID"))
    fail(type.data(),
         "unsupported dataset type '" + printable(type) + "'; only UNSTRUCTURED_GRID is supported");
}

void LegacyReader::readPoints() {
  if (have_points_) fail(p_, "a second POINTS section");
  npoints_ = requireCount("the POINTS count");
  if (npoints_ >= std::numeric_limits<uint32_t>::max())
    fail(p_, "POINTS " + std::to_string(npoints_) +
                 ": more than 2^32-2 points in one partition are not supported");
  const char* type_at = p_;
  const ValueType t = requireNumber(parseType(requireToken("the POINTS data type")), type_at, "POINTS");
  endHeaderLine();
  have_points_ = true;
  info.points = npoints_;
  if (describe_) return skipValues(3 * npoints_, t, "POINTS");
  if (ranged_) {
    points_span_ = skipRecorded(3 * npoints_, t, "POINTS");
    return;
  }
  reader::ArrayCursor values = valuesHere(3 * npoints_, t, "POINTS");
  part.points.reserve(npoints_);
  glm::dvec3 point(0.0);
  values.forEachRemaining([&](uint64_t i, auto v) {
    if constexpr (std::is_floating_point_v<decltype(v)>) {
      if (!std::isfinite(v))
        values.failAt(
            i, "point " + std::to_string(i / 3) + " has a non-finite coordinate (" + std::to_string(v) + ")");
    }
    point[int(i % 3)] = double(v);
    if (i % 3 == 2) part.points.push_back(point);
  });
  endValues(values);
}

void LegacyReader::readCells() {
  const char* where = p_;
  if (have_cells_) fail(p_, "a second CELLS section");
  if (!have_points_) fail(p_, "CELLS before POINTS: the node indices cannot be checked");
  const uint64_t a = requireCount("the CELLS count");
  const uint64_t b = requireCount("the CELLS size");
  endHeaderLine();
  have_cells_ = true;
  // VTK 5.1 writes `CELLS nOffsets nConnectivity` followed by two typed arrays.
  if (acceptKeyword("OFFSETS"))
    readOffsetCells(a, b);
  else
    readClassicCells(a, b, where);
  info.cells = ncells_;
}

void LegacyReader::readClassicCells(uint64_t ncells, uint64_t size, const char* where) {
  ncells_ = ncells;
  if (size < ncells)
    fail(where, "CELLS " + std::to_string(ncells) + " " + std::to_string(size) +
                    ": the size must count every cell's node count plus its nodes");
  if (describe_) return skipValues(size, ValueType::Int32, "CELLS");
  if (ranged_) {
    classic_cells_ = true;
    classic_span_ = skipRecorded(size, ValueType::Int32, "CELLS");
    return;
  }
  part.offsets.assign(1, 0);
  part.offsets.reserve(ncells + 1);
  part.connectivity.reserve(size - ncells);
  uint64_t cell = 0, remaining = 0;
  reader::ArrayCursor values = valuesHere(size, ValueType::Int32, "CELLS");
  values.forEachRemaining([&](uint64_t i, auto value) {
    const auto v = int64_t(value);
    if (remaining == 0) {
      if (cell == ncells)
        values.failAt(i, "CELLS " + std::to_string(ncells) + " " + std::to_string(size) +
                             ": the values describe more than the declared " + std::to_string(ncells) +
                             " cells (wrong size or counts)");
      if (v < 0 || v > 1000)
        values.failAt(i, "cell " + std::to_string(cell) + ": invalid node count " + std::to_string(v));
      remaining = uint64_t(v);
      part.offsets.push_back(part.offsets.back() + remaining);
      ++cell;
      return;
    }
    if (v < 0 || uint64_t(v) >= npoints_)
      values.failAt(i, "cell " + std::to_string(cell - 1) + ": node index " + std::to_string(v) +
                           " out of range, the file has " + std::to_string(npoints_) + " points");
    part.connectivity.push_back(uint32_t(v));
    --remaining;
  });
  endValues(values);
  if (cell != ncells || remaining != 0)
    fail(p_, "CELLS " + std::to_string(ncells) + " " + std::to_string(size) + ": the " +
                 std::to_string(size) + " values describe " + std::to_string(cell) + " cells" +
                 (remaining ? " (the last one missing " + std::to_string(remaining) + " nodes)" : "") +
                 " instead of " + std::to_string(ncells) + " (wrong size or counts)");
}

void LegacyReader::readOffsetCells(uint64_t noffsets, uint64_t nconn) {
  ncells_ = noffsets > 0 ? noffsets - 1 : 0;
  const char* type_at = p_;
  const ValueType ot = requireNumber(parseType(requireToken("the OFFSETS data type")), type_at, "OFFSETS");
  if (reader::isFloat(ot)) fail(p_, "OFFSETS must have an integer data type");
  endHeaderLine();
  if (describe_) {
    skipValues(noffsets, ot, "OFFSETS");
  } else if (ranged_) {
    classic_cells_ = false;
    offsets_span_ = skipRecorded(noffsets, ot, "OFFSETS");
  } else {
    reader::ArrayCursor values = valuesHere(noffsets, ot, "OFFSETS");
    part.offsets.clear();
    part.offsets.reserve(std::max<uint64_t>(noffsets, 1));
    values.forEachRemaining([&](uint64_t i, auto value) {
      const auto v = int64_t(value);
      const uint64_t prev = i == 0 ? 0 : part.offsets.back();
      if (i == 0 && v != 0) values.failAt(i, "OFFSETS must start with 0, found " + std::to_string(v));
      if (v < 0 || uint64_t(v) < prev || uint64_t(v) > nconn)
        values.failAt(i, "cell " + std::to_string(i - 1) + ": offset " + std::to_string(v) +
                             " is not between the previous offset " + std::to_string(prev) +
                             " and the connectivity size " + std::to_string(nconn));
      part.offsets.push_back(uint64_t(v));
    });
    endValues(values);
    if (part.offsets.empty()) part.offsets.push_back(0);  // no cells: `CELLS 0 0`
    if (part.offsets.back() != nconn)
      fail(p_, "CELLS " + std::to_string(noffsets) + " " + std::to_string(nconn) + ": the last offset is " +
                   std::to_string(part.offsets.back()) + ", expected the connectivity size " +
                   std::to_string(nconn));
  }
  const auto kw = requireToken("CONNECTIVITY");
  if (!equalsNoCase(kw, "CONNECTIVITY"))
    fail(kw.data(), "expected CONNECTIVITY after the OFFSETS array, found '" + printable(kw) + "'");
  const char* conn_type_at = p_;
  const ValueType ct =
      requireNumber(parseType(requireToken("the CONNECTIVITY data type")), conn_type_at, "CONNECTIVITY");
  if (reader::isFloat(ct)) fail(p_, "CONNECTIVITY must have an integer data type");
  endHeaderLine();
  if (describe_) return skipValues(nconn, ct, "CONNECTIVITY");
  if (ranged_) {
    conn_span_ = skipRecorded(nconn, ct, "CONNECTIVITY");
    return;
  }
  part.connectivity.reserve(nconn);
  reader::ArrayCursor values = valuesHere(nconn, ct, "CONNECTIVITY");
  values.forEachRemaining([&](uint64_t i, auto value) {
    const auto v = int64_t(value);
    if (v < 0 || uint64_t(v) >= npoints_) {
      const auto cell =
          std::upper_bound(part.offsets.begin(), part.offsets.end(), i) - part.offsets.begin() - 1;
      values.failAt(i, "cell " + std::to_string(cell) + ": node index " + std::to_string(v) +
                           " out of range, the file has " + std::to_string(npoints_) + " points");
    }
    part.connectivity.push_back(uint32_t(v));
  });
  endValues(values);
}

void LegacyReader::readCellTypes() {
  const char* where = p_;
  if (have_types_) fail(p_, "a second CELL_TYPES section");
  const uint64_t n = requireCount("the CELL_TYPES count");
  if (!have_cells_) fail(where, "CELL_TYPES before CELLS");
  if (n != ncells_)
    fail(where, "CELL_TYPES " + std::to_string(n) + " does not match CELLS, which declares " +
                    std::to_string(ncells_) + " cells");
  endHeaderLine();
  have_types_ = true;
  if (ranged_) {
    types_span_ = skipRecorded(n, ValueType::Int32, "CELL_TYPES");
    return;
  }
  if (!describe_) part.types.reserve(n);
  reader::ArrayCursor values = valuesHere(n, ValueType::Int32, "CELL_TYPES");
  values.forEachRemaining([&](uint64_t c, auto value) {
    const auto v = int64_t(value);
    const auto t = reader::cellTypeFromVtk(v);
    if (!t) values.failAt(c, reader::unsupportedCellTypeMessage(c, v));
    if (describe_) return reader::countCellType(info, *t);
    const uint64_t nodes = part.offsets[c + 1] - part.offsets[c];
    if (nodes != uint64_t(nodeCount(*t))) values.failAt(c, reader::nodeCountMessage(c, v, nodes));
    if (v == reader::kVtkVoxel) reader::voxelToHexahedron(part.connectivity.data() + part.offsets[c]);
    part.types.push_back(*t);
  });
  endValues(values);
}

void LegacyReader::readAttributeHeader(Attributes kind, const char* where) {
  const char* name = kind == Attributes::Point ? "POINT_DATA" : "CELL_DATA";
  const uint64_t n = requireCount(std::string("the ") + name + " count");
  const bool have = kind == Attributes::Point ? have_points_ : have_cells_;
  const uint64_t expected = kind == Attributes::Point ? npoints_ : ncells_;
  if (!have) fail(where, std::string(name) + " before " + (kind == Attributes::Point ? "POINTS" : "CELLS"));
  if (n != expected)
    fail(where, std::string(name) + " " + std::to_string(n) + " does not match the " +
                    std::to_string(expected) + (kind == Attributes::Point ? " points" : " cells") +
                    " of the grid");
  attributes_ = kind;
  attribute_count_ = n;
}

void LegacyReader::readArray(const FieldInfo& field, uint64_t tuples, const LegacyType& type,
                             const char* where) {
  const uint64_t count = tuples * uint64_t(field.components);
  const std::string what = "array '" + field.name + "'";
  if (type.kind != LegacyType::Kind::Number) {
    // Strings, bits and variants are never a field to render (asking for one is an error).
    fields_.skipUnrenderable(field.name, type.name, locAt(where));
    return skipArray(count, type, what);
  }
  const ValueType t = type.number;
  const bool wanted = fields_.wants(field);  // also records the field for describe and messages
  if (describe_ || !wanted) return skipValues(count, t, what);
  fields_.checkComponents(field, locAt(where));
  if (ranged_) {
    auto& slot = field.point_data ? point_field_ : cell_field_;
    const ArraySpan span = skipRecorded(count, t, what);
    if (!slot) slot = FieldSpan{field, span};
    return;
  }
  reader::ArrayCursor values = valuesHere(count, t, what);
  std::vector<float> v;
  v.reserve(count);
  const bool allow_nonfinite = fields_.allowNonfinite();
  values.forEachRemaining([&](uint64_t i, auto x) {
    const float f = float(x);
    if (!allow_nonfinite && !std::isfinite(f))
      values.failAt(i, (field.point_data ? "point " : "cell ") +
                           std::to_string(i / uint64_t(field.components)) + ": field '" + field.name +
                           "' has the non-finite value " + std::to_string(x) +
                           " (NaN/Inf are rejected unless allowed)");
    v.push_back(f);
  });
  endValues(values);
  reader::reduceToScalars(v, field.components);
  fields_.store(field, std::move(v));
}

void LegacyReader::readFieldBlock() {
  requireToken("the FIELD name");
  const uint64_t narrays = requireCount("the FIELD array count");
  endHeaderLine();
  for (uint64_t a = 0; a < narrays; ++a) {
    auto name = requireToken("a FIELD array name");
    while (equalsNoCase(name, "METADATA")) {
      skipMetadata();
      name = requireToken("a FIELD array name");
    }
    if (name == "NULL_ARRAY") continue;
    const char* where = name.data();
    const uint64_t comps = requireCount("the number of components of '" + printable(name) + "'");
    const uint64_t tuples = requireCount("the number of tuples of '" + printable(name) + "'");
    const LegacyType t = parseType(requireToken("the data type of '" + printable(name) + "'"));
    endHeaderLine();
    if (comps == 0 || comps > 1024) fail(where, "array '" + printable(name) + "': invalid component count");
    if (attributes_ == Attributes::None) {
      // Dataset-level field data (OpenFOAM's TimeValue, an Exodus file's QA and information records)
      // is not a point or cell field.
      skipArray(comps * tuples, t, "array '" + printable(name) + "'");
      continue;
    }
    if (tuples != attribute_count_)
      fail(where, "array '" + printable(name) + "' has " + std::to_string(tuples) + " tuples, expected " +
                      std::to_string(attribute_count_) +
                      (attributes_ == Attributes::Point ? " (one per point)" : " (one per cell)"));
    FieldInfo field{decodeName(name), int(comps), attributes_ == Attributes::Point};
    readArray(field, tuples, t, where);
  }
}

void LegacyReader::skipArray(uint64_t n, const LegacyType& t, const std::string& what) {
  switch (t.kind) {
    case LegacyType::Kind::Number:
      return skipValues(n, t.number, what);
    case LegacyType::Kind::Bit:
      if (!binary_) return skipValues(n, ValueType::UInt8, what);  // 0s and 1s
      ensureFits((n + 7) / 8, ValueType::UInt8, what);
      p_ += (n + 7) / 8;
      return;
    case LegacyType::Kind::Variant: {
      // Each value is written as text, its VTK type number and its encoded string, even in BINARY files.
      const size_t begin = size_t(p_ - file_.data());
      if (n > (uint64_t(end_ - p_) + 1) / 4)
        fail(p_, what + " declares " + std::to_string(n) + " variant values, but only " +
                     std::to_string(end_ - p_) +
                     " bytes are left in the file (truncated file or wrong count)");
      reader::ArrayCursor c =
          reader::ArrayCursor::text(file_, begin, file_.size(), ValueType::UInt8, 2 * n, what);
      c.skipTo(2 * n);
      p_ = file_.data() + c.textEnd();
      return;
    }
    case LegacyType::Kind::String:
      return skipStrings(n, what);
  }
}

void LegacyReader::skipStrings(uint64_t n, const std::string& what) {
  // Every string takes at least one byte (its newline, or its length byte).
  if (n > uint64_t(end_ - p_))
    fail(p_, what + " declares " + std::to_string(n) + " strings, but only " + std::to_string(end_ - p_) +
                 " bytes are left in the file (truncated file or wrong count)");
  if (!binary_) {
    // The rest of the header line, then one line per string (spaces and newlines %-encoded).
    for (uint64_t i = 0; i <= n; ++i) {
      const char* nl = static_cast<const char*>(std::memchr(p_, '\n', size_t(end_ - p_)));
      if (!nl)
        fail(end_, "unexpected end of file in " + what + ": expected " + std::to_string(n) +
                       " strings, found " + std::to_string(i == 0 ? 0 : i - 1));
      p_ = nl + 1;
    }
    return;
  }
  // BINARY: each string's length in 1, 2, 4 or 8 big-endian bytes (the top two bits of the first byte
  // say which: 11, 10, 01, 00), then its bytes.
  for (uint64_t i = 0; i < n; ++i) {
    if (p_ == end_)
      fail(p_, "unexpected end of file in " + what + ": expected " + std::to_string(n) + " strings, found " +
                   std::to_string(i));
    const auto first = static_cast<unsigned char>(*p_);
    const size_t width = first >> 6 == 3 ? 1 : first >> 6 == 2 ? 2 : first >> 6 == 1 ? 4 : 8;
    if (size_t(end_ - p_) < width)
      fail(p_, "truncated " + what + ": the length of string " + std::to_string(i) +
                   " runs past the end of the file");
    uint64_t length = 0;
    for (size_t k = 0; k < width; ++k) length = length << 8 | static_cast<unsigned char>(p_[k]);
    if (width < 8) length &= (uint64_t(1) << (8 * width - 2)) - 1;
    if (length > uint64_t(end_ - p_) - width)
      fail(p_, "truncated " + what + ": string " + std::to_string(i) + " of " + std::to_string(length) +
                   " bytes runs past the end of the file");
    p_ += width + length;
  }
}

void LegacyReader::skipMetadata() {
  // METADATA is followed by INFORMATION / COMPONENT_NAMES lines up to a blank line.
  const char* nl = static_cast<const char*>(std::memchr(p_, '\n', size_t(end_ - p_)));
  p_ = nl ? nl + 1 : end_;
  while (p_ < end_) {
    nl = static_cast<const char*>(std::memchr(p_, '\n', size_t(end_ - p_)));
    const char* line_end = nl ? nl : end_;
    const bool blank = std::all_of(p_, line_end, isSpace);
    p_ = nl ? nl + 1 : end_;
    if (blank) break;
  }
}

void LegacyReader::run() {
  info.path = file_.path();
  part.source = file_.path();
  parseHeader();
  for (;;) {
    const auto kw = nextToken();
    if (kw.empty()) break;
    const char* where = kw.data();
    const std::string k = reader::lowercase(kw);
    if (k == "points") {
      readPoints();
    } else if (k == "cells") {
      readCells();
      if (stop_after_cells_) return;
    } else if (k == "cell_types") {
      readCellTypes();
    } else if (k == "point_data") {
      readAttributeHeader(Attributes::Point, where);
    } else if (k == "cell_data") {
      readAttributeHeader(Attributes::Cell, where);
    } else if (k == "field") {
      readFieldBlock();
    } else if (k == "metadata") {
      skipMetadata();
    } else if (k == "scalars") {
      requireAttributes("SCALARS");
      const auto name = requireToken("the SCALARS name");
      const LegacyType t = parseType(requireToken("the SCALARS data type"));
      uint64_t comps = 1;
      if (const auto c = tokenOnSameLine()) comps = parseCount(*c, "the SCALARS component count");
      if (comps == 0 || comps > 4) fail(where, "SCALARS '" + printable(name) + "': invalid component count");
      endHeaderLine();
      if (acceptKeyword("LOOKUP_TABLE")) {
        requireToken("the lookup table name");
        endHeaderLine();
      }
      FieldInfo field{decodeName(name), int(comps), attributes_ == Attributes::Point};
      readArray(field, attribute_count_, t, where);
    } else if (k == "vectors" || k == "normals" || k == "tensors" || k == "tensors6") {
      requireAttributes(kw);
      const auto name = requireToken("the " + std::string(kw) + " name");
      const LegacyType t = parseType(requireToken("the " + std::string(kw) + " data type"));
      endHeaderLine();
      const int comps = k == "tensors" ? 9 : k == "tensors6" ? 6 : 3;
      FieldInfo field{decodeName(name), comps, attributes_ == Attributes::Point};
      readArray(field, attribute_count_, t, where);
    } else if (k == "texture_coordinates") {
      requireAttributes(kw);
      requireToken("the TEXTURE_COORDINATES name");
      const uint64_t dim = requireCount("the TEXTURE_COORDINATES dimension");
      const LegacyType t = parseType(requireToken("the TEXTURE_COORDINATES data type"));
      endHeaderLine();
      if (dim == 0 || dim > 3) fail(where, "TEXTURE_COORDINATES dimension must be 1, 2 or 3");
      skipArray(dim * attribute_count_, t, "TEXTURE_COORDINATES");
    } else if (k == "global_ids" || k == "pedigree_ids" || k == "edge_flags") {
      // Pedigree ids may be strings or variants.
      requireAttributes(kw);
      requireToken("the " + std::string(kw) + " name");
      const LegacyType t = parseType(requireToken("the " + std::string(kw) + " data type"));
      endHeaderLine();
      skipArray(attribute_count_, t, std::string(kw));
    } else if (k == "color_scalars") {
      requireAttributes(kw);
      requireToken("the COLOR_SCALARS name");
      const uint64_t m = requireCount("the COLOR_SCALARS component count");
      endHeaderLine();
      if (m == 0 || m > 4) fail(where, "COLOR_SCALARS component count must be 1 to 4");
      // Binary colour scalars are unsigned chars, ASCII ones floats in [0, 1].
      skipValues(m * attribute_count_, binary_ ? ValueType::UInt8 : ValueType::Float32, "COLOR_SCALARS");
    } else if (k == "lookup_table") {
      requireToken("the LOOKUP_TABLE name");
      const uint64_t n = requireCount("the LOOKUP_TABLE size");
      endHeaderLine();
      skipValues(4 * n, binary_ ? ValueType::UInt8 : ValueType::Float32, "LOOKUP_TABLE");
    } else {
      fail(where,
           "unknown keyword '" + printable(kw) +
               "'; expected POINTS, CELLS, CELL_TYPES, POINT_DATA, CELL_DATA, SCALARS, VECTORS, NORMALS, "
               "TENSORS, TENSORS6, FIELD, TEXTURE_COORDINATES, GLOBAL_IDS, PEDIGREE_IDS, EDGE_FLAGS, "
               "COLOR_SCALARS, LOOKUP_TABLE or METADATA");
    }
  }
  if (!have_points_) fail(end_, "no POINTS section");
  if (!have_cells_) fail(end_, "no CELLS section");
  if (!have_types_ && ncells_ > 0) fail(end_, "no CELL_TYPES section");
  info.fields = fields_.seen();
  if (describe_) return;
  if (ranged_) return readRange();
  fields_.finish(part, file_.path());
}

void LegacyReader::readRange() {
  reader::RangeSources src;
  src.path = file_.path();
  src.cells = ncells_;
  src.points = npoints_;
  const uint64_t np = npoints_, nc = ncells_;
  if (classic_cells_)
    src.open_cells = [this, np, nc] {
      return reader::classicCellStream(cursor(classic_span_, "CELLS"), nc, np);
    };
  else
    src.open_cells = [this, np] {
      return reader::offsetCellStream(cursor(offsets_span_, "OFFSETS"), true,
                                      cursor(conn_span_, "CONNECTIVITY"), np);
    };
  src.open_types = [this] { return cursor(types_span_, "CELL_TYPES"); };
  src.open_points = [this] { return cursor(points_span_, "POINTS"); };
  auto field = [this](const std::optional<FieldSpan>& f) -> std::optional<reader::RangeField> {
    if (!f) return std::nullopt;
    const FieldSpan* fp = &*f;
    return reader::RangeField{f->info,
                              [this, fp] { return cursor(fp->span, "array '" + fp->info.name + "'"); }};
  };
  src.point_field = field(point_field_);
  src.cell_field = field(cell_field_);
  part.first_local = std::min(first_cell_, nc);
  reader::readCellRange(src, first_cell_, cell_count_, fields_, part);
}

}  // namespace

Partition readVtkLegacy(const std::string& path, const ReadOptions& options) {
  LegacyReader r(path, options, /*describe=*/false);
  r.run();
  return std::move(r.part);
}

uint64_t countVtkLegacyCells(const std::string& path) {
  LegacyReader r(path, ReadOptions{}, /*describe=*/true);
  return r.cellCount();
}

PartitionInfo describeVtkLegacy(const std::string& path) {
  LegacyReader r(path, ReadOptions{}, /*describe=*/true);
  r.run();
  return std::move(r.info);
}

}  // namespace tessera
