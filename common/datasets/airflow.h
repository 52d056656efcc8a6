// The built-in synthetic dataset: a CFD-like airflow through a channel that narrows between two
// obstacles (a jet through the gap, vortices behind it, pressure maxima on the obstacle faces), on a
// curvilinear hexahedral mesh whose cells in the narrow gap are subdivided 8x or 27x, as the seed
// paper's mesh was. Fields: "pressure" (scalar) and "velocity" (vector). Deterministic.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "common/model/mesh.h"

namespace tessera {

enum class AirflowCellType { Hex, Tet, Mixed };

struct AirflowParams {
  uint64_t cells = 200000;  // target total cell count (the result is close to it, not exact)
  int parts = 16;           // number of partitions / .vtu pieces
  AirflowCellType cell_type = AirflowCellType::Hex;
  int refine = 2;  // subdivision of the gap cells per axis: 2 (8x) or 3 (27x)
};

// Partition `part` (0-based) with `field` loaded: "pressure", "velocity" (as magnitude) or "" (none).
Partition makeAirflowPartition(const AirflowParams& params, int part, const std::string& field);

// Cells of each type the dataset has in total (computed from the layout, without generating it).
std::map<CellType, uint64_t> airflowCellCounts(const AirflowParams& params);

// Writes <out_dir>/airflow.pvtu and <out_dir>/airflow_<part>.vtu (binary appended, zlib-compressed),
// with point fields "pressure" and "velocity". Creates out_dir. Returns the .pvtu path.
std::string writeAirflow(const AirflowParams& params, const std::string& out_dir);

}  // namespace tessera
