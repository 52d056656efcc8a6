#!/usr/bin/env bash
# The demo: writes the built-in synthetic airflow dataset (16 partitions) and renders its pressure field
# through the distributed wall pipeline (master + 2 display ranks + 2 compute ranks under mpirun) on the
# 2x2 test wall, writing the poster PNG, the tile PNGs and the statistics CSV. With a display (DISPLAY
# set) the four tile windows open and stay up for a few seconds.
# Usage: examples/demo.sh <tessera binary> [extra render options]
set -euo pipefail
bin=$1
shift
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${TESSERA_DEMO_DIR:-$root/out}
mkdir -p "$out"
if [ ! -f "$out/airflow/airflow.pvtu" ]; then
  "$bin" generate --kind airflow --cells 200000 --parts 16 --out "$out/airflow"
fi
hold=0
[ -n "${DISPLAY:-}" ] && hold=${TESSERA_DEMO_HOLD:-10}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpirun --oversubscribe -np 5 "$bin" render --wall "$root/wallconfig/examples/wall-2x2.json" \
  --data "$out/airflow/airflow.pvtu" --field pressure --tf "$root/examples/tf/pressure.json" \
  --level 2 --repeat 4 --azimuth 30 --elevation 25 --zoom 1.6 --hold "$hold" \
  --poster "$out/demo-poster.png" --tiles-dir "$out/demo-tiles" --stats "$out/demo-stats.csv" "$@"
echo "demo: wrote $out/demo-poster.png, $out/demo-tiles/ and $out/demo-stats.csv"
