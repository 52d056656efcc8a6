#include "common/io/cell_range.h"

#include <algorithm>
#include <cmath>

namespace tessera::reader {
namespace {

// The largest node list a cell may declare (as the whole-file readers check).
constexpr int64_t kMaxCellNodes = 1000;

class OffsetCellStream final : public CellStream {
 public:
  OffsetCellStream(ArrayCursor offsets, bool zero, ArrayCursor conn, uint64_t points)
      : off_(std::move(offsets)), conn_(std::move(conn)), zero_(zero), points_(points) {}

  void skipTo(uint64_t c) override {
    if (c <= cell_) return;
    cell_ = c;
    started_ = false;
  }

  void next(std::vector<uint32_t>& nodes) override {
    if (!started_) start();
    last_ = &off_;
    const int64_t end = off_.nextInt();
    if (end < 0 || uint64_t(end) < start_ || uint64_t(end) - start_ > uint64_t(kMaxCellNodes))
      off_.fail("cell " + std::to_string(cell_) + ": offset " + std::to_string(end) +
                " does not follow the previous offset " + std::to_string(start_));
    if (uint64_t(end) > conn_.size())
      off_.fail("cell " + std::to_string(cell_) + ": offset " + std::to_string(end) +
                " is beyond the connectivity size " + std::to_string(conn_.size()));
    nodes.clear();
    last_ = &conn_;
    for (uint64_t k = start_; k < uint64_t(end); ++k) {
      const int64_t x = conn_.nextInt();
      if (x < 0 || uint64_t(x) >= points_)
        conn_.fail("cell " + std::to_string(cell_) + ": node index " + std::to_string(x) +
                   " out of range, the file has " + std::to_string(points_) + " points");
      nodes.push_back(uint32_t(x));
    }
    start_ = uint64_t(end);
    ++cell_;
  }

  void fail(const std::string& message) const override { last_->fail(message); }

 private:
  // Reads where the node list of cell_ begins and moves the connectivity cursor there.
  void start() {
    last_ = &off_;
    if (zero_) {
      off_.skipTo(cell_);
      const int64_t s = off_.nextInt();
      if (cell_ == 0 && s != 0) off_.fail("OFFSETS must start with 0, found " + std::to_string(s));
      if (s < 0) off_.fail("cell " + std::to_string(cell_) + ": negative offset " + std::to_string(s));
      start_ = uint64_t(s);
    } else if (cell_ == 0) {
      start_ = 0;
    } else {
      off_.skipTo(cell_ - 1);
      const int64_t s = off_.nextInt();
      if (s < 0) off_.fail("cell " + std::to_string(cell_ - 1) + ": negative offset " + std::to_string(s));
      start_ = uint64_t(s);
    }
    conn_.skipTo(start_);
    started_ = true;
  }

  ArrayCursor off_, conn_;
  bool zero_;
  uint64_t points_;
  uint64_t cell_ = 0, start_ = 0;
  bool started_ = false;
  const ArrayCursor* last_ = &off_;
};

class ClassicCellStream final : public CellStream {
 public:
  ClassicCellStream(ArrayCursor cells, uint64_t ncells, uint64_t points)
      : cur_(std::move(cells)), ncells_(ncells), points_(points) {}

  void skipTo(uint64_t c) override {
    // Counts are inline, so the cells before c are walked (their nodes are skipped, not decoded).
    while (cell_ < c) {
      const uint64_t n = count();
      cur_.skipTo(cur_.position() + n);
      ++cell_;
    }
  }

  void next(std::vector<uint32_t>& nodes) override {
    const uint64_t n = count();
    nodes.clear();
    for (uint64_t k = 0; k < n; ++k) {
      const int64_t x = cur_.nextInt();
      if (x < 0 || uint64_t(x) >= points_)
        cur_.fail("cell " + std::to_string(cell_) + ": node index " + std::to_string(x) +
                  " out of range, the file has " + std::to_string(points_) + " points");
      nodes.push_back(uint32_t(x));
    }
    ++cell_;
  }

  void fail(const std::string& message) const override { cur_.fail(message); }

 private:
  uint64_t count() {
    if (cell_ >= ncells_ || cur_.position() >= cur_.size())
      cur_.fail("CELLS " + std::to_string(ncells_) + " " + std::to_string(cur_.size()) +
                ": the values end at cell " + std::to_string(cell_) + " (wrong size or counts)");
    const int64_t v = cur_.nextInt();
    if (v < 0 || v > kMaxCellNodes)
      cur_.fail("cell " + std::to_string(cell_) + ": invalid node count " + std::to_string(v));
    if (cur_.position() + uint64_t(v) > cur_.size())
      cur_.fail("cell " + std::to_string(cell_) + ": its " + std::to_string(v) +
                " nodes run past the CELLS size " + std::to_string(cur_.size()));
    return uint64_t(v);
  }

