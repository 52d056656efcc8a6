#include "common/io/vtu_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "common/base/error.h"
#include "common/io/cell_range.h"
#include "common/io/detail/array_cursor.h"
#include "common/io/detail/compressor.h"
#include "common/io/reader_support.h"
#include "common/io/xml_tokenizer.h"

namespace tessera {
namespace {

using reader::ValueType;

enum class Format { Ascii, Binary, Appended };

struct ArrayDesc {
  std::string name;
  std::string type_name;
  std::optional<ValueType> type;
  int components = 1;
  Format format = Format::Ascii;
  uint64_t offset = 0;    // appended: offset from the start of the appended data
  std::string_view text;  // inline: the element's own text (not that of child elements)
  size_t tag_offset = 0;  // file offset of the <DataArray> tag
  bool numeric = true;    // false: an <Array> of strings, which is skipped unless asked for
};

struct PieceDesc {
  uint64_t points = 0, cells = 0;
  size_t tag_offset = 0;
  std::optional<ArrayDesc> coordinates;
  std::vector<ArrayDesc> cell_arrays, point_data, cell_data;
};

std::optional<ValueType> parseValueType(std::string_view t) {
  if (t == "Float32") return ValueType::Float32;
  if (t == "Float64") return ValueType::Float64;
  if (t == "Int8") return ValueType::Int8;
  if (t == "UInt8") return ValueType::UInt8;
  if (t == "Int16") return ValueType::Int16;
  if (t == "UInt16") return ValueType::UInt16;
  if (t == "Int32") return ValueType::Int32;
  if (t == "UInt32") return ValueType::UInt32;
  if (t == "Int64") return ValueType::Int64;
  if (t == "UInt64") return ValueType::UInt64;
  return std::nullopt;
}

class VtuReader {
 public:
  VtuReader(const std::string& path, const ReadOptions& options, bool describe)
      : file_(path, /*prefault=*/!describe && options.wholeFile()),
        xml_(file_.view(), path),
        describe_(describe),
        fields_(options),
        first_cell_(options.first_cell),
        cell_count_(options.cell_count) {}
  void run();
  // NumberOfCells of the piece, from the XML structure alone.
  uint64_t cellCount();
  Partition part;
  PartitionInfo info;

 private:
  reader::MappedFile file_;
  reader::XmlTokenizer xml_;
  bool describe_;
  reader::FieldSelector fields_;
  uint64_t first_cell_, cell_count_;
  bool big_endian_ = false;
  bool header64_ = false;
  reader::Compressor compressor_ = reader::Compressor::None;
  bool have_appended_ = false;
  bool appended_base64_ = false;
  size_t appended_start_ = 0;
  std::vector<PieceDesc> pieces_;

  FileLoc lineLoc(size_t offset) const { return xml_.locAt(offset); }
  [[noreturn]] void failAtTag(size_t tag_offset, const std::string& m) const {
    throw InputError(lineLoc(tag_offset), m);
  }

  void parseStructure();
  ArrayDesc parseDataArray(const reader::XmlTag& tag);
  uint64_t countAttribute(const reader::XmlTag& tag, const char* key);

  void readPiece(const PieceDesc& piece);
  void readPieceRange(const PieceDesc& piece);
  reader::ArrayCursor cursor(const ArrayDesc& a, uint64_t n, const std::string& what) const;
  void checkPieceCounts(const PieceDesc& piece) const;
  void describePiece(const PieceDesc& piece);
  // Whether the point or cell array `a` is the field to load (string and bit arrays never are; asking
  // for one is an error).
  bool wantsField(const ArrayDesc& a, bool point_data);
  void readField(const ArrayDesc& a, bool point_data, uint64_t tuples);
  const ArrayDesc& cellArray(const PieceDesc& piece, const char* name) const;
};

uint64_t VtuReader::countAttribute(const reader::XmlTag& tag, const char* key) {
  const std::string* v = tag.attribute(key);
  if (!v) failAtTag(tag.begin, "<" + tag.name + "> has no " + key + " attribute");
  uint64_t n = 0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), n);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size())
    failAtTag(tag.begin, "<" + tag.name + "> " + key + "=\"" + *v + "\": expected a non-negative integer");
  return n;
}

