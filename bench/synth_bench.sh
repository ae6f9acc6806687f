#!/usr/bin/env bash
# Times synth-scene on each preset (default scene: 256 m at 0.5 m, two 512×512 views; multidate:
# 6 views) and prints the median of N runs. Usage: bench/synth_bench.sh [BUILD_DIR] [RUNS]
set -euo pipefail
build="${1:-build}"
runs="${2:-5}"
tool="$build/bin/synth-scene"
[ -x "$tool" ] || { echo "no $tool: build first" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
printf '%-12s %6s %10s %10s %10s\n' preset views median_s min_s max_s
for preset in synchronic diachronic hard multidate; do
  times=()
  for ((i = 0; i < runs; i++)); do
    start=$(date +%s.%N)
    "$tool" --preset "$preset" --out "$out/$preset" --quiet
    end=$(date +%s.%N)
    times+=("$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')")
  done
  views=$(ls "$out/$preset"/*.tif | grep -vc gt_)
  sorted=($(printf '%s\n' "${times[@]}" | sort -g))
  printf '%-12s %6d %10.2f %10.2f %10.2f\n' "$preset" "$views" "${sorted[$((runs / 2))]}" "${sorted[0]}" "${sorted[$((runs - 1))]}"
done
echo "machine: $(nproc) cores, $(uname -m); threads: ${OMP_NUM_THREADS:-all}"
