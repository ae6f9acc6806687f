#!/usr/bin/env bash
# Times the whole pipeline (`diastereo run --force`) on the real Pléiades pair, on s2p's test
# ROI (x=150 y=150 w=h=700 px of img_01, 0.5 m DSM), and prints per stage the median over N
# runs of the time from run.json (stages summed over the units), the merge and the total.
#   bench/pipeline_bench.sh [BUILD_DIR] [RUNS] [TILE_SIZE]      (defaults: build 3 512)
# Data: $DIASTEREO_TEST_DATA/pleiades_pair (default /work/shared/data). Threads: all cores.
set -euo pipefail
build="${1:-build}"
runs="${2:-3}"
tile="${3:-512}"
tool="$build/bin/diastereo"
data="${DIASTEREO_TEST_DATA:-/work/shared/data}/pleiades_pair"
[ -x "$tool" ] || { echo "no $tool: build first" >&2; exit 1; }
for f in img_01.tif img_02.tif; do
  [ -f "$data/$f" ] || { echo "no $data/$f: set DIASTEREO_TEST_DATA" >&2; exit 1; }
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cat >"$out/config.json" <<EOF
{"images": ["$data/img_01.tif", "$data/img_02.tif"],
 "roi": {"x": 150, "y": 150, "w": 700, "h": 700},
 "tiles": {"size": $tile}, "dsm": {"resolution": 0.5}, "output": "$out/run"}
EOF

# CPU time too: on a shared machine the wall time says more about the neighbours.
TIMEFORMAT='%R %U %S'
for ((i = 0; i < runs; i++)); do
  { time "$tool" --quiet run "$out/config.json" --force 2>"$out/stderr.$i"; } 2>"$out/time.$i" ||
    { cat "$out/stderr.$i" >&2; exit 1; }
  cp "$out/run/run.json" "$out/run.$i.json"
done

# One row per stage: median, min, max over the runs.
python3 - "$out" "$runs" <<'EOF'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
rows = {}
for i in range(runs):
    run = json.load(open(f"{out}/run.{i}.json"))
    t = run["timings_s"]
    for stage, s in t["stages_summed_over_units"].items():
        rows.setdefault(stage, []).append(s)
    rows.setdefault("merge", []).append(t["merge"])
    rows.setdefault("total (run.json)", []).append(t["total"])
    wall, user, system = map(float, open(f"{out}/time.{i}").read().split())
    rows.setdefault("wall (process)", []).append(wall)
    rows.setdefault("cpu (user+sys)", []).append(user + system)
    rows.setdefault("peak memory MiB", []).append(run["peak_memory_mib"])
    units = len(run["units"])
print(f"diastereo run on the Pléiades ROI 700x700 px, {units} unit(s), {runs} run(s)")
print(f"{'stage':<18} {'median':>9} {'min':>9} {'max':>9}")
for name, v in rows.items():
    print(f"{name:<18} {statistics.median(v):9.2f} {min(v):9.2f} {max(v):9.2f}")
EOF
echo "times in seconds (stages summed over units); machine: $(nproc) cores, $(uname -m)"
