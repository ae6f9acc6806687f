#!/usr/bin/env bash
# Times `diastereo run --force` on the real Pléiades pair (0.5 m DSM on s2p_dsm.tif's grid, mean
# aggregation) for the cases of the tiling issue: s2p's test ROI (x=150 y=150 w=h=700) at the
# default tiles, and the whole 1024² crop at tiles of 300 and 512 px and as one tile. Prints per
# case the medians over N runs of the process wall time and of run.json's survey / units /
# merge / total, the DSM against s2p's (mean, p99, valid cells), the units whose range fell
# back or was retried, and the ratios of the tiled whole-image runs to the one-tile run.
# With S2P_CMD set (a command that runs s2p on the ROI, e.g. from ../shared/peers/s2p), it is
# timed in the same session and the ROI's ratio against it printed.
#   bench/pipeline_bench.sh [BUILD_DIR] [RUNS]      (defaults: build 3)
# Data: $DIASTEREO_TEST_DATA/pleiades_pair (default ../shared/data). Threads: all cores.
set -euo pipefail
build="${1:-build}"
runs="${2:-3}"
tool="$build/bin/diastereo"
compare="$build/bin/dsm_compare"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${DIASTEREO_TEST_DATA:-$root/../shared/data}/pleiades_pair"
[ -x "$tool" ] && [ -x "$compare" ] || { echo "no $tool or $compare: build first" >&2; exit 1; }
for f in img_01.tif img_02.tif s2p_dsm.tif; do
  [ -f "$data/$f" ] || { echo "no $data/$f: set DIASTEREO_TEST_DATA" >&2; exit 1; }
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

config() {  # name tile roi-json-or-empty
  local roi=""
  [ -n "$3" ] && roi="\"roi\": $3,"
  cat >"$out/$1.json" <<JSON
{"images": ["$data/img_01.tif", "$data/img_02.tif"], $roi
 "tiles": {"size": $2}, "dsm": {"resolution": 0.5, "aggregation": "mean", "like": "$data/s2p_dsm.tif"},
 "output": "$out/$1"}
JSON
}
config roi700 512 '{"x": 150, "y": 150, "w": 700, "h": 700}'
config whole300 300 ""
config whole512 512 ""
config whole_one 4096 ""

TIMEFORMAT='%R'
for name in roi700 whole300 whole512 whole_one; do
  for ((i = 0; i < runs; i++)); do
    { time "$tool" --quiet run "$out/$name.json" --force 2>"$out/$name.err.$i"; } 2>"$out/$name.time.$i" ||
      [ $? -eq 5 ] || { cat "$out/$name.err.$i" >&2; exit 1; }
    cp "$out/$name/run.json" "$out/$name.run.$i.json"
  done
  "$compare" "$out/$name/dsm.tif" "$data/s2p_dsm.tif" >"$out/$name.compare"
done
if [ -n "${S2P_CMD:-}" ]; then
  for ((i = 0; i < runs; i++)); do
    { time bash -c "$S2P_CMD" >/dev/null 2>&1; } 2>"$out/s2p.time.$i"
  done
fi

python3 - "$out" "$runs" <<'PY'
import json, os, re, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
med = statistics.median
def wall(name):
    return med(float(open(f"{out}/{name}.time.{i}").read().split()[-1]) for i in range(runs))
rows = {}
print(f"diastereo run on the Pléiades pair, {runs} run(s) per case, medians (s); DSM vs s2p_dsm.tif")
print(f"{'case':<10} {'units':>5} {'fallback':>8} {'retried':>7} {'wall':>6} {'total':>6} {'survey':>6} "
      f"{'units':>6} {'merge':>6} {'mean m':>7} {'p99 m':>6} {'valid':>6}")
for name in ["roi700", "whole300", "whole512", "whole_one"]:
    logs = [json.load(open(f"{out}/{name}.run.{i}.json")) for i in range(runs)]
    t = lambda k: med(l["timings_s"][k] for l in logs)
    last = logs[-1]
    src = last["tiles"]["range_sources"]
    fallback = sum(v for k, v in src.items() if k in ("rpc", "given"))
    cmp = open(f"{out}/{name}.compare").read()
    get = lambda key: float(re.search(key + r" ([-+0-9.]+)", cmp).group(1))
    rows[name] = wall(name)
    print(f"{name:<10} {len(last['units']):>5} {fallback:>8} {last['tiles']['retried']:>7} {rows[name]:6.2f} "
          f"{t('total'):6.2f} {t('survey'):6.2f} {t('units'):6.2f} {t('merge'):6.2f} "
          f"{get('mean'):+7.3f} {get('p99'):6.3f} {get('valid'):5.1f}%")
print(f"ratios (wall): whole300 / one tile {rows['whole300'] / rows['whole_one']:.2f}, "
      f"whole512 / one tile {rows['whole512'] / rows['whole_one']:.2f}")
if os.path.exists(f"{out}/s2p.time.0"):
    s2p = wall("s2p")
    print(f"s2p on the ROI: {s2p:.2f} s; diastereo roi700 / s2p = {rows['roi700'] / s2p:.3f}")
PY
echo "machine: $(nproc) cores, $(uname -m), load $(cut -d' ' -f1-3 /proc/loadavg)"
