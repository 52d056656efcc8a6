#!/bin/sh
# Runs an MPI job that one of its ranks is expected to end (abort or crash) and passes when the job ends
# within the limit with the expected status ("nonzero" or a number). Prints how long the job took to
# end after the rank triggered it (the rank prints end-of-job-trigger-ms=<epoch ms> on stderr).
# Usage: expect_job_end.sh <max seconds> <expected status|nonzero> <command> [args...]
limit=$1
expected=$2
shift 2
log=$(mktemp)
start=$(date +%s%3N)
"$@" >"$log" 2>&1
status=$?
end=$(date +%s%3N)
cat "$log"
trigger=$(sed -n 's/.*end-of-job-trigger-ms=\([0-9]*\).*/\1/p' "$log" | head -n 1)
rm -f "$log"
echo "job ended with status $status, $((end - start)) ms after mpirun started (limit $limit s)"
if [ -n "$trigger" ]; then
  echo "the job ended $((end - trigger)) ms after the rank triggered it"
fi
if [ "$status" -eq 0 ]; then
  echo "FAILED: the job exited with status 0; one rank should have ended it with an error"
  exit 1
fi
if [ "$expected" != nonzero ] && [ "$status" -ne "$expected" ]; then
  echo "FAILED: the job exited with status $status, expected $expected"
  exit 1
fi
if [ $((end - start)) -gt $((limit * 1000)) ]; then
  echo "FAILED: the job took longer than $limit s to end"
  exit 1
fi
exit 0
