#!/usr/bin/env bash
# `tessera bench --wall` under mpirun: the sweep runs as one job (one frame per (L, R)), rank 0 writes the
# CSV, and since the posters are bit-identical for any rank count, the error of every row equals, digit for
# digit, the same sweep in one process and under another rank count; the reference is reused from the
# cache. Bad options end every rank with status 2 and one message.
# Usage: bench_mpi.sh <tessera binary> <work dir>
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail=0

"$bin" generate --kind airflow --cells 6000 --parts 3 --out "$work/air" >/dev/null
cat >"$work/wall.json" <<JSON
{"grid": {"columns": 2, "rows": 1, "tile_width": 64, "tile_height": 48, "bezel_x": 6, "bezel_y": 0},
 "windows": {"mode": "none"}, "display_ranks": {"count": 2}, "poster": {"bezels": "crop"}}
JSON
common=(bench --data "$work/air/airflow.pvtu" --field pressure --tf pressure --elevation 20 --wall "$work/wall.json"
        --levels 1,2 --repeats 1,4 --no-plot --threads 1)
# rmse, psnr_db and error_estimate of every row (columns 25-27), and the row's (L, R).
errors() { cut -d, -f2,3,25,26,27 "$1/bench.csv"; }

"$bin" "${common[@]}" --ranks 2 --out "$work/out" --quiet
errors "$work/out" >"$work/local.txt"
for np in 4 6; do
  mpirun --oversubscribe -np $np "$bin" "${common[@]}" --out "$work/out" >"$work/np$np.log"
  errors "$work/out" >"$work/np$np.txt"
  if cmp -s "$work/local.txt" "$work/np$np.txt"; then
    echo "ok: mpirun -np $np measures the same errors as the sweep in one process"
  else
    echo "FAILED: mpirun -np $np errors differ:"; diff "$work/local.txt" "$work/np$np.txt" || true; fail=1
  fi
  if grep -q "reference: reused" "$work/np$np.log"; then echo "ok: -np $np reused the cached reference"
  else echo "FAILED: -np $np did not reuse the reference"; cat "$work/np$np.log"; fail=1; fi
  rows=$(($(wc -l <"$work/out/bench.csv") - 1))
  compute=$(sed -n 2p "$work/out/bench.csv" | cut -d, -f29)
  if [ "$rows" = 4 ] && [ "$compute" = $((np - 3)) ]; then echo "ok: -np $np wrote 4 rows, $compute compute ranks"
  else echo "FAILED: -np $np: $rows rows, compute ranks '$compute' (expected 4 and $((np - 3)))"; fail=1; fi
done

set +e
mpirun --oversubscribe -np 4 "$bin" "${common[@]}" --runs 0 --out "$work/bad" >"$work/bad.out" 2>"$work/bad.err"
status=$?
set -e
messages=$(grep -c "tessera: error: option '--runs' expects an integer in \[1, 1000\]" "$work/bad.err" || true)
if [ $status = 2 ] && [ "$messages" = 1 ]; then echo "ok: a bad option under mpirun: status 2, one message"
else echo "FAILED: a bad option under mpirun: status $status, $messages messages"; cat "$work/bad.err"; fail=1; fi
set +e
mpirun --oversubscribe -np 2 "$bin" bench --data "$work/air/airflow.pvtu" --out "$work/bad2" >/dev/null 2>"$work/bad2.err"
status=$?
set -e
if [ $status = 2 ] && grep -q "needs '--wall'" "$work/bad2.err"; then echo "ok: bench under mpirun without --wall is refused"
else echo "FAILED: bench under mpirun without --wall: status $status"; cat "$work/bad2.err"; fail=1; fi
exit $fail
