#!/usr/bin/env bash
# Triangulation throughput: the default lattice solver against the exact per-pixel solver
# (triangulate --exact) on the same disparity, in the same run; medians of N runs and the ratio.
#   bench/triangulate_bench.sh [BUILD_DIR] [RUNS] [DISP_JSON]
# Without DISP_JSON it makes one: the Pléiades pair of $DIASTEREO_TEST_DATA (ROI 150 150 700 700)
# through rpc-rectify and sgm-match.
set -euo pipefail
build=${1:-build}
runs=${2:-5}
disp=${3:-}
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
for mode in lattice exact; do
  for i in $(seq "$runs"); do
    flag=""
    [ "$mode" = exact ] && flag="--exact"
    "$bin/triangulate" "$disp" -o "$work/$mode$i/height.tif" --no-cloud --quiet $flag
  done
done
python3 - "$work" "$runs" <<'PY'
import json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
med = {}
for mode in ("lattice", "exact"):
    docs = [json.load(open(f"{work}/{mode}{i}/height.json")) for i in range(1, runs + 1)]
    t = statistics.median(d["timings_s"]["triangulation"] for d in docs)
    loop = statistics.median(d["timings_s"]["per_pixel"] for d in docs)
    setup = statistics.median(d["timings_s"]["lattice"] for d in docs)
    n = docs[0]["counts"]["with_disparity"]
    med[mode] = n / t
    print(f"{mode:8s} {n:9d} points  median {t:7.3f} s (lattice {setup:6.3f} s, per-pixel "
          f"loop {loop:6.3f} s)  {n / t / 1e6:6.2f} M points/s, loop {n / loop / 1e6:6.2f} M/s")
print(f"lattice / exact: {med['lattice'] / med['exact']:.1f}x")
PY
