#include "common/io/dataset.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <system_error>

#include "common/base/error.h"
#include "common/io/reader_support.h"
#include "common/io/vtk_legacy_reader.h"
#include "common/io/vtm_reader.h"
#include "common/io/vtu_reader.h"

namespace tessera {
namespace {

namespace fs = std::filesystem;

std::string extensionOf(const fs::path& p) {
  return reader::lowercase(p.extension().string());
}

bool isPartitionFile(const fs::path& p) {
  const std::string e = extensionOf(p);
  return e == ".vtk" || e == ".vtu";
}

// Natural order: digit runs compare by value, so processor2 sorts before processor10.
bool naturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      const std::string_view da(a.data() + is, ie - is), db(b.data() + js, je - js);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      // Equal values: fewer leading zeros first, for a total order.
      if (ie - i != je - j) return ie - i < je - j;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

void addPvtuPieces(const std::string& pvtu, std::vector<std::string>& out) {
  for (const auto& piece : pvtuPieces(pvtu)) {
    std::error_code ec;
    if (!fs::is_regular_file(piece, ec))
      throw InputError(reader::fileLoc(pvtu), "the piece '" + piece + "' it lists does not exist");
    if (!isPartitionFile(piece))
      throw InputError(reader::fileLoc(pvtu),
                       "the piece '" + piece + "' it lists is not a .vtu or .vtk file");
    out.push_back(piece);
  }
}

void addVtmLeaves(const std::string& vtm, std::vector<std::string>& out) {
  for (const auto& leaf : vtmLeaves(vtm)) {
    std::error_code ec;
    if (!fs::is_regular_file(leaf, ec))
      throw InputError(reader::fileLoc(vtm), "the leaf '" + leaf + "' it lists does not exist");
    out.push_back(leaf);
  }
}

// An index file (.pvtu or .vtm) names the partitions; anything else is one partition.
void addIndex(const std::string& path, std::vector<std::string>& out) {
  if (extensionOf(path) == ".vtm")
    addVtmLeaves(path, out);
  else
    addPvtuPieces(path, out);
}

void addDirectory(const std::string& dir, std::vector<std::string>& out) {
  std::vector<std::string> indexes, files;
  bool have_pvtu = false, have_vtm = false;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const fs::path& p = it->path();
    const std::string ext = extensionOf(p);
    if (ext == ".pvtu" || ext == ".vtm") {
      indexes.push_back(p.string());
      (ext == ".vtm" ? have_vtm : have_pvtu) = true;
    } else if (isPartitionFile(p)) {
      files.push_back(p.string());
    }
  }
  if (ec) throw InputError(reader::fileLoc(dir), "cannot list the directory: " + ec.message());
  if (indexes.size() == 1) return addIndex(indexes[0], out);
  if (indexes.size() > 1) {
    std::sort(indexes.begin(), indexes.end(), naturalLess);
    std::string names;
    for (const auto& p : indexes) names += (names.empty() ? "" : ", ") + fs::path(p).filename().string();
    const char* kind = have_pvtu && have_vtm ? ".pvtu and .vtm" : have_vtm ? ".vtm" : ".pvtu";
    throw InputError(reader::fileLoc(dir), std::string("the directory holds several ") + kind + " files (" +
                                               names + "); name the one to load");
  }
  if (files.empty())
    throw InputError(reader::fileLoc(dir), "the directory holds no .pvtu, .vtm, .vtu or .vtk files");
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return naturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  out.insert(out.end(), files.begin(), files.end());
}

}  // namespace

std::vector<PartitionSource> resolveDataset(const std::vector<std::string>& args) {
  if (args.empty()) throw InputError("no dataset given (--data FILE|DIR, repeatable)");
  std::vector<std::string> paths;
  std::vector<size_t> listed_by;  // per path: the argument that gave it (a file, an index or a directory)
  for (size_t a = 0; a < args.size(); listed_by.resize(paths.size(), a), ++a) {
    const std::string& arg = args[a];
    std::error_code ec;
    const auto status = fs::status(arg, ec);
    if (!fs::exists(status)) throw InputError(reader::fileLoc(arg), "no such file or directory");
    if (fs::is_directory(status)) {
      addDirectory(arg, paths);
      continue;
    }
    const std::string ext = extensionOf(arg);
    if (ext == ".pvtu" || ext == ".vtm")
      addIndex(arg, paths);
    else if (ext == ".vtk" || ext == ".vtu")
      paths.push_back(arg);
    else
      throw InputError(reader::fileLoc(arg),
                       "unknown extension '" + fs::path(arg).extension().string() +
                           "'; expected .vtk, .vtu, .pvtu, .vtm or a directory of them");
  }
  // The same file twice would render its cells twice with the same random numbers' keys shifted.
  // The message names the index files or directories that listed it, if they did.
  std::map<std::string, size_t> seen;  // canonical path -> its first position
  for (size_t i = 0; i < paths.size(); ++i) {
    std::error_code ec;
    const std::string key = fs::weakly_canonical(paths[i], ec).string();
    const auto [first, fresh] = seen.emplace(ec ? paths[i] : key, i);
    if (fresh) continue;
    const std::string &by_first = args[listed_by[first->second]], &by_second = args[listed_by[i]];
    std::string by;
    if (by_first != paths[first->second] || by_second != paths[i])
      by = by_first == by_second ? " (by " + by_first + ")"
                                 : " (by " + by_first + " and by " + by_second + ")";
    throw InputError(reader::fileLoc(paths[i]), "this partition file is listed twice" + by);
  }
  constexpr size_t kMaxPartitions = size_t(1) << 24;  // the partition half of GlobalCellId
  if (paths.size() > kMaxPartitions)
    throw InputError("the dataset has " + std::to_string(paths.size()) + " partition files; at most " +
                     std::to_string(kMaxPartitions) + " are supported");
  std::vector<PartitionSource> out;
  out.reserve(paths.size());
  for (size_t i = 0; i < paths.size(); ++i) out.push_back(PartitionSource{paths[i], uint32_t(i)});
  return out;
}

Partition readPartition(const PartitionSource& source, const ReadOptions& options) {
  const std::string ext = extensionOf(source.path);
  Partition p;
  if (ext == ".vtk")
    p = readVtkLegacy(source.path, options);
  else if (ext == ".vtu")
    p = readVtu(source.path, options);
  else
    throw InputError(reader::fileLoc(source.path),
                     "cannot read a '" + ext + "' file as a partition; expected .vtk or .vtu");
  p.index = source.index;
  // p.first_local is set by the reader: the range's first cell clamped to the file's cell count.
  return p;
}

uint64_t countCells(const PartitionSource& source) {
  const std::string ext = extensionOf(source.path);
  if (ext == ".vtk") return countVtkLegacyCells(source.path);
  if (ext == ".vtu") return countVtuCells(source.path);
  throw InputError(reader::fileLoc(source.path),
                   "cannot read a '" + ext + "' file as a partition; expected .vtk or .vtu");
}

PartitionInfo describePartition(const PartitionSource& source) {
  const std::string ext = extensionOf(source.path);
  if (ext == ".vtk") return describeVtkLegacy(source.path);
  if (ext == ".vtu") return describeVtu(source.path);
  throw InputError(reader::fileLoc(source.path),
                   "cannot read a '" + ext + "' file as a partition; expected .vtk or .vtu");
}

}  // namespace tessera
