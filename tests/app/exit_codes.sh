#!/usr/bin/env bash
# The command line's contract: bad input exits with status 2 and one message naming the file and the
# place; success exits 0. Usage: exit_codes.sh <tessera binary> <work dir> <data dir (tests/data)>
set -uo pipefail
bin=$1
work=$2
data=$3
rm -rf "$work" && mkdir -p "$work"
fail=0
expect() {  # expect <status> <text the message must contain, or -> <command...>
  local want=$1 text=$2
  shift 2
  "$@" >"$work/out.txt" 2>"$work/err.txt"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAILED (status $got, expected $want): $*"; cat "$work/err.txt"; fail=1; return
  fi
  if [ "$text" != - ] && ! grep -qF -- "$text" "$work/err.txt"; then
    echo "FAILED (message lacks '$text'): $*"; cat "$work/err.txt"; fail=1; return
  fi
  echo "ok ($got): $*"
}

head -c 200000 "$data/spx.vtk" >"$work/truncated.vtk"
printf '# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 9\nCELL_TYPES 1\n10\nPOINT_DATA 4\nSCALARS s float\nLOOKUP_TABLE default\n0 1 2 3\n' >"$work/badindex.vtk"
echo '{"space": "relative", "color": [[0, 1, 1, 1]], "opacity": [[0, 2.0]]}' >"$work/badtf.json"

expect 0 - "$bin" info --data "$data/spx.vtk"
expect 2 "unknown option '--bogus'" "$bin" render --bogus 1
expect 2 "--data" "$bin" render --out "$work/x.png"
expect 2 "missing.vtu" "$bin" info --data "$work/missing.vtu"
expect 2 "truncated.vtk:" "$bin" render --data "$work/truncated.vtk" --out "$work/x.png"
expect 2 "badindex.vtk:8:" "$bin" info --data "$work/badindex.vtk"
expect 2 "badtf.json" "$bin" render --data "$data/spx.vtk" --tf "$work/badtf.json" --out "$work/x.png"
expect 2 "--level" "$bin" render --data "$data/spx.vtk" --level 0 --out "$work/x.png"
expect 2 "WIDTHxHEIGHT" "$bin" render --data "$data/spx.vtk" --size 12 --out "$work/x.png"
expect 0 - "$bin" render --data "$data/spx.vtk" --size 32x32 --out "$work/a.png" --quiet
expect 0 - "$bin" render --data "$data/spx.vtk" --size 32x32 --out "$work/b.png" --quiet
expect 0 - "$bin" compare "$work/a.png" "$work/b.png"
"$bin" render --data "$data/spx.vtk" --size 16x16 --out "$work/c.png" --quiet
expect 2 "is 32x32 but" "$bin" compare "$work/a.png" "$work/c.png"
expect 2 "unknown command" "$bin" paint
# The cell cache across frames changes no bit (and its budget is checked).
expect 2 "--cache-mb" "$bin" render --data "$data/spx.vtk" --cache-mb -1 --out "$work/x.png"
expect 0 - "$bin" render --data "$data/spx.vtk" --size 32x32 --frames 2 --orbit 40 --out "$work/on%d.png" --quiet
expect 0 - "$bin" render --data "$data/spx.vtk" --size 32x32 --frames 2 --orbit 40 --cache-mb 0 --out "$work/off%d.png" --quiet
expect 0 - cmp "$work/on1.png" "$work/off1.png"
exit $fail