ArrayDesc VtuReader::parseDataArray(const reader::XmlTag& tag) {
  ArrayDesc a;
  a.tag_offset = tag.begin;
  a.numeric = tag.name == "DataArray";
  if (const auto* n = tag.attribute("Name")) a.name = *n;
  const auto* type = tag.attribute("type");
  if (!type) failAtTag(tag.begin, "<" + tag.name + "> '" + a.name + "' has no type attribute");
  a.type_name = *type;
  a.type = parseValueType(*type);
  if (tag.attribute("NumberOfComponents")) {
    const uint64_t c = countAttribute(tag, "NumberOfComponents");
    if (c == 0 || c > 1024)
      failAtTag(tag.begin, "<" + tag.name + "> '" + a.name + "': NumberOfComponents=" + std::to_string(c) +
                               " is invalid");
    a.components = int(c);
  }
  const auto* format = tag.attribute("format");
  if (!format) failAtTag(tag.begin, "<" + tag.name + "> '" + a.name + "' has no format attribute");
  if (*format == "ascii") {
    a.format = Format::Ascii;
  } else if (*format == "binary") {
    a.format = Format::Binary;
  } else if (*format == "appended") {
    a.format = Format::Appended;
    a.offset = countAttribute(tag, "offset");
  } else {
    failAtTag(tag.begin, "<" + tag.name + "> '" + a.name + "': format=\"" + *format +
                             "\" is not one of \"ascii\", \"binary\", \"appended\"");
  }
  return a;
}

