#include "common/io/reader_support.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace tessera::reader {

MappedFile::MappedFile(const std::string& path, bool prefault) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(fileLoc(path), std::string("cannot open file: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(fileLoc(path), "not a regular file");
  }
  size_ = size_t(st.st_size);
  if (size_ > 0) {
    mapping_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | (prefault ? MAP_POPULATE : 0), fd, 0);
    if (mapping_ == MAP_FAILED) {
      mapping_ = nullptr;
      ::close(fd);
      throw InputError(fileLoc(path), std::string("cannot map file: ") + std::strerror(errno));
    }
    // The readers walk the file front to back once.
    ::madvise(mapping_, size_, MADV_SEQUENTIAL);
    data_ = static_cast<const char*>(mapping_);
  } else {
    data_ = "";
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (mapping_) ::munmap(mapping_, size_);
}

void MappedFile::dropPages(const char* begin, const char* end) const {
  const auto page = uintptr_t(::sysconf(_SC_PAGESIZE));
  const uintptr_t lo = (uintptr_t(std::max(begin, data_)) + page - 1) / page * page;
  const uintptr_t hi = uintptr_t(std::min(end, data_ + size_)) / page * page;
  if (mapping_ && hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
}

int64_t lineOf(std::string_view text, size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + std::count(text.begin(), text.begin() + ptrdiff_t(offset), '\n');
}

size_t valueSize(ValueType t) {
  switch (t) {
    case ValueType::Int8:
    case ValueType::UInt8:
      return 1;
    case ValueType::Int16:
    case ValueType::UInt16:
      return 2;
    case ValueType::Int32:
    case ValueType::UInt32:
    case ValueType::Float32:
      return 4;
    case ValueType::Int64:
    case ValueType::UInt64:
    case ValueType::Float64:
      return 8;
  }
  return 1;
}

bool isFloat(ValueType t) {
  return t == ValueType::Float32 || t == ValueType::Float64;
}

const char* valueTypeName(ValueType t) {
  switch (t) {
    case ValueType::Int8:
      return "Int8";
    case ValueType::UInt8:
      return "UInt8";
    case ValueType::Int16:
      return "Int16";
    case ValueType::UInt16:
      return "UInt16";
    case ValueType::Int32:
      return "Int32";
    case ValueType::UInt32:
      return "UInt32";
    case ValueType::Int64:
      return "Int64";
    case ValueType::UInt64:
      return "UInt64";
    case ValueType::Float32:
      return "Float32";
    case ValueType::Float64:
      return "Float64";
  }
  return "?";
}

std::optional<CellType> cellTypeFromVtk(int64_t vtk_type) {
  switch (vtk_type) {
    case 10:
      return CellType::Tetra;
    case kVtkVoxel:
    case 12:
      return CellType::Hexahedron;
    case 13:
      return CellType::Wedge;
    case 14:
      return CellType::Pyramid;
    default:
      return std::nullopt;
  }
}

namespace {
const char* vtkTypeName(int64_t t) {
  switch (t) {
    case 1:
      return "vertex";
    case 2:
      return "poly-vertex";
    case 3:
      return "line";
    case 4:
      return "poly-line";
    case 5:
      return "triangle";
    case 6:
      return "triangle strip";
    case 7:
      return "polygon";
    case 8:
      return "pixel";
    case 9:
      return "quad";
    case 10:
      return "tetrahedron";
    case 11:
      return "voxel";
    case 12:
      return "hexahedron";
    case 13:
      return "wedge";
    case 14:
      return "pyramid";
    case 24:
      return "quadratic tetrahedron";
    case 25:
      return "quadratic hexahedron";
    case 42:
      return "polyhedron";
    default:
      return nullptr;
  }
}
}  // namespace

std::string unsupportedCellTypeMessage(uint64_t cell, int64_t vtk_type) {
  std::string s = "cell " + std::to_string(cell) + " has VTK cell type " + std::to_string(vtk_type);
  if (const char* n = vtkTypeName(vtk_type)) s += std::string(" (") + n + ")";
  return s +
         ", which is not supported; supported types: 10 (tetrahedron), 11 (voxel), 12 (hexahedron), "
         "13 (wedge), 14 (pyramid)";
}

std::string nodeCountMessage(uint64_t cell, int64_t vtk_type, uint64_t nodes) {
  const auto t = cellTypeFromVtk(vtk_type);
  return "cell " + std::to_string(cell) + " (" + vtkTypeName(vtk_type) + ") has " + std::to_string(nodes) +
         " nodes, expected " + std::to_string(t ? nodeCount(*t) : 0);
}

void voxelToHexahedron(uint32_t* n) {
  // Voxel nodes run x fastest; the hexahedron walks each face around: swap 2<->3 and 6<->7.
  std::swap(n[2], n[3]);
  std::swap(n[6], n[7]);
}

void countCellType(PartitionInfo& info, CellType t) {
  ++info.cells_by_type[t];
}

bool FieldSelector::wants(const FieldInfo& field) {
  seen_.push_back(field);
  if (options_.field.empty() || field.name != options_.field) return false;
  // The first array of a kind wins; point data is preferred over cell data in finish().
  return field.point_data ? !point_values_ : !cell_values_;
}

void FieldSelector::skipUnrenderable(const std::string& name, const std::string& type_name,
                                     const FileLoc& loc) const {
  if (options_.field.empty() || name != options_.field) return;
  throw InputError(loc, "field '" + name + "' is an array of type '" + type_name +
                            "', which cannot be rendered; only numeric arrays can");
}

void FieldSelector::checkComponents(const FieldInfo& field, const FileLoc& loc) const {
  if (field.components == 1 || field.components == 3) return;
  throw InputError(loc, "field '" + field.name + "' has " + std::to_string(field.components) +
                            " components; only scalars (1) and vectors (3, read as their magnitude) can be "
                            "rendered");
}

void FieldSelector::store(const FieldInfo& field, std::vector<float> values) {
  (field.point_data ? point_values_ : cell_values_) = std::move(values);
}

void FieldSelector::finish(Partition& part, const std::string& path) {
  if (options_.field.empty()) return;
  if (point_values_) {
    part.scalars = std::move(*point_values_);
  } else if (cell_values_) {
    part.scalars = cellToPointAverage(part, *cell_values_);
  } else {
    throw InputError(fileLoc(path),
                     "no field named '" + options_.field +
                         "' in point or cell data; fields in this file: " + fieldListText(seen_));
  }
  point_values_.reset();
  cell_values_.reset();
}

void reduceToScalars(std::vector<float>& v, int components) {
  if (components == 1) return;
  const size_t n = v.size() / size_t(components);
  for (size_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (int c = 0; c < components; ++c) {
      const double x = v[i * size_t(components) + size_t(c)];
      s += x * x;
    }
    v[i] = float(std::sqrt(s));
  }
  v.resize(n);
  v.shrink_to_fit();
}

std::vector<float> cellToPointAverage(const Partition& part, std::span<const float> cell_values) {
  std::vector<double> sum(part.points.size(), 0.0);
  std::vector<uint32_t> count(part.points.size(), 0);
  for (size_t c = 0; c < part.cellCount(); ++c) {
    for (uint32_t n : part.cellNodes(c)) {
      sum[n] += cell_values[c];
      ++count[n];
    }
  }
  std::vector<float> out(part.points.size(), 0.0f);
  for (size_t i = 0; i < out.size(); ++i)
    if (count[i] > 0) out[i] = float(sum[i] / count[i]);
  return out;
}

std::string fieldListText(const std::vector<FieldInfo>& fields) {
  if (fields.empty()) return "none";
  std::string s;
  for (const auto& f : fields) {
    if (!s.empty()) s += ", ";
    s += f.name + (f.point_data ? " (point data, " : " (cell data, ") + std::to_string(f.components) +
         (f.components == 1 ? " component)" : " components)");
  }
  return s;
}

std::string printable(std::string_view tok) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (char c : tok.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127) {
      s += c;
    } else {
      s += "\\x";
      s += hex[u >> 4];
      s += hex[u & 15];
    }
  }
  if (tok.size() > 40) s += "...";
  return s;
}

std::string lowercase(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = char(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

}  // namespace tessera::reader
