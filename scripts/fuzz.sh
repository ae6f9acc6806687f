#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for SECONDS each (default 60), seeded from
# tests/fuzz/corpus/<target>/ and the real files of ../shared/data, and prints executions per
# target. A crash, leak, timeout (> 10 s for one input) or out-of-memory (> 2 GiB) stops with
# the reproducer saved as FUZZ_DIR/<target>/crash-*; turn it into a regression input under
# tests/fuzz/corpus/<target>/ once fixed. FUZZ_SEED (default 1: the same inputs every run,
# as CI needs; 0: a new seed each run, for long searches).
# --runs N stops each target after N inputs instead (with the fixed seed: the same inputs on
# every machine, which is what CI runs; SECONDS then only bounds the time).
#   scripts/fuzz.sh [--build-dir DIR] [--runs N] [SECONDS] [TARGET...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build-san"; seconds=60; only=(); runs=-1
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) build="$2"; shift ;;
    --runs) runs="$2"; shift ;;
    [0-9]*) seconds="$1" ;;
    *) only+=("$1") ;;
  esac
  shift
done
if [ ! -d "$build/fuzz" ]; then
  echo "fuzz.sh: no fuzz targets in $build/fuzz; build them with scripts/sanitize.sh" >&2
  exit 2
fi
data="${DIASTEREO_TEST_DATA:-$root/../shared/data}"
work="${FUZZ_DIR:-${TMPDIR:-/tmp}/diastereo_fuzz}"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
status=0
printf '| target | seconds | executions | exec/s | result |\n|---|---|---|---|---|\n'
for exe in "$build"/fuzz/*_fuzz; do
  name=$(basename "$exe")
  if [ ${#only[@]} -gt 0 ] && [[ ! " ${only[*]} " == *" $name "* ]]; then continue; fi
  corpus="$work/$name/corpus"; mkdir -p "$corpus"
  seeds=("$root/tests/fuzz/corpus/${name%_fuzz}")
  case "$name" in
    rpc_fuzz) [ -d "$data/rpc" ] && seeds+=("$data/rpc") ;;
  esac
  log="$work/$name/log.txt"
  if (cd "$work/$name" && "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -seed="${FUZZ_SEED:-1}" -runs="$runs" \
        -max_len=65536 -print_final_stats=1 "$corpus" "${seeds[@]}" > "$log" 2>&1); then
    result=ok
  else
    result="FAILED (see $log)"; status=1
  fi
  # Not into $runs: that is the --runs bound of the next target.
  # The last report: a crash prints the statistics twice (at the crash and at the exit).
  executed=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1)
  executed=${executed:-0} rate=${rate:-0}
  elapsed=$((rate > 0 ? executed / rate : 0))
  printf '| %s | %s | %s | %s | %s |\n' "$name" "$elapsed" "$executed" "$rate" "$result"
done
exit $status