  ArrayCursor cur_;
  uint64_t ncells_, points_;
  uint64_t cell_ = 0;
};

// One tuple of a field array as the scalar a whole read stores: the float value, or the magnitude
// of the float components computed in double (as reduceToScalars does).
float nextScalar(ArrayCursor& values, const FieldInfo& field, uint64_t tuple, bool allow_nonfinite) {
  double s = 0.0;
  float first = 0.0f;
  for (int k = 0; k < field.components; ++k) {
    const double v = values.nextReal();
    const float f = float(v);
    if (!allow_nonfinite && !std::isfinite(f))
      values.fail(std::string(field.point_data ? "point " : "cell ") + std::to_string(tuple) + ": field '" +
                  field.name + "' has the non-finite value " + std::to_string(v) +
                  " (NaN/Inf are rejected unless allowed)");
    const double x = f;
    s += x * x;
    if (k == 0) first = f;
  }
  return field.components == 1 ? first : float(std::sqrt(s));
}

}  // namespace

std::unique_ptr<CellStream> offsetCellStream(ArrayCursor offsets, bool offsets_start_with_zero,
                                             ArrayCursor connectivity, uint64_t points) {
  return std::make_unique<OffsetCellStream>(std::move(offsets), offsets_start_with_zero,
                                            std::move(connectivity), points);
}

std::unique_ptr<CellStream> classicCellStream(ArrayCursor cells, uint64_t ncells, uint64_t points) {
  return std::make_unique<ClassicCellStream>(std::move(cells), ncells, points);
}

void readCellRange(const RangeSources& src, uint64_t first, uint64_t count, FieldSelector& fields,
                   Partition& part) {
  const uint64_t nc = src.cells, np = src.points;
  first = std::min(first, nc);
  const uint64_t last = first + std::min(count, nc - first);
  part.types.clear();
  part.offsets.assign(1, 0);
  part.connectivity.clear();
  part.points.clear();
  part.scalars.clear();

  // 1. The range's cells, with their nodes as file node ids.
  if (last > first) {
    part.types.reserve(last - first);
    part.offsets.reserve(last - first + 1);
    auto cells = src.open_cells();
    ArrayCursor types = src.open_types();
    cells->skipTo(first);
    types.skipTo(first);
    std::vector<uint32_t> nodes;
    for (uint64_t c = first; c < last; ++c) {
      cells->next(nodes);
      const int64_t x = types.nextInt();
      const auto t = cellTypeFromVtk(x);
      if (!t) types.fail(unsupportedCellTypeMessage(c, x));
      if (nodes.size() != size_t(nodeCount(*t))) types.fail(nodeCountMessage(c, x, nodes.size()));
      if (x == kVtkVoxel) voxelToHexahedron(nodes.data());
      part.connectivity.insert(part.connectivity.end(), nodes.begin(), nodes.end());
      part.offsets.push_back(part.connectivity.size());
      part.types.push_back(*t);
    }
  }

  // 2. The nodes they use, in increasing file order; the connectivity renumbered onto them.
  std::vector<uint32_t> used(part.connectivity);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  used.shrink_to_fit();
  for (auto& n : part.connectivity)
    n = uint32_t(std::lower_bound(used.begin(), used.end(), n) - used.begin());

  // 3. Their coordinates, streaming the points array and skipping what no cell of the range uses.
  if (!used.empty()) {
    part.points.reserve(used.size());
    ArrayCursor pts = src.open_points();
    for (uint32_t n : used) {
      pts.skipTo(3 * uint64_t(n));
      glm::dvec3 p;
      for (int k = 0; k < 3; ++k) {
        p[k] = pts.nextReal();
        if (isFloat(pts.type()) && !std::isfinite(p[k]))
          pts.fail("point " + std::to_string(n) + " has a non-finite coordinate (" + std::to_string(p[k]) +
                   ")");
      }
      part.points.push_back(p);
    }
  }

  // 4. The field on those nodes.
  const bool allow_nonfinite = fields.allowNonfinite();
  if (src.point_field) {
    const FieldInfo& f = src.point_field->info;
    ArrayCursor values = src.point_field->open();
    part.scalars.reserve(used.size());
    for (uint32_t n : used) {
      values.skipTo(uint64_t(n) * uint64_t(f.components));
      part.scalars.push_back(nextScalar(values, f, n, allow_nonfinite));
    }
  } else if (src.cell_field) {
    // The average over every cell of the file around each node, summed in cell order in double as
    // cellToPointAverage does, so split and whole reads give the same bits. One pass over the
    // connectivity and the cell values; a bit per file node says which nodes are kept.
    const FieldInfo& f = src.cell_field->info;
    std::vector<bool> kept(np, false);
    for (uint32_t n : used) kept[n] = true;
    std::vector<double> sum(used.size(), 0.0);
    std::vector<uint32_t> touching(used.size(), 0);
    if (!used.empty()) {
      auto cells = src.open_cells();
      ArrayCursor values = src.cell_field->open();
      std::vector<uint32_t> nodes;
      for (uint64_t c = 0; c < nc; ++c) {
        cells->next(nodes);
        const float s = nextScalar(values, f, c, allow_nonfinite);
        for (uint32_t n : nodes) {
          if (!kept[n]) continue;
          const size_t k = size_t(std::lower_bound(used.begin(), used.end(), n) - used.begin());
          sum[k] += s;
          ++touching[k];
        }
      }
    }
    part.scalars.assign(used.size(), 0.0f);
    for (size_t k = 0; k < used.size(); ++k)
      if (touching[k] > 0) part.scalars[k] = float(sum[k] / touching[k]);
  } else {
    fields.finish(part, src.path);  // throws the "no field named ..." error when one was asked for
  }
}

}  // namespace tessera::reader
