#!/usr/bin/env bash
# Crash-safe restart and determinism of `diastereo run`, on a 4-tile synthetic scene or on the
# real Pléiades pair (--pleiades DATA_DIR: a 600-px ROI in 300-px tiles, 4 units).
#   1. Determinism: threads 1 and 2, parallel_units 1 and 2 give the same dsm.tif, byte for byte.
#   2. Kills: the run is killed with SIGKILL at KILLS seeded random moments. After each kill
#      a rerun finishes with exit 0, skips every unit that was complete at the kill, and writes
#      a DSM byte-identical to the clean run's.
#   tests/e2e/kill_restart_test.sh BIN_DIR [KILLS] [SEED] [--pleiades DATA_DIR]
# Exit 77 (CTest skip) when --pleiades names a folder without the pair.
set -euo pipefail
bin="$(cd "${1:?usage: kill_restart_test.sh BIN_DIR [KILLS] [SEED] [--pleiades DATA_DIR]}" && pwd)"
kills="${2:-6}"
RANDOM="${3:-42}"
pleiades=""
[ "${4:-}" = --pleiades ] && pleiades="${5:?--pleiades needs the data folder}/pleiades_pair"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
work="$(mktemp -d /tmp/diastereo-kill-test.XXXXXX)"
trap 'rm -rf "$work"' EXIT
if [ -n "$pleiades" ]; then
  [ -f "$pleiades/img_01.tif" ] || { echo "SKIP: $pleiades/img_01.tif not found"; exit 77; }
  inputs="\"images\": [\"$pleiades/img_01.tif\", \"$pleiades/img_02.tif\"],
 \"roi\": {\"x\": 150, \"y\": 150, \"w\": 600, \"h\": 600}, \"tiles\": {\"size\": 300},
 \"dsm\": {\"like\": \"$pleiades/s2p_dsm.tif\"}"
else
  "$bin/synth-scene" --preset synchronic --seed 1 -o "$work/scene" --quiet
  inputs="\"images\": [\"$work/scene/left.tif\", \"$work/scene/right.tif\"],
 \"altitude_range\": [-40, 60], \"tiles\": {\"size\": 256},
 \"dsm\": {\"like\": \"$work/scene/gt_dsm.tif\"}"
fi
config() {  # OUTPUT [THREADS PARALLEL_UNITS]
  cat > "$work/$1.json" << J
{$inputs, "threads": ${2:-0}, "parallel_units": ${3:-1}, "output": "$work/$1"}
J
  echo "$work/$1.json"
}
start=$(date +%s.%N)
"$bin/diastereo" run "$(config clean)" --quiet || fail "the clean run failed"
clean_s=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
echo "clean run: ${clean_s} s"

for variant in "1 1" "2 1" "1 2" "2 2"; do
  read -r threads units <<< "$variant"
  name="t${threads}_u$units"
  "$bin/diastereo" run "$(config "$name" "$threads" "$units")" --quiet ||
    fail "threads $threads, parallel_units $units: the run failed"
  cmp -s "$work/clean/dsm.tif" "$work/$name/dsm.tif" ||
    fail "threads $threads, parallel_units $units: the DSM differs from the clean run's"
  rm -rf "${work:?}/$name"
done
echo "threads 1/2 × parallel_units 1/2: the same dsm.tif, byte for byte"

for ((k = 1; k <= kills; k++)); do
  # A moment within the clean run's duration (the last 10 % included: the merge).
  delay=$(awk -v t="$clean_s" -v r="$((RANDOM % 100))" 'BEGIN { printf "%.2f", t * r / 100 }')
  rm -rf "$work/killed"
  setsid "$bin/diastereo" run "$(config killed)" --quiet &
  pid=$!
  sleep "$delay"
  kill -KILL -- "-$pid" 2> /dev/null || true
  wait "$pid" 2> /dev/null || true
  # The units complete at the kill: their unit.json says ok (it is written last).
  complete=$(grep -l '"status": *"ok"' "$work"/killed/pairs/*/*/unit.json 2> /dev/null | wc -l || true)
  "$bin/diastereo" run "$work/killed.json" --quiet || fail "kill $k (at ${delay} s): the rerun failed"
  skipped=$(python3 -c "import json,sys; print(sum(u['status'] == 'skipped' for u in json.load(open(sys.argv[1]))['units']))" "$work/killed/run.json")
  [ "$skipped" -ge "$complete" ] || fail "kill $k: $complete units were complete, the rerun skipped $skipped"
  cmp -s "$work/clean/dsm.tif" "$work/killed/dsm.tif" || fail "kill $k (at ${delay} s): the DSM differs"
  echo "kill $k at ${delay} s: $complete units complete at the kill, $skipped skipped, DSM identical"
done
echo "PASS: $kills kills"