void VtuReader::parseStructure() {
  reader::XmlTag tag;
  std::string_view between;
  std::vector<std::string> stack;
  bool seen_root = false;
  std::optional<ArrayDesc> open_array;  // the DataArray being read, with its parent element
  std::string open_array_parent;
  size_t open_array_depth = 0;  // stack size inside the open DataArray
  // Files the finished DataArray under its piece by the element it sits in.
  auto commit = [&] {
    PieceDesc& piece = pieces_.back();
    if (open_array_parent == "Points") {
      if (!piece.coordinates && open_array->numeric) piece.coordinates = std::move(*open_array);
    } else if (open_array_parent == "Cells") {
      if (open_array->numeric) piece.cell_arrays.push_back(std::move(*open_array));
    } else if (open_array_parent == "PointData") {
      piece.point_data.push_back(std::move(*open_array));
    } else {
      piece.cell_data.push_back(std::move(*open_array));
    }
    open_array.reset();
  };
  while (xml_.next(tag, between)) {
    // The array's data is its own text: VTK 9 writes <InformationKey> children after the values of an
    // inline array (the Points' L2_NORM_RANGE); their text is not data.
    if (open_array && stack.size() == open_array_depth && open_array->format != Format::Appended &&
        between.find_first_not_of(" \t\r\n") != std::string_view::npos) {
      if (!open_array->text.empty())
        failAtTag(size_t(between.data() - file_.data()),
                  "<DataArray> '" + open_array->name +
                      "' has data text on both sides of a child element; expected its values in one run");
      open_array->text = between;
    }
    if (tag.end_tag) {
      if (stack.empty() || stack.back() != tag.name)
        failAtTag(tag.begin, "unexpected </" + tag.name + ">" +
                                 (stack.empty() ? std::string() : ", expected </" + stack.back() + ">"));
      stack.pop_back();
      if (open_array && stack.size() + 1 == open_array_depth) {
        if (open_array->format != Format::Appended && open_array->text.empty())
          open_array->text = file_.view().substr(tag.begin, 0);  // no values: empty text at the end tag
        commit();
      }
      continue;
    }
    if (!seen_root) {
      if (tag.name != "VTKFile")
        failAtTag(tag.begin, "expected <VTKFile> as the root element, found <" + tag.name + ">");
      seen_root = true;
      const auto* type = tag.attribute("type");
      if (!type || *type != "UnstructuredGrid")
        failAtTag(
            tag.begin,
            "unsupported VTK XML dataset type '" + (type ? *type : std::string()) +
                "'; only UnstructuredGrid (.vtu) is supported here" +
                (type && *type == "PUnstructuredGrid" ? " (name a .pvtu file with its extension)" : "") +
                (type && *type == "vtkMultiBlockDataSet" ? " (name a .vtm file with its extension)" : ""));
      if (const auto* bo = tag.attribute("byte_order")) {
        if (*bo == "BigEndian")
          big_endian_ = true;
        else if (*bo != "LittleEndian")
          failAtTag(tag.begin, "byte_order=\"" + *bo + "\" is not \"LittleEndian\" or \"BigEndian\"");
      }
      if (const auto* ht = tag.attribute("header_type")) {
        if (*ht == "UInt64")
          header64_ = true;
        else if (*ht != "UInt32")
          failAtTag(tag.begin, "header_type=\"" + *ht + "\" is not \"UInt32\" or \"UInt64\"");
      }
      if (const auto* c = tag.attribute("compressor")) {
        const auto comp = reader::compressorFromXml(*c);
        if (!comp)
          failAtTag(tag.begin, "compressor=\"" + *c +
                                   "\" is not supported; supported: " + reader::supportedCompressorsText());
        compressor_ = *comp;
      }
    } else if (stack.empty()) {
      failAtTag(tag.begin, "unexpected <" + tag.name + "> after the root element");
    }
    const std::string parent = stack.empty() ? std::string() : stack.back();
    if (tag.name == "Piece" && parent == "UnstructuredGrid") {
      PieceDesc p;
      p.tag_offset = tag.begin;
      p.points = countAttribute(tag, "NumberOfPoints");
      p.cells = countAttribute(tag, "NumberOfCells");
      pieces_.push_back(std::move(p));
    } else if ((tag.name == "DataArray" || tag.name == "Array") && !open_array && !pieces_.empty() &&
               (parent == "Points" || parent == "Cells" || parent == "PointData" || parent == "CellData") &&
               std::find(stack.begin(), stack.end(), "Piece") != stack.end()) {
      open_array = parseDataArray(tag);
      open_array_parent = parent;
      open_array_depth = stack.size() + 1;
      if (tag.self_closing) {
        if (open_array->format != Format::Appended) open_array->text = file_.view().substr(tag.end, 0);
        commit();
      }
    } else if (tag.name == "AppendedData") {
      const auto* enc = tag.attribute("encoding");
      if (!enc || (*enc != "raw" && *enc != "base64"))
        failAtTag(tag.begin, "<AppendedData> encoding=\"" + (enc ? *enc : std::string()) +
                                 "\" is not \"raw\" or \"base64\"");
      appended_base64_ = *enc == "base64";
      // The data starts after an underscore; from here on the file is binary, so stop tokenizing.
      size_t i = tag.end;
      while (i < file_.size() && (file_.data()[i] == ' ' || file_.data()[i] == '\n' ||
                                  file_.data()[i] == '\r' || file_.data()[i] == '\t'))
        ++i;
      if (i >= file_.size() || file_.data()[i] != '_')
        failAtTag(tag.begin, "<AppendedData> must be followed by '_' and the data");
      appended_start_ = i + 1;
      have_appended_ = true;
      return;
    }
    if (!tag.self_closing) stack.push_back(tag.name);
  }
  if (!seen_root) xml_.fail(file_.size(), "not a VTK XML file: no <VTKFile> element");
  if (!stack.empty()) xml_.fail(file_.size(), "unexpected end of file: <" + stack.back() + "> is not closed");
}

const ArrayDesc& VtuReader::cellArray(const PieceDesc& piece, const char* name) const {
  for (const auto& a : piece.cell_arrays)
    if (a.name == name) return a;
  failAtTag(piece.tag_offset,
            std::string("the <Cells> of this <Piece> have no DataArray named '") + name + "'");
}

bool VtuReader::wantsField(const ArrayDesc& a, bool point_data) {
  if (!a.numeric || !a.type) {
    fields_.skipUnrenderable(a.name, a.type_name, lineLoc(a.tag_offset));
    return false;
  }
  return fields_.wants(FieldInfo{a.name, a.components, point_data});
}

