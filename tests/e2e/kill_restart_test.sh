#!/usr/bin/env bash
# Crash-safe restart: `diastereo run` on a 4-tile synthetic scene is killed with SIGKILL at
# seeded random moments. After each kill:
#   1. a rerun finishes with exit 0;
#   2. every unit that was complete at the kill is skipped by the rerun;
#   3. the DSM is byte-identical to the one of a clean run.
#   tests/e2e/kill_restart_test.sh BIN_DIR [KILLS] [SEED]
set -euo pipefail
bin="$(cd "${1:?usage: kill_restart_test.sh BIN_DIR [KILLS] [SEED]}" && pwd)"
kills="${2:-6}"
RANDOM="${3:-42}"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
work="$(mktemp -d /tmp/diastereo-kill-test.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$bin/synth-scene" --preset synchronic --seed 1 -o "$work/scene" --quiet
config() {  # OUTPUT
  cat > "$work/$1.json" << J
{"images": ["$work/scene/left.tif", "$work/scene/right.tif"], "altitude_range": [-40, 60],
 "tiles": {"size": 256}, "dsm": {"like": "$work/scene/gt_dsm.tif"}, "output": "$work/$1"}
J
  echo "$work/$1.json"
}
start=$(date +%s.%N)
"$bin/diastereo" run "$(config clean)" --quiet || fail "the clean run failed"
clean_s=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
echo "clean run: ${clean_s} s"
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
