// `tessera info`: describes a dataset per partition file and in total: points, cells by type, fields,
// bounds, and (with --field) the field's range. Also a quick check that every file reads cleanly.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>

#include "common/base/error.h"
#include "common/io/dataset.h"
#include "display/app/args.h"
#include "display/app/commands.h"

namespace tessera::cli {
namespace {

std::string cellsText(uint64_t cells, const std::map<CellType, uint64_t>& by_type) {
  std::string s = std::to_string(cells);
  std::string parts;
  for (const auto& [t, n] : by_type)
    parts += (parts.empty() ? "" : ", ") + std::string(cellTypeName(t)) + " " + std::to_string(n);
  return s + (parts.empty() ? "" : " (" + parts + ")");
}

void printBounds(const Bounds& b) {
  if (b.empty()) {
    std::printf("    bounds   empty\n");
    return;
  }
  std::printf("    bounds   x [%.6g, %.6g]  y [%.6g, %.6g]  z [%.6g, %.6g]  (diagonal %.6g)\n", b.lo.x,
              b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z, b.diagonal());
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  uint64_t nonfinite = 0;
  void add(float v) {
    if (!std::isfinite(v)) {
      ++nonfinite;
      return;
    }
    lo = std::min(lo, double(v));
    hi = std::max(hi, double(v));
  }
  void add(const Range& r) {
    lo = std::min(lo, r.lo);
    hi = std::max(hi, r.hi);
    nonfinite += r.nonfinite;
  }
};

void printRange(const std::string& field, const Range& r) {
  if (r.lo > r.hi)
    std::printf("    field    %s: no finite values", field.c_str());
  else
    std::printf("    field    %s: min %.9g, max %.9g", field.c_str(), r.lo, r.hi);
  if (r.nonfinite) std::printf(", %llu non-finite values", (unsigned long long)r.nonfinite);
  std::printf("\n");
}

}  // namespace

int runInfo(int argc, char** argv) {
  Args args("info", "tessera info --data PATH [--data PATH ...] [--field NAME]",
            "Describes a dataset: its partition files, points, cells by type, fields (point or cell data, "
            "number of\n"
            "components), bounds, and with --field the range of that field (vectors as magnitude, cell data\n"
            "averaged onto the nodes, as the renderer will see it).");
  args.option("data", "PATH", "a .vtk, .vtu or .pvtu file, or a directory of them (repeatable)", "", true)
      .option("field", "NAME", "also read this field and print its min/max")
      .flag("allow-nonfinite", "count NaN/Inf field values instead of rejecting them");
  if (!args.parse(argc, argv, 2)) return 0;
  if (!args.has("data")) throw InputError("info: missing --data PATH\n" + args.help());

  const auto sources = resolveDataset(args.getAll("data"));
  ReadOptions options;
  options.field = args.get("field");
  options.allow_nonfinite = args.has("allow-nonfinite");

  uint64_t total_points = 0, total_cells = 0, total_bytes = 0;
  std::map<CellType, uint64_t> total_by_type;
  Bounds total_bounds;
  Range total_range;
  double read_seconds = 0.0;
  std::printf("dataset: %zu partition file%s\n", sources.size(), sources.size() == 1 ? "" : "s");
  for (const auto& src : sources) {
    const PartitionInfo info = describePartition(src);
    const auto t0 = std::chrono::steady_clock::now();
    const Partition part = readPartition(src, options);
    read_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::error_code ec;
    total_bytes += uint64_t(std::filesystem::file_size(src.path, ec));

    std::printf("[%u] %s\n", src.index, src.path.c_str());
    std::printf("    points   %llu\n", (unsigned long long)info.points);
    std::printf("    cells    %s\n", cellsText(info.cells, info.cells_by_type).c_str());
    std::string fields;
    for (const auto& f : info.fields)
      fields += (fields.empty() ? "" : ", ") + f.name + " (" + (f.point_data ? "point" : "cell") +
                (f.components == 1 ? "" : ", " + std::to_string(f.components) + " components") + ")";
    std::printf("    fields   %s\n", fields.empty() ? "none" : fields.c_str());
    const Bounds b = part.bounds();
    printBounds(b);
    if (!options.field.empty()) {
      Range r;
      for (float v : part.scalars) r.add(v);
      printRange(options.field, r);
      total_range.add(r);
    }
    total_points += info.points;
    total_cells += info.cells;
    for (const auto& [t, n] : info.cells_by_type) total_by_type[t] += n;
    total_bounds.extend(b);
  }
  std::printf("total\n");
  std::printf("    points   %llu (nodes on partition interfaces count once per file)\n",
              (unsigned long long)total_points);
  std::printf("    cells    %s\n", cellsText(total_cells, total_by_type).c_str());
  printBounds(total_bounds);
  if (!options.field.empty()) printRange(options.field, total_range);
  std::printf("    read     %.1f MB in %.3f s (%.0f MB/s)\n", double(total_bytes) * 1e-6, read_seconds,
              double(total_bytes) * 1e-6 / std::max(read_seconds, 1e-9));
  return 0;
}

}  // namespace tessera::cli
