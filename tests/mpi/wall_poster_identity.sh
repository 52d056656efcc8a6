#!/usr/bin/env bash
# The distributed poster under mpirun is bit-identical to the single-process render, for 1, 2, 3 and 5
# compute ranks, for two partition-to-rank tables, and for a 2x2 and a 3x2 wall of odd tile sizes
# without bezels (DESIGN.md section 2: counter-based random numbers + order-independent depth test).
# Usage: wall_poster_identity.sh <tessera binary> <work dir>
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpi() { mpirun --oversubscribe -np "$@"; }

"$bin" generate --kind airflow --cells 12000 --parts 6 --cell-type mixed --out "$work/air" >/dev/null
common=(--data "$work/air/airflow.pvtu" --field velocity --tf default --level 2 --repeat 2 --seed 5
        --azimuth 25 --elevation 15 --background 0.1,0.1,0.15 --quiet)
fail=0
check() {  # check <what> <expected png> <actual png>
  # Pixels, not files: a poster's PNG is compressed by the display ranks, a single render's by itself.
  if "$bin" compare "$2" "$3" --max-rmse 0 >/dev/null; then echo "ok: $1"; else echo "FAILED: $1 differs from the single-process render"; fail=1; fi
}

wall() {  # wall <file> <cols> <rows> <w> <h> <displays>
  cat >"$1" <<JSON
{"grid": {"columns": $2, "rows": $3, "tile_width": $4, "tile_height": $5, "bezel_x": 0, "bezel_y": 0},
 "windows": {"mode": "none"}, "display_ranks": {"count": $6, "assignment": "round-robin"}}
JSON
}

wall "$work/one.json" 1 1 200 120 1
"$bin" render "${common[@]}" --size 200x120 --out "$work/single.png"
for computes in 1 2 3 5; do
  mpi $((2 + computes)) "$bin" render "${common[@]}" --wall "$work/one.json" --poster "$work/p$computes.png"
  check "1x1 wall, $computes compute ranks" "$work/single.png" "$work/p$computes.png"
done
echo '{"ranks": [[5, 0, 1], [2, 3, 4]]}' >"$work/map-a.json"
echo '{"ranks": [[0], [1, 2, 3, 4, 5]]}' >"$work/map-b.json"
for m in a b; do
  mpi 4 "$bin" render "${common[@]}" --wall "$work/one.json" --map "$work/map-$m.json" --poster "$work/map-$m.png"
  check "partition map $m" "$work/single.png" "$work/map-$m.png"
done

# One large file split by cell range over the compute ranks (fewer files than ranks).
"$bin" generate --kind airflow --cells 12000 --parts 1 --cell-type mixed --out "$work/air1" >/dev/null
one=(--data "$work/air1/airflow.pvtu" --field velocity --tf default --level 2 --repeat 2 --seed 5
     --azimuth 25 --elevation 15 --background 0.1,0.1,0.15 --quiet)
"$bin" render "${one[@]}" --size 200x120 --out "$work/single-one-file.png"
for computes in 2 3; do
  mpi $((2 + computes)) "$bin" render "${one[@]}" --wall "$work/one.json" --poster "$work/split$computes.png" \
    --stats "$work/split$computes.csv"
  check "one file split by cell range over $computes compute ranks" "$work/single-one-file.png" "$work/split$computes.png"
  busy=$(awk -F, '$3 == "compute" && $12 > 0' "$work/split$computes.csv" | wc -l)
  if [ "$busy" -ne "$computes" ]; then echo "FAILED: only $busy of $computes compute ranks got cells"; fail=1; fi
done

wall "$work/w22.json" 2 2 81 49 2
"$bin" render "${common[@]}" --size 162x98 --out "$work/single22.png"
mpi 5 "$bin" render "${common[@]}" --wall "$work/w22.json" --poster "$work/p22.png"
check "2x2 wall of 81x49 tiles" "$work/single22.png" "$work/p22.png"

wall "$work/w32.json" 3 2 53 49 2
"$bin" render "${common[@]}" --size 159x98 --out "$work/single32.png"
mpi 6 "$bin" render "${common[@]}" --wall "$work/w32.json" --poster "$work/p32.png" --stats "$work/s32.csv"
check "3x2 wall of 53x49 tiles, 2 display ranks owning 3 tiles each" "$work/single32.png" "$work/p32.png"
rows=$(wc -l <"$work/s32.csv")
if [ "$rows" -ne 7 ]; then echo "FAILED: stats CSV has $rows lines, expected a header and 6 rank rows"; fail=1; fi
# With bezels (kept as background in the poster): the MPI job equals the in-process job, whose tiles
# are the crops of the one-canvas render (tests/display/wall_job_test.cpp), tile PNGs included.
cat >"$work/bezels.json" <<JSON
{"grid": {"columns": 2, "rows": 2, "tile_width": 70, "tile_height": 44, "bezel_x": 9, "bezel_y": 5},
 "windows": {"mode": "none"}, "display_ranks": {"count": 2}, "poster": {"bezels": "keep"}}
JSON
"$bin" render "${common[@]}" --wall "$work/bezels.json" --ranks 2 --poster "$work/bezels-local.png" --tiles-dir "$work/tiles-local"
mpi 5 "$bin" render "${common[@]}" --wall "$work/bezels.json" --poster "$work/bezels-mpi.png" --tiles-dir "$work/tiles-mpi"
check "2x2 wall with bezels under mpirun (against the in-process job)" "$work/bezels-local.png" "$work/bezels-mpi.png"
for t in 0 1 2 3; do
  check "tile $t with bezels" "$work/tiles-local/tile_00$t.png" "$work/tiles-mpi/tile_00$t.png"
done

# Blank tiles: a 4x1 wall zoomed out, one display rank per tile; the outer display ranks receive no
# runs at all and must still complete the frame.
cat >"$work/wide.json" <<JSON
{"grid": {"columns": 4, "rows": 1, "tile_width": 60, "tile_height": 60, "bezel_x": 0, "bezel_y": 0},
 "windows": {"mode": "none"}, "display_ranks": {"count": 4}}
JSON
"$bin" render "${common[@]}" --zoom 0.9 --size 240x60 --out "$work/single-wide.png"
mpi 7 "$bin" render "${common[@]}" --zoom 0.9 --wall "$work/wide.json" --poster "$work/wide.png" --stats "$work/wide.csv"
check "4x1 wall with blank outer tiles" "$work/single-wide.png" "$work/wide.png"
idle=$(awk -F, '$3 == "display" && $13 == 0' "$work/wide.csv" | wc -l)
if [ "$idle" -lt 1 ]; then echo "FAILED: expected a display rank that merged nothing"; fail=1; fi
exit $fail
