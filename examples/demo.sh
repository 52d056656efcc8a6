#!/usr/bin/env bash
# The demo: writes the built-in synthetic airflow dataset (16 partitions) and renders its pressure
# field to a poster PNG. Usage: examples/demo.sh <tessera binary> [extra render options]
set -euo pipefail
bin=$1
shift
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${TESSERA_DEMO_DIR:-$root/out}
mkdir -p "$out"
if [ ! -f "$out/airflow/airflow.pvtu" ]; then
  "$bin" generate --kind airflow --cells 200000 --parts 16 --out "$out/airflow"
fi
"$bin" render --data "$out/airflow/airflow.pvtu" --field pressure --tf "$root/examples/tf/pressure.json" \
  --size 1600x900 --level 2 --repeat 4 --azimuth 30 --elevation 20 --out "$out/demo-poster.png" "$@"
echo "demo: wrote $out/demo-poster.png"
