#!/usr/bin/env bash
# Never hang, always say why: an error on one rank ends every rank with one message naming the rank and
# the cause; a rank killed with SIGKILL mid-frame ends the job within 30 s; bad wall configs and too
# few ranks are reported once with exit status 2.
# Usage: wall_failures.sh <tessera binary> <work dir>
set -uo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail=0
expect() {  # expect <what> <condition result>
  if [ "$2" -eq 0 ]; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi
}

"$bin" generate --kind airflow --cells 8000 --parts 4 --out "$work/air" >/dev/null
cat >"$work/wall.json" <<JSON
{"grid": {"columns": 2, "rows": 1, "tile_width": 96, "tile_height": 96, "bezel_x": 0, "bezel_y": 0},
 "windows": {"mode": "none"}, "display_ranks": {"count": 1}}
JSON

# 1. A truncated partition file on one compute rank.
cp -r "$work/air" "$work/bad"
piece=$(ls "$work/bad"/*.vtu | sort | tail -n 1)
head -c 3000 "$piece" >"$piece.tmp" && mv "$piece.tmp" "$piece"
start=$(date +%s)
mpirun --oversubscribe -np 4 "$bin" render --data "$work/bad/airflow.pvtu" --field pressure --wall "$work/wall.json" \
  --poster "$work/bad.png" --timeout 60 >"$work/bad.log" 2>&1
status=$?
took=$(( $(date +%s) - start ))
cat "$work/bad.log"
expect "a bad partition file ends the job with a non-zero status ($status)" $([ $status -ne 0 ]; echo $?)
expect "within seconds ($took s)" $([ $took -le 20 ]; echo $?)
expect "the message names the rank, its role and the file" \
  $(grep -q "tessera: rank [0-9]* (compute): error: .*$(basename "$piece")" "$work/bad.log"; echo $?)

# 2. A rank killed with SIGKILL in the middle of a frame.
mpirun --oversubscribe -np 4 "$bin" render --data "$work/air/airflow.pvtu" --field pressure --wall "$work/wall.json" \
  --level 8 --repeat 400 --poster "$work/kill.png" --timeout 600 >"$work/kill.log" 2>&1 &
job=$!
sleep 3
victim=$(pgrep -f "$bin render --data $work/air/airflow.pvtu" | tail -n 1)
start=$(date +%s)
kill -9 "$victim"
wait $job
status=$?
took=$(( $(date +%s) - start ))
expect "a killed rank ends the job with a non-zero status ($status)" $([ $status -ne 0 ]; echo $?)
expect "within 30 s of the kill ($took s)" $([ $took -le 30 ]; echo $?)
expect "no rank is left running" $(! pgrep -f "$bin render --data $work/air/airflow.pvtu" >/dev/null; echo $?)

# 3. Bad wall config: reported once, exit status 2.
echo '{"grid": {"columns": 2, "rows": 1, "tile_width": 96, "tile_height": 96}, "swap": "sometimes"}' >"$work/badwall.json"
mpirun --oversubscribe -np 4 "$bin" render --data "$work/air/airflow.pvtu" --wall "$work/badwall.json" \
  >"$work/badwall.log" 2>&1
status=$?
cat "$work/badwall.log"
expect "a bad wall config exits with status 2 ($status)" $([ $status -eq 2 ]; echo $?)
expect "and says so once, naming the file and the key" \
  $([ "$(grep -c "badwall.json.*swap" "$work/badwall.log")" -eq 1 ]; echo $?)

# 4. Too few ranks for the wall.
mpirun --oversubscribe -np 2 "$bin" render --data "$work/air/airflow.pvtu" --wall "$work/wall.json" \
  >"$work/few.log" 2>&1
status=$?
cat "$work/few.log"
expect "too few ranks exits with status 2 ($status)" $([ $status -eq 2 ]; echo $?)
exit $fail
