#!/usr/bin/env bash
# A wall job as it runs between hosts (docs/DEPLOY.md): Open MPI's TCP transport only (pml ob1, btl
# tcp,self: no shared memory), on loopback, started the three ways DEPLOY.md describes: -np with a
# hostfile, a rankfile placing every rank, and an appfile giving each display rank its own DISPLAY. The
# poster must equal the single-process render bit for bit, the log must show TCP connections carrying
# the job, each display rank must open windows on the X server its appfile line names (two Xvfb
# servers), and a display rank given a DISPLAY with no server must fail the job naming its rank.
# Usage: wall_tcp.sh <tessera binary> <work dir>
set -uo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tcp=(--mca pml ob1 --mca btl tcp,self --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo)
fail=0
check() {  # check <what> <expected png> <actual png>
  # Pixels, not files: the poster is compressed by the display ranks, the single render by itself.
  if "$bin" compare "$2" "$3" --max-rmse 0 >/dev/null; then echo "ok: $1"; else echo "FAILED: $1: the poster differs from the single-process render"; fail=1; fi
}

"$bin" generate --kind airflow --cells 6000 --parts 4 --cell-type mixed --out "$work/air" >/dev/null || exit 1
# 2 x 1 tiles, no bezels: the poster is the 192 x 64 canvas; display ranks 1 and 2, compute 3 and 4.
cat >"$work/wall.json" <<JSON
{"grid": {"columns": 2, "rows": 1, "tile_width": 96, "tile_height": 64, "bezel_x": 0, "bezel_y": 0},
 "windows": {"mode": "windowed"}, "display_ranks": {"count": 2, "assignment": "contiguous"}}
JSON
scene=(--data "$work/air/airflow.pvtu" --field pressure --level 2 --repeat 2 --azimuth 30 --quiet)
"$bin" render "${scene[@]}" --size 192x64 --out "$work/single.png" || exit 1

# 1. -np 5 with a hostfile; verbose transport selection to see the TCP connections.
echo "localhost slots=5" >"$work/hosts"
timeout 120 mpirun "${tcp[@]}" --mca btl_base_verbose 100 --hostfile "$work/hosts" -np 5 \
  "$bin" render "${scene[@]}" --wall "$work/wall.json" --windows off --poster "$work/hostfile.png" \
  >"$work/hostfile.log" 2>&1
echo "hostfile job: status $?"
check "hostfile, TCP only" "$work/single.png" "$work/hostfile.png"
connections=$(grep -c 'btl:tcp: connect() to 127.0.0.1:[0-9]* completed' "$work/hostfile.log")
if [ "$connections" -ge 4 ]; then
  echo "ok: $connections TCP connections on loopback"
else
  echo "FAILED: expected TCP connections between the ranks in the log, found $connections"; fail=1
fi
if grep -q 'btl: vader\|select: init of component vader returned success' "$work/hostfile.log"; then
  echo "FAILED: the shared-memory transport was selected"; fail=1
fi

# 2. A rankfile placing each rank (rank 0 master, 1..2 display, 3..4 compute) on its host and core.
printf 'rank 0=localhost slot=0\nrank 1=localhost slot=1\nrank 2=localhost slot=1\nrank 3=localhost slot=0\nrank 4=localhost slot=1\n' \
  >"$work/ranks"
timeout 120 mpirun "${tcp[@]}" --hostfile "$work/hosts" --rankfile "$work/ranks" -np 5 \
  "$bin" render "${scene[@]}" --wall "$work/wall.json" --windows off --poster "$work/rankfile.png"
echo "rankfile job: status $?"
check "rankfile, TCP only" "$work/single.png" "$work/rankfile.png"

# 3. An appfile: one line per role, each display rank with the DISPLAY of its host's X server.
free_display() {  # the first X display number from $1 up with no server
  local n=$1
  while [ -e "/tmp/.X11-unix/X$n" ] || [ -e "/tmp/.X$n-lock" ]; do n=$((n + 1)); done
  echo "$n"
}
d1=$(free_display 150)
Xvfb ":$d1" -screen 0 640x480x24 -nolisten tcp >/dev/null 2>&1 &
x1=$!
d2=$(free_display $((d1 + 1)))
Xvfb ":$d2" -screen 0 640x480x24 -nolisten tcp >/dev/null 2>&1 &
x2=$!
trap 'kill $x1 $x2 2>/dev/null' EXIT
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X$d1" ] && [ -e "/tmp/.X11-unix/X$d2" ] && break; sleep 0.1; done
none=$(free_display $((d2 + 1)))
appfile() {  # appfile <file> <display of rank 1> <display of rank 2> <poster>
  local args="render ${scene[*]} --wall $work/wall.json --windows on --poster $4"
  {
    echo "-np 1 $bin $args"
    echo "-np 1 -x DISPLAY=$2 $bin $args"
    echo "-np 1 -x DISPLAY=$3 $bin $args"
    echo "-np 2 $bin $args"
  } >"$1"
}
appfile "$work/app" ":$d1" ":$d2" "$work/appfile.png"
SDL_VIDEODRIVER=x11 timeout 120 mpirun --oversubscribe "${tcp[@]}" -x SDL_VIDEODRIVER --app "$work/app"
echo "appfile job with windows on :$d1 and :$d2: status $?"
check "appfile, windows open on two X servers" "$work/single.png" "$work/appfile.png"
appfile "$work/app-bad" ":$d1" ":$none" "$work/appfile-bad.png"
SDL_VIDEODRIVER=x11 timeout 120 mpirun --oversubscribe "${tcp[@]}" -x SDL_VIDEODRIVER --app "$work/app-bad" \
  >"$work/bad.log" 2>&1
status=$?
if [ $status -ne 0 ] && grep -q 'rank 2 (display): error' "$work/bad.log"; then
  echo "ok: display rank 2 given :$none (no server) fails the job (status $status), naming itself"
else
  echo "FAILED: display rank 2 without an X server: status $status"; cat "$work/bad.log"; fail=1
fi
exit $fail
