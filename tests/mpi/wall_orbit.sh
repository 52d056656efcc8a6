#!/usr/bin/env bash
# The frame loop: `render --wall ... --frames N --orbit DEG` loads the data once and renders N frames;
# frame k's poster equals, bit for bit, a one-frame run of the same command at azimuth + k DEG / N, for
# two rank counts under mpirun and in one process; the tile PNGs go to DIR/%04d/ and the statistics
# CSV has one row per frame and rank.
# Usage: wall_orbit.sh <tessera binary> <work dir>
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpi() { mpirun --oversubscribe -np "$@"; }
fail=0
check() {  # check <what> <expected png> <actual png>
  if cmp -s "$2" "$3"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi
}

"$bin" generate --kind airflow --cells 8000 --parts 5 --cell-type mixed --out "$work/air" >/dev/null
cat >"$work/wall.json" <<JSON
{"grid": {"columns": 2, "rows": 2, "tile_width": 72, "tile_height": 40, "bezel_x": 6, "bezel_y": 4},
 "windows": {"mode": "none"}, "display_ranks": {"count": 2}, "poster": {"bezels": "keep"}}
JSON
common=(--data "$work/air/airflow.pvtu" --field pressure --tf pressure --level 2 --repeat 2 --seed 3
        --elevation 20 --wall "$work/wall.json" --quiet)
# 4 frames over 90 degrees from azimuth 10: 10, 32.5, 55, 77.5 (exact in binary floating point).
azimuths=(10 32.5 55 77.5)
for np in 4 6; do
  mpi $np "$bin" render "${common[@]}" --azimuth 10 --frames 4 --orbit 90 --poster "$work/np$np-%02d.png" \
    --tiles-dir "$work/tiles$np" --stats "$work/np$np.csv"
done
"$bin" render "${common[@]}" --azimuth 10 --frames 4 --orbit 90 --ranks 3 --poster "$work/local-%02d.png"
for k in 0 3; do
  mpi 5 "$bin" render "${common[@]}" --azimuth "${azimuths[$k]}" --poster "$work/one-$k.png" \
    --tiles-dir "$work/one-tiles-$k"
  for np in 4 6; do
    check "frame $k of the orbit under mpirun -np $np equals the one-frame run" \
      "$work/one-$k.png" "$work/np$np-0$k.png"
  done
  check "frame $k of the orbit in one process equals the one-frame run" "$work/one-$k.png" "$work/local-0$k.png"
  for t in 0 1 2 3; do
    check "frame $k, tile $t in DIR/000$k/" "$work/one-tiles-$k/tile_00$t.png" "$work/tiles4/000$k/tile_00$t.png"
  done
done
# Frames differ from one another (the camera moved).
if cmp -s "$work/np4-00.png" "$work/np4-01.png"; then echo "FAILED: frames 0 and 1 are identical"; fail=1; fi
for np in 4 6; do
  rows=$(($(wc -l <"$work/np$np.csv") - 1))
  if [ "$rows" -ne $((4 * np)) ]; then echo "FAILED: -np $np stats has $rows rows, expected $((4 * np))"; fail=1; fi
  # The data is loaded once: only frame 0's rows carry load time.
  late_loads=$(awk -F, 'NR > 1 && $1 > 0 && $4 > 0' "$work/np$np.csv" | wc -l)
  if [ "$late_loads" -ne 0 ]; then echo "FAILED: load time in later frames (-np $np)"; fail=1; fi
done
# Without a frame number in --poster, more than one frame is refused.
if "$bin" render "${common[@]}" --frames 2 --poster "$work/same.png" 2>"$work/err.txt"; then
  echo "FAILED: --frames 2 with a fixed poster path was accepted"; fail=1
elif ! grep -q "needs a frame number" "$work/err.txt"; then
  echo "FAILED: unexpected message: $(cat "$work/err.txt")"; fail=1
else
  echo "ok: a fixed poster path with --frames 2 is refused"
fi
exit $fail
