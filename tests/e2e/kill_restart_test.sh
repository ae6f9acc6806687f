#!/usr/bin/env bash
# Crash-safe restart and determinism of `diastereo run`, on a 4-tile synthetic scene or on the
# real Pléiades pair (--pleiades DATA_DIR: a 600-px ROI in 300-px tiles, 4 units).
#   1. Determinism: threads 1 and 2, parallel_units 1 and 2 give the same dsm.tif, byte for byte.
#   2. Kills: the run is killed with SIGKILL at KILLS seeded random moments (after a seeded
#      number of complete units, plus a seeded fraction of a unit's time). After each kill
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

units=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['units']))" "$work/clean/run.json")
ok_units() {  # units whose unit.json says ok (it is written last)
  grep -l '"status": *"ok"' "$work"/killed/pairs/*/*/unit.json 2> /dev/null | wc -l || true
}
with_units_done=0
for ((k = 1; k <= kills; k++)); do
  # The moment: once a seeded number of units (0 to all: the merge included) is complete, then
  # a seeded fraction of a second more. Counting units instead of seconds keeps the moments
  # spread over the run however loaded the machine is.
  target=$((RANDOM % (units + 1)))
  extra=$(awk -v r="$((RANDOM % 100))" -v t="$clean_s" -v n="$units" \
    'BEGIN { printf "%.2f", r / 100 * t / (2 * (n + 1)) }')
  rm -rf "$work/killed"
  setsid "$bin/diastereo" run "$(config killed)" --quiet &
  pid=$!
  while [ "$(ok_units)" -lt "$target" ] && kill -0 "$pid" 2> /dev/null; do sleep 0.05; done
  sleep "$extra"
  state="killed while running"
  kill -0 "$pid" 2> /dev/null || state="had already finished"
  kill -KILL -- "-$pid" 2> /dev/null || true
  wait "$pid" 2> /dev/null || true
  complete=$(ok_units)
  [ "$complete" -gt 0 ] && [ "$state" != "had already finished" ] &&
    with_units_done=$((with_units_done + 1))
  "$bin/diastereo" run "$work/killed.json" --quiet || fail "kill $k: the rerun failed"
  skipped=$(python3 -c "import json,sys; print(sum(u['status'] == 'skipped' for u in json.load(open(sys.argv[1]))['units']))" "$work/killed/run.json")
  [ "$skipped" -ge "$complete" ] || fail "kill $k: $complete units were complete, the rerun skipped $skipped"
  cmp -s "$work/clean/dsm.tif" "$work/killed/dsm.tif" || fail "kill $k: the DSM differs"
  echo "kill $k (after $target of $units units + ${extra} s, $state): $complete units complete, $skipped skipped, DSM identical"
done
# Kills that all landed before the first unit, or after the end, would not test the restart.
[ "$kills" -lt 3 ] || [ "$with_units_done" -gt 0 ] || fail "no kill came after a complete unit"
echo "PASS: $kills kills, $with_units_done of them after some units were complete"
