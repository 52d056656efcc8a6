#!/usr/bin/env bash
# One scene, one set of rules: every invalid scene option and dataset gets the same exit status (2) and
# the same message from every path: `render` in one process, `render --wall` as threads of one process,
# and `render --wall` under mpirun. No path may crash on any of them.
# Usage: scene_parity.sh <tessera binary> <work dir>
set -uo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail=0

"$bin" generate --kind airflow --cells 3000 --parts 2 --out "$work/air" >/dev/null
data=(--data "$work/air/airflow.pvtu")
cat >"$work/wall.json" <<JSON
{"grid": {"columns": 2, "rows": 1, "tile_width": 40, "tile_height": 30, "bezel_x": 0, "bezel_y": 0},
 "windows": {"mode": "none"}, "display_ranks": {"count": 1}}
JSON
# A dataset without any field, one without cells, a truncated one; a camera file; bad TFs.
printf '# vtk DataFile Version 3.0\nno field\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n' >"$work/nofield.vtk"
printf '# vtk DataFile Version 3.0\nno cells\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 0 float\nCELLS 0 0\nCELL_TYPES 0\nPOINT_DATA 0\nSCALARS s float\nLOOKUP_TABLE default\n' >"$work/nocells.vtk"
piece=$(ls "$work/air"/*.vtu | sort | head -n 1)
cp "$work/air/airflow.pvtu" "$work/air/truncated.pvtu"
head -c 2000 "$piece" >"$work/truncated.vtu"
echo '{"eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 1, 0], "fovy": 30}' >"$work/camera.json"
echo '{"eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 1, 0], "fovy": 200}' >"$work/badcamera.json"
echo '{"space": "relative", "color": [[0, 1, 1, 1]], "opacity": [[0, 2.0]]}' >"$work/badtf.json"
echo '{"space": "relative", "color": [[0, 1, 1, 1]' >"$work/syntax.json"

# check <name> <args...>: the three paths must agree.
check() {
  local name=$1
  shift
  "$bin" render "$@" --size 40x30 --out "$work/x.png" --quiet >"$work/single.out" 2>"$work/single.err"
  local s1=$?
  "$bin" render "$@" --wall "$work/wall.json" --ranks 2 --quiet >"$work/local.out" 2>"$work/local.err"
  local s2=$?
  timeout 120 mpirun --oversubscribe -np 4 "$bin" render "$@" --wall "$work/wall.json" --quiet \
    >"$work/mpi.out" 2>"$work/mpi.err"
  local s3=$?
  # The message of the single-process path, without its "tessera: error: " prefix.
  local message
  message=$(sed -n 's/^tessera: error: //p' "$work/single.err" | head -n 1)
  local ok=1
  [ "$s1" -eq 2 ] && [ "$s2" -eq 2 ] && [ "$s3" -eq 2 ] || ok=0
  [ -n "$message" ] || ok=0
  grep -qF -- "error: $message" "$work/local.err" || ok=0
  grep -qF -- "error: $message" "$work/mpi.err" || ok=0
  if [ $ok -eq 1 ]; then
    echo "ok: $name: $message"
  else
    echo "FAILED: $name: statuses $s1 (single) $s2 (one-process wall) $s3 (mpirun), message '$message'"
    for f in single local mpi; do echo "--- $f:"; cat "$work/$f.err"; done
    fail=1
  fi
}

check "no --data"                 --field pressure
check "missing file"              --data "$work/missing.vtu"
check "dataset without a field"   --data "$work/nofield.vtk"
check "dataset without cells"     --data "$work/nocells.vtk"
check "truncated file"            --data "$work/truncated.vtu"
check "unknown field"             "${data[@]}" --field nosuch
check "negative zoom"             "${data[@]}" --zoom -1
check "zero dt"                   "${data[@]}" --dt 0
check "non-numeric elevation"     "${data[@]}" --elevation high
check "infinite azimuth"          "${data[@]}" --azimuth inf
check "camera with framing"       "${data[@]}" --camera "$work/camera.json" --azimuth 10
check "bad camera file"           "${data[@]}" --camera "$work/badcamera.json"
check "missing camera file"       "${data[@]}" --camera "$work/nocamera.json"
check "level 0"                   "${data[@]}" --level 0
check "repeat 0"                  "${data[@]}" --repeat 0
check "too many samples"          "${data[@]}" --level 64 --repeat 1000000
check "negative seed"             "${data[@]}" --seed -3
check "background out of range"   "${data[@]}" --background 2,0,0
check "malformed background"      "${data[@]}" --background red
check "unknown TF preset"         "${data[@]}" --tf sunset
check "invalid TF"                "${data[@]}" --tf "$work/badtf.json"
check "TF syntax error"           "${data[@]}" --tf "$work/syntax.json"
check "zero frames"               "${data[@]}" --frames 0
check "orbit with a camera file"  "${data[@]}" --camera "$work/camera.json" --orbit 90
check "negative cache budget"     "${data[@]}" --cache-mb -1
exit $fail
