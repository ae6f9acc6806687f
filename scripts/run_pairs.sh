#!/usr/bin/env bash
# Runs many pipeline configs (typically one per pair) on this machine, at most N at a time,
# each `diastereo run CONFIG` with its own log; then prints a summary table.
#
#   scripts/run_pairs.sh [-j N] [--threads T] [--logs DIR] [--force] CONFIG... | --list FILE
#
# FILE: one config path per line (relative to FILE's folder; blank lines and # comments
# skipped). --threads: threads per run (default: cores / N). Exit 0 when every run succeeded,
# 5 when some failed, 1 when all failed, 2 on a usage error. Executables from DIASTEREO_BIN or
# PATH.
set -euo pipefail

usage() {
  sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
die() {
  echo "error: $1" >&2
  exit 2
}

jobs=1 threads="" logs="run_pairs-logs" force=() configs=()
read_list() {  # read_list FILE: appends its configs
  local dir line
  [ -f "$1" ] || die "$1: no such list file"
  dir="$(cd "$(dirname "$1")" && pwd)"
  while IFS= read -r line || [ -n "$line" ]; do
    line="${line%%#*}"
    line="$(echo "$line" | xargs)"  # trim
    [ -n "$line" ] || continue
    [[ "$line" = /* ]] || line="$dir/$line"
    configs+=("$line")
  done <"$1"
}
while [ $# -gt 0 ]; do
  case "$1" in
    -j|--jobs) jobs="${2:?-j needs a number}"; shift ;;
    --threads) threads="${2:?--threads needs a number}"; shift ;;
    --logs) logs="${2:?--logs needs a folder}"; shift ;;
    --force) force=(--force) ;;
    --list) read_list "${2:?--list needs a file}"; shift ;;
    -h|--help) usage ;;
    -*) echo "error: unknown option $1" >&2; usage ;;
    *) configs+=("$1") ;;
  esac
  shift
done
[ ${#configs[@]} -gt 0 ] || usage
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "-j wants a positive integer, not '$jobs'"
if [ -z "$threads" ]; then
  threads=$(( $(nproc 2>/dev/null || echo 1) / jobs ))
  [ "$threads" -ge 1 ] || threads=1
fi
[[ "$threads" =~ ^[0-9]+$ ]] || die "--threads wants a non-negative integer, not '$threads'"
for c in "${configs[@]}"; do
  [ -f "$c" ] || die "$c: no such config file"
done
if [ -n "${DIASTEREO_BIN:-}" ]; then
  diastereo="$DIASTEREO_BIN/diastereo"
else
  diastereo="$(command -v diastereo)" || die "diastereo is not on PATH (set DIASTEREO_BIN)"
fi
[ -x "$diastereo" ] || die "$diastereo is not executable"
mkdir -p "$logs"

declare -A config_of=() start_of=()  # by pid
status=() elapsed=() log_of=()        # by config index
run_one() {  # run_one INDEX: starts it in the background
  local i="$1" name
  name="$(basename "${configs[$i]}" .json)"
  log_of[i]="$logs/$(printf '%03d' "$i")_$name.log"
  "$diastereo" --threads "$threads" run "${configs[$i]}" ${force[@]+"${force[@]}"} \
    >"${log_of[$i]}" 2>&1 &
  config_of[$!]=$i
  start_of[$!]=$SECONDS
}
# reap_one: waits until some running job has ended and records how. Polls, because `wait -n`
# does not see a job that ended before it was called, which would hold its slot.
reap_one() {
  local pid rc i how
  while :; do
    for pid in "${!config_of[@]}"; do
      kill -0 "$pid" 2>/dev/null && continue
      rc=0
      wait "$pid" || rc=$?
      i="${config_of[$pid]}"
      status[i]=$rc
      elapsed[i]=$((SECONDS - start_of[$pid]))
      unset "config_of[$pid]"
      how="finished"
      [ "$rc" -eq 0 ] || how="FAILED (exit $rc)"
      echo "run_pairs: $how ${configs[$i]}" >&2
      return
    done
    sleep 0.2
  done
}

for i in "${!configs[@]}"; do
  while [ ${#config_of[@]} -ge "$jobs" ]; do reap_one; done
  run_one "$i"
done
while [ ${#config_of[@]} -gt 0 ]; do reap_one; done

failed=0
printf '%-6s %4s %7s  %s\n' status exit seconds "config (log)"
for i in "${!configs[@]}"; do
  s=ok
  [ "${status[$i]}" -eq 0 ] || { s=FAILED; failed=$((failed + 1)); }
  printf '%-6s %4d %7d  %s (%s)\n' "$s" "${status[$i]}" "${elapsed[$i]}" "${configs[$i]}" \
    "${log_of[$i]}"
done
echo "run_pairs: $((${#configs[@]} - failed)) of ${#configs[@]} succeeded"
[ "$failed" -eq 0 ] && exit 0
[ "$failed" -lt ${#configs[@]} ] && exit 5
exit 1
