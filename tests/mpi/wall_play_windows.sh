#!/usr/bin/env bash
# Frame lock, measured: `tessera play` flies a camera path over the 2x2 wall with every tile in a window
# (two display ranks, under Xvfb and mpirun); every display rank must present every frame, in order,
# and the recorded posters must all be there. Prints the skew between the tiles' presentations of each
# frame (docs/BENCHMARKS.md records it; it is a measurement, not a pass/fail limit).
# Usage: wall_play_windows.sh <tessera binary> <work dir> <repository root>
set -euo pipefail
bin=$1
work=$2
root=$3
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 SDL_VIDEODRIVER=x11
fail=0

"$bin" generate --kind airflow --cells 20000 --parts 4 --out "$work/air" >/dev/null
# Three keyframes over 2 s at 6 frames per second: 13 frames.
cat >"$work/path.json" <<JSON
{"fps": 6, "keyframes": [
  {"t": 0, "eye": [2, 2.5, 9], "center": [2, 0.5, 0.5]},
  {"t": 1, "eye": [8, 1.5, 5], "center": [2, 0.5, 0.5]},
  {"t": 2, "eye": [9, 0.5, -2], "center": [2, 0.5, 0.5]}]}
JSON
xvfb-run -a -s "-screen 0 1600x1200x24 -noreset" \
  mpirun --oversubscribe -np 5 "$bin" play --wall "$root/wallconfig/examples/wall-2x2.json" \
  --data "$work/air/airflow.pvtu" --field pressure --path "$work/path.json" --fps 0 --windows on \
  --record "$work/rec" --stats "$work/stats.csv" --quiet
frames=13
posters=$(ls "$work/rec" | grep -c '^[0-9]\{5\}\.png$')
if [ "$posters" -ne $frames ]; then echo "FAILED: $posters posters recorded, expected $frames"; fail=1; fi
# Every display rank presented every frame, in order; the skew between the two display ranks.
awk -F, -v frames=$frames '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  $col["role"] == "display" {
    f = $col["frame"]; r = $col["rank"]; t = $col["presented_at"]
    if (t <= 0) { print "FAILED: rank " r " did not present frame " f; bad = 1 }
    if ((r in last) && !(t > last[r])) { print "FAILED: rank " r " presented frame " f " out of order"; bad = 1 }
    last[r] = t; seen[f] = seen[f] + 1
    if (f in first) { d = t - first[f]; if (d < 0) d = -d; if (d > skew[f]) skew[f] = d } else { first[f] = t; skew[f] = 0 }
  }
  END {
    n = 0
    for (f = 0; f < frames; ++f) {
      if (seen[f] != 2) { print "FAILED: frame " f " presented by " seen[f] + 0 " display ranks, expected 2"; bad = 1 }
      s[n++] = skew[f] * 1000
    }
    for (i = 0; i < n; ++i) for (j = i + 1; j < n; ++j) if (s[j] < s[i]) { x = s[i]; s[i] = s[j]; s[j] = x }
    printf "skew between the tiles of one frame over %d frames: median %.3f ms, max %.3f ms\n", n, s[int((n - 1) / 2)], s[n - 1]
    exit bad
  }' "$work/stats.csv" || fail=1
[ $fail -eq 0 ] && echo "ok: every tile presented all $frames frames in order; $posters posters"
exit $fail
