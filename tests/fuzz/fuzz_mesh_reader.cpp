// Fuzz target for one partition reader (built twice: TESSERA_FUZZ_EXT ".vtk" for the legacy reader,
// ".vtu" for the XML reader): the input is a file; describe, count, whole and cell-range reads must
// give an InputError naming the file or a partition the renderer can index safely, and a range read
// that succeeds must equal that range of the whole read.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "common/io/dataset.h"
#include "common/model/mesh.h"
#include "fuzz_support.h"

using namespace tessera;

namespace {

const char* const kName = "input" TESSERA_FUZZ_EXT;

// The invariants every consumer of a Partition relies on.
void checkPartition(const Partition& p, bool field_asked, bool allow_nonfinite, const char* what) {
  const auto bad = [&](const std::string& why) { fuzz::finding(std::string(what) + ": " + why); };
  if (p.offsets.size() != p.types.size() + 1) bad("offsets.size() != cells + 1");
  if (p.offsets.front() != 0) bad("offsets[0] != 0");
  if (p.offsets.back() != p.connectivity.size()) bad("offsets.back() != connectivity.size()");
  for (size_t c = 0; c < p.types.size(); ++c) {
    const int n = nodeCount(p.types[c]);
    if (n == 0) bad("cell " + std::to_string(c) + " has an unknown type");
    if (p.offsets[c + 1] < p.offsets[c] || p.offsets[c + 1] - p.offsets[c] != uint64_t(n))
      bad("cell " + std::to_string(c) + " has the wrong node count");
  }
  for (uint32_t node : p.connectivity)
    if (node >= p.points.size()) bad("node index " + std::to_string(node) + " >= points");
  // FORMATS.md: non-finite coordinates are always refused, non-finite field values unless allowed.
  for (const glm::dvec3& x : p.points)
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) bad("a non-finite point");
  if (!allow_nonfinite)
    for (float v : p.scalars)
      if (!std::isfinite(v)) bad("a non-finite field value although they were not allowed");
  if (field_asked ? p.scalars.size() != p.points.size() : !p.scalars.empty())
    bad("scalars.size() " + std::to_string(p.scalars.size()) + " for " + std::to_string(p.points.size()) +
        " points");
}

bool samePartition(const Partition& a, const Partition& b) {
  return a.first_local == b.first_local && a.points == b.points && a.types == b.types &&
         a.offsets == b.offsets && a.connectivity == b.connectivity &&
         std::equal(a.scalars.begin(), a.scalars.end(), b.scalars.begin(), b.scalars.end(),
                    [](float x, float y) { return x == y || (x != x && y != y); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::writeInput(data, size, kName);
  const PartitionSource source{path, 0};

  uint64_t counted = 0;
  const bool have_count = fuzz::expectInputError(path, [&] { counted = countCells(source); });
  PartitionInfo info;
  const bool described = fuzz::expectInputError(path, [&] { info = describePartition(source); });

  // The first field the file lists (the renderer's default), else geometry only; non-finite values kept
  // on odd-sized inputs so both settings are reached.
  ReadOptions options;
  if (described && !info.fields.empty()) options.field = info.fields.front().name;
  options.allow_nonfinite = size % 2 == 1;
  const bool field_asked = !options.field.empty();

  Partition whole;
  const bool read = fuzz::expectInputError(path, [&] { whole = readPartition(source, options); });
  if (read) {
    checkPartition(whole, field_asked, options.allow_nonfinite, "whole read");
    // The header counts the other entry points report agree with what was read.
    if (have_count && counted != whole.cellCount())
      fuzz::finding("countCells says " + std::to_string(counted) + " cells, the read has " +
                    std::to_string(whole.cellCount()));
    if (described && (info.cells != whole.cellCount() || info.points != whole.points.size()))
      fuzz::finding("describePartition's counts differ from the read's");
  }

  ReadOptions range = options;
  range.first_cell = 1;
  range.cell_count = 2;
  Partition part;
  if (fuzz::expectInputError(path, [&] { part = readPartition(source, range); })) {
    checkPartition(part, field_asked, options.allow_nonfinite, "range read");
    if (read && !samePartition(part, extractCells(whole, 1, 2)))
      fuzz::finding("the range read of cells [1, 3) differs from those cells of the whole read");
  }
  return 0;
}
