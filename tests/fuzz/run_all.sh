#!/usr/bin/env bash
# Runs the fuzz targets (docs/ROBUSTNESS.md) on their corpora: the committed inputs of
# tests/fuzz/corpus/<target>/ (seeds and the regression inputs of past findings) plus the repository's
# own files of the target's format (test data, examples). SECONDS = 0 replays every input once;
# otherwise each target fuzzes for SECONDS, new inputs going to WORK/<target>/new (not the repository).
# A finding fails the run and leaves its input and log in WORK/<target>/.
# Usage: run_all.sh BIN_DIR CORPUS_DIR SECONDS WORK_DIR [TARGET...]
set -uo pipefail
bin=$1 corpus=$2 seconds=$3 work=$4
shift 4
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
data=$repo/tests/data/vtk_written

# The repository's files each target also starts from.
seeds() {
  case "$1" in
    fuzz_vtk_legacy) ls "$data"/*.vtk ;;
    fuzz_vtu) ls "$data"/*.vtu "$data"/pvtu/*.vtu "$data"/vtm/grid/*.vtu ;;
    fuzz_pvtu) ls "$data"/pvtu/*.pvtu ;;
    fuzz_vtm) ls "$data"/vtm/*.vtm ;;
    fuzz_tf_json) ls "$repo"/examples/tf/*.json | grep -v paraview ;;
    fuzz_paraview_colormap) ls "$repo"/examples/tf/paraview-*.json ;;
    fuzz_wall_config) ls "$repo"/wallconfig/examples/*.json ;;
    fuzz_camera_path) ls "$repo"/examples/paths/*.json ;;
    *) ;;
  esac
}

# The keywords each target's mutations may insert (tests/fuzz/dict/).
dictionary() {
  case "$1" in
    fuzz_vtk_legacy) echo vtk_legacy.dict ;;
    fuzz_vtu | fuzz_pvtu | fuzz_vtm) echo vtk_xml.dict ;;
    fuzz_tf_json | fuzz_paraview_colormap | fuzz_camera | fuzz_wall_config | fuzz_camera_path) echo json.dict ;;
    *) ;;
  esac
}

all=(fuzz_vtk_legacy fuzz_vtu fuzz_pvtu fuzz_vtm fuzz_tf_json fuzz_paraview_colormap fuzz_camera
     fuzz_wall_config fuzz_png fuzz_frame_spec fuzz_tile_runs fuzz_control_messages fuzz_camera_path
     fuzz_command_line)
(($#)) && all=("$@")

failed=()
for target in "${all[@]}"; do
  dir=$work/$target
  rm -rf "$dir" && mkdir -p "$dir/seeds" "$dir/new"
  [ -d "$corpus/$target" ] && cp "$corpus/$target"/* "$dir/seeds/" 2>/dev/null
  for f in $(seeds "$target"); do cp "$f" "$dir/seeds/"; done
  # -timeout: an input taking 10 s is a hang; -rss_limit_mb / -malloc_limit_mb: an input that makes a
  # parser allocate 2 GiB is a finding, not an out-of-memory kill of the machine.
  opts=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -artifact_prefix="$dir/" -print_final_stats=1)
  dict=$(dictionary "$target")
  [ -n "$dict" ] && opts+=(-dict="$repo/tests/fuzz/dict/$dict")
  if [ "$seconds" = 0 ]; then
    "$bin/$target" "${opts[@]}" -runs=0 "$dir/new" "$dir/seeds" >"$dir/log.txt" 2>&1
  else
    "$bin/$target" "${opts[@]}" -max_total_time="$seconds" "$dir/new" "$dir/seeds" >"$dir/log.txt" 2>&1
  fi
  status=$?
  # The last status line: executions, coverage (cov: edges, ft: features), corpus size.
  line=$(grep -E '^#[0-9]+' "$dir/log.txt" | tail -n 1)
  runs=$(grep -E '^stat::number_of_executed_units' "$dir/log.txt" | awk '{print $2}')
  if [ $status -ne 0 ]; then
    failed+=("$target")
    echo "FAILED $target (status $status): $dir/log.txt"
    grep -E 'ERROR|finding|SUMMARY|Test unit written' "$dir/log.txt" | head -n 8
  else
    echo "ok $target: ${runs:-?} runs; ${line#*\#}"
  fi
done
if ((${#failed[@]})); then
  echo "fuzz: ${#failed[@]} of ${#all[@]} targets failed: ${failed[*]}"
  exit 1
fi
echo "fuzz: ${#all[@]} targets, no finding"