void VtuReader::describePiece(const PieceDesc& piece) {
  info.points = piece.points;
  info.cells = piece.cells;
  if (piece.cells > 0) {
    reader::ArrayCursor types = cursor(cellArray(piece, "types"), piece.cells, "DataArray 'types'");
    types.forEachRemaining([&](uint64_t c, auto v) {
      const auto t = reader::cellTypeFromVtk(int64_t(v));
      if (!t) types.failAt(c, reader::unsupportedCellTypeMessage(c, int64_t(v)));
      reader::countCellType(info, *t);
    });
  }
  for (const auto& a : piece.point_data) wantsField(a, true);
  for (const auto& a : piece.cell_data) wantsField(a, false);
}

void VtuReader::readField(const ArrayDesc& a, bool point_data, uint64_t tuples) {
  const FieldInfo field{a.name, a.components, point_data};
  fields_.checkComponents(field, lineLoc(a.tag_offset));
  const uint64_t n = tuples * uint64_t(a.components);
  reader::ArrayCursor values = cursor(a, n, "DataArray '" + a.name + "'");
  std::vector<float> out;
  out.reserve(n);
  const bool allow_nonfinite = fields_.allowNonfinite();
  values.forEachRemaining([&](uint64_t i, auto v) {
    const float f = float(v);
    if (!allow_nonfinite && !std::isfinite(f))
      values.failAt(i, std::string(point_data ? "point " : "cell ") +
                           std::to_string(i / uint64_t(a.components)) + ": field '" + a.name +
                           "' has the non-finite value " + std::to_string(v) +
                           " (NaN/Inf are rejected unless allowed)");
    out.push_back(f);
  });
  reader::reduceToScalars(out, a.components);
  fields_.store(field, std::move(out));
}

void VtuReader::checkPieceCounts(const PieceDesc& piece) const {
  const uint64_t np = piece.points;
  if (np >= std::numeric_limits<uint32_t>::max())
    failAtTag(piece.tag_offset, "NumberOfPoints=" + std::to_string(np) +
                                    ": more than 2^32-2 points in one partition are not supported");
  if (np > 0) {
    if (!piece.coordinates) failAtTag(piece.tag_offset, "the <Piece> has points but no <Points> DataArray");
    const ArrayDesc& a = *piece.coordinates;
    if (a.components != 3)
      failAtTag(a.tag_offset,
                "the <Points> DataArray has " + std::to_string(a.components) + " components, expected 3");
  }
}

reader::ArrayCursor VtuReader::cursor(const ArrayDesc& a, uint64_t n, const std::string& what) const {
  if (!a.type)
    failAtTag(a.tag_offset,
              what + ": unsupported type \"" + a.type_name +
                  "\"; expected Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32 "
                  "or Float64");
  if (a.format == Format::Ascii) {
    // Every value takes at least one character and one separator.
    if (n > (a.text.size() + 1) / 2)
      failAtTag(a.tag_offset, what + ": expected " + std::to_string(n) +
                                  " values, but the element text has only " + std::to_string(a.text.size()) +
                                  " characters (wrong count or truncated)");
    const size_t begin = size_t(a.text.data() - file_.data());
    return reader::ArrayCursor::text(file_, begin, begin + a.text.size(), *a.type, n, what);
  }
  size_t begin = 0, end = file_.size();
  if (a.format == Format::Binary) {
    begin = size_t(a.text.data() - file_.data());
    end = begin + a.text.size();
  } else {
    if (!have_appended_)
      failAtTag(a.tag_offset, what + " is format=\"appended\" but the file has no <AppendedData>");
    if (a.offset > file_.size() - appended_start_)
      failAtTag(a.tag_offset,
                what + ": offset " + std::to_string(a.offset) + " lies beyond the end of the file");
    begin = appended_start_ + size_t(a.offset);
  }
  reader::ArrayCursor::Binary enc;
  enc.big_endian = big_endian_;
  enc.base64 = a.format == Format::Binary || appended_base64_;
  enc.has_header = true;
  enc.header64 = header64_;
  enc.compressor = compressor_;
  return reader::ArrayCursor::binary(file_, begin, end, *a.type, n, enc, what);
}

