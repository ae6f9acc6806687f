#!/usr/bin/env bash
# Peak memory of triangulate by cloud format: no cloud, PLY (built in memory, then written) and
# LAS (streamed 64 rows at a time), on the same disparity, measured by /usr/bin/time -v.
#   bench/las_memory.sh [BUILD_DIR] [DISP_JSON]
# Without DISP_JSON it makes one: the Pléiades pair of $DIASTEREO_TEST_DATA (ROI 150 150 700 700)
# through rpc-rectify and sgm-match, as bench/triangulate_bench.sh does.
set -euo pipefail
build=${1:-build}
disp=${2:-}
bin="$build/bin"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ -z "$disp" ]; then
  data=${DIASTEREO_TEST_DATA:-"$(dirname "$0")/../../shared/data"}
  "$bin/rpc-rectify" "$data/pleiades_pair/img_01.tif" "$data/pleiades_pair/img_02.tif" \
    -o "$work/rect" --roi 150 150 700 700 --extend-left --quiet
  "$bin/sgm-match" "$work/rect/rect.json" -o "$work/rect/disp.tif" --quiet
  disp="$work/rect/disp.json"
fi
printf '%-8s %10s %14s %12s\n' format points "peak RSS (MB)" "cloud (MB)"
for format in none ply las; do
  args=(--format "$format")
  [ "$format" = none ] && args=(--no-cloud)
  /usr/bin/time -v "$bin/triangulate" "$disp" -o "$work/$format/height.tif" --quiet "${args[@]}" \
    2>"$work/$format.time"
  rss_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$work/$format.time")
  points=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['counts']['points'])" \
    "$work/$format/height.json")
  size=0
  [ "$format" != none ] && size=$(stat -c %s "$work/$format/cloud.$format")
  awk -v f="$format" -v n="$points" -v r="$rss_kb" -v s="$size" \
    'BEGIN { printf "%-8s %10d %14.1f %12.1f\n", f, n, r / 1024, s / 1048576 }'
done
