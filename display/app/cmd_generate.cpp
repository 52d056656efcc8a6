// `tessera generate`: writes the built-in synthetic airflow dataset as a .pvtu and its .vtu pieces, so
// that demos and benchmarks need no download.
#include <chrono>
#include <cstdio>
#include <string>

#include "common/base/error.h"
#include "common/datasets/airflow.h"
#include "display/app/args.h"
#include "display/app/commands.h"

namespace tessera::cli {

namespace {

AirflowCellType parseCellType(const std::string& s) {
  if (s == "hex") return AirflowCellType::Hex;
  if (s == "tet") return AirflowCellType::Tet;
  if (s == "mixed") return AirflowCellType::Mixed;
  throw InputError("generate: option '--cell-type' expects hex, tet or mixed, found '" + s + "'");
}

}  // namespace

int runGenerate(int argc, char** argv) {
  Args args(
      "generate",
      "tessera generate --out DIR [--kind airflow] [--cells N] [--parts P] [--cell-type hex|tet|mixed] "
      "[--refine 2|3]",
      "Writes the synthetic airflow dataset (a jet through a narrowing channel, vortices behind it; fields "
      "pressure and velocity) as DIR/airflow.pvtu and one zlib-compressed .vtu piece per partition.");
  args.option("kind", "KIND", "dataset to generate; only 'airflow' exists", "airflow")
      .option("cells", "N", "target total cell count (the result is within a few percent)", "200000")
      .option("parts", "P", "number of partitions (.vtu pieces)", "16")
      .option("cell-type", "TYPE", "hex, tet (6 per hexahedron) or mixed (all four types)", "hex")
      .option("refine", "R", "subdivision per axis of the cells in the narrow gap: 2 (8x) or 3 (27x)", "2")
      .option("out", "DIR", "output directory (created if missing); required");
  if (!args.parse(argc, argv, 2)) return 0;

  if (args.get("kind") != "airflow")
    throw InputError("generate: option '--kind' expects airflow, found '" + args.get("kind") + "'");
  if (!args.has("out")) throw InputError("generate: option '--out DIR' is required");
  const long long cells = args.getInt("cells");
  if (cells < 1)
    throw InputError("generate: option '--cells' expects a positive count, found " + std::to_string(cells));
  const long long parts = args.getInt("parts");
  const long long refine = args.getInt("refine");
  if (parts < 1 || parts > (1 << 24) - 1)
    throw InputError("generate: option '--parts' expects 1 to 16777215, found " + std::to_string(parts));
  if (refine != 2 && refine != 3)
    throw InputError("generate: option '--refine' expects 2 or 3, found " + std::to_string(refine));

  AirflowParams params;
  params.cells = uint64_t(cells);
  params.parts = int(parts);
  params.refine = int(refine);
  params.cell_type = parseCellType(args.get("cell-type"));

  const auto start = std::chrono::steady_clock::now();
  const std::string pvtu = writeAirflow(params, args.get("out"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  uint64_t total = 0;
  std::printf("%s\n", pvtu.c_str());
  for (const auto& [type, n] : airflowCellCounts(params)) {
    std::printf("  %-12s %llu\n", cellTypeName(type), static_cast<unsigned long long>(n));
    total += n;
  }
  std::printf("  %-12s %llu in %d partitions\n", "total", static_cast<unsigned long long>(total),
              params.parts);
  std::printf("  time         %.2f s\n", seconds);
  return 0;
}

}  // namespace tessera::cli