// A cell range: the arrays are streamed through cursors and only the range's share is kept.
void VtuReader::readPieceRange(const PieceDesc& piece) {
  checkPieceCounts(piece);
  const uint64_t np = piece.points, nc = piece.cells;
  reader::RangeSources src;
  src.path = file_.path();
  src.cells = nc;
  src.points = np;
  if (nc > 0) {
    const ArrayDesc* off = &cellArray(piece, "offsets");
    const ArrayDesc* conn = &cellArray(piece, "connectivity");
    const ArrayDesc* types = &cellArray(piece, "types");
    // The connectivity's length is the last offset.
    reader::ArrayCursor last = cursor(*off, nc, "DataArray 'offsets'");
    last.skipTo(nc - 1);
    const int64_t nconn = last.nextInt();
    if (nconn < 0) last.fail("cell " + std::to_string(nc - 1) + ": negative offset " + std::to_string(nconn));
    src.open_cells = [this, off, conn, nc, np, nconn] {
      return reader::offsetCellStream(cursor(*off, nc, "DataArray 'offsets'"), false,
                                      cursor(*conn, uint64_t(nconn), "DataArray 'connectivity'"), np);
    };
    src.open_types = [this, types, nc] { return cursor(*types, nc, "DataArray 'types'"); };
  }
  if (np > 0) {
    const ArrayDesc* pts = &*piece.coordinates;
    src.open_points = [this, pts, np] { return cursor(*pts, 3 * np, "DataArray 'Points'"); };
  }
  auto addField = [&](const ArrayDesc& a, bool point_data, uint64_t tuples,
                      std::optional<reader::RangeField>& slot) {
    if (!wantsField(a, point_data) || slot) return;
    const FieldInfo field{a.name, a.components, point_data};
    fields_.checkComponents(field, lineLoc(a.tag_offset));
    const ArrayDesc* ap = &a;
    const uint64_t n = tuples * uint64_t(a.components);
    slot =
        reader::RangeField{field, [this, ap, n] { return cursor(*ap, n, "DataArray '" + ap->name + "'"); }};
  };
  for (const auto& a : piece.point_data) addField(a, true, np, src.point_field);
  for (const auto& a : piece.cell_data) addField(a, false, nc, src.cell_field);
  part.first_local = std::min(first_cell_, nc);
  reader::readCellRange(src, first_cell_, cell_count_, fields_, part);
}

void VtuReader::readPiece(const PieceDesc& piece) {
  const uint64_t np = piece.points, nc = piece.cells;
  checkPieceCounts(piece);
  if (np > 0) {
    reader::ArrayCursor pts = cursor(*piece.coordinates, 3 * np, "DataArray 'Points'");
    part.points.reserve(np);
    glm::dvec3 point(0.0);
    pts.forEachRemaining([&](uint64_t i, auto v) {
      if constexpr (std::is_floating_point_v<decltype(v)>) {
        if (!std::isfinite(v))
          pts.failAt(i, "point " + std::to_string(i / 3) + " has a non-finite coordinate (" +
                            std::to_string(v) + ")");
      }
      point[int(i % 3)] = double(v);
      if (i % 3 == 2) part.points.push_back(point);
    });
  }
  if (nc > 0) {
    // XML offsets are the end of each cell's node list (no leading 0).
    reader::ArrayCursor off = cursor(cellArray(piece, "offsets"), nc, "DataArray 'offsets'");
    part.offsets.assign(1, 0);
    part.offsets.reserve(nc + 1);
    off.forEachRemaining([&](uint64_t c, auto v) {
      const int64_t x = int64_t(v);
      if (x < 0 || uint64_t(x) < part.offsets[c] || x - int64_t(part.offsets[c]) > 1000)
        off.failAt(c, "cell " + std::to_string(c) + ": offset " + std::to_string(x) +
                          " does not follow the previous offset " + std::to_string(part.offsets[c]));
      part.offsets.push_back(uint64_t(x));
    });
    const uint64_t nconn = part.offsets.back();
    reader::ArrayCursor conn = cursor(cellArray(piece, "connectivity"), nconn, "DataArray 'connectivity'");
    part.connectivity.reserve(nconn);
    conn.forEachRemaining([&](uint64_t i, auto v) {
      const int64_t x = int64_t(v);
      if (x < 0 || uint64_t(x) >= np) {
        const auto c =
            std::upper_bound(part.offsets.begin(), part.offsets.end(), i) - part.offsets.begin() - 1;
        conn.failAt(i, "cell " + std::to_string(c) + ": node index " + std::to_string(x) +
                           " out of range, the piece has " + std::to_string(np) + " points");
      }
      part.connectivity.push_back(uint32_t(x));
    });
    reader::ArrayCursor types = cursor(cellArray(piece, "types"), nc, "DataArray 'types'");
    part.types.reserve(nc);
    types.forEachRemaining([&](uint64_t c, auto v) {
      const int64_t x = int64_t(v);
      const auto t = reader::cellTypeFromVtk(x);
      if (!t) types.failAt(c, reader::unsupportedCellTypeMessage(c, x));
      const uint64_t nodes = part.offsets[c + 1] - part.offsets[c];
      if (nodes != uint64_t(nodeCount(*t))) types.failAt(c, reader::nodeCountMessage(c, x, nodes));
      if (x == reader::kVtkVoxel) reader::voxelToHexahedron(part.connectivity.data() + part.offsets[c]);
      part.types.push_back(*t);
    });
  }
  for (const auto& a : piece.point_data)
    if (wantsField(a, true)) readField(a, true, np);
  for (const auto& a : piece.cell_data)
    if (wantsField(a, false)) readField(a, false, nc);
}

void VtuReader::run() {
  info.path = file_.path();
  part.source = file_.path();
  parseStructure();
  if (pieces_.empty()) xml_.fail(0, "the <UnstructuredGrid> has no <Piece>");
  if (pieces_.size() > 1)
    failAtTag(pieces_[1].tag_offset,
              "the file has " + std::to_string(pieces_.size()) +
                  " <Piece> elements; only one piece per .vtu is supported (write one file "
                  "per piece and list them in a .pvtu)");
  if (describe_) {
    describePiece(pieces_[0]);
    info.fields = fields_.seen();
    return;
  }
  if (first_cell_ > 0 || cell_count_ < pieces_[0].cells) return readPieceRange(pieces_[0]);
  readPiece(pieces_[0]);
  fields_.finish(part, file_.path());
}

uint64_t VtuReader::cellCount() {
  parseStructure();
  if (pieces_.empty()) xml_.fail(0, "the <UnstructuredGrid> has no <Piece>");
  return pieces_[0].cells;
}

}  // namespace

Partition readVtu(const std::string& path, const ReadOptions& options) {
  VtuReader r(path, options, /*describe=*/false);
  r.run();
  return std::move(r.part);
}

uint64_t countVtuCells(const std::string& path) {
  VtuReader r(path, ReadOptions{}, /*describe=*/true);
  return r.cellCount();
}

PartitionInfo describeVtu(const std::string& path) {
  VtuReader r(path, ReadOptions{}, /*describe=*/true);
  r.run();
  return std::move(r.info);
}

std::vector<std::string> pvtuPieces(const std::string& path) {
  reader::MappedFile file(path);
  reader::XmlTokenizer xml(file.view(), path);
  reader::XmlTag tag;
  std::string_view between;
  bool seen_root = false;
  std::vector<std::string> pieces;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  while (xml.next(tag, between)) {
    if (tag.end_tag) continue;
    if (!seen_root) {
      if (tag.name != "VTKFile")
        xml.fail(tag.begin, "expected <VTKFile> as the root element, found <" + tag.name + ">");
      const auto* type = tag.attribute("type");
      if (!type || *type != "PUnstructuredGrid")
        xml.fail(tag.begin, "unsupported parallel dataset type '" + (type ? *type : std::string()) +
                                "'; a .pvtu must be a PUnstructuredGrid");
      seen_root = true;
    } else if (tag.name == "Piece") {
      const auto* src = tag.attribute("Source");
      if (!src || src->empty()) xml.fail(tag.begin, "<Piece> has no Source attribute");
      const std::filesystem::path p(*src);
      pieces.push_back((p.is_absolute() ? p : dir / p).lexically_normal().string());
    }
  }
  if (!seen_root) xml.fail(0, "not a VTK XML file: no <VTKFile> element");
  if (pieces.empty()) xml.fail(file.size(), "the .pvtu lists no <Piece Source=\"...\"/>");
  return pieces;
}

}  // namespace tessera
