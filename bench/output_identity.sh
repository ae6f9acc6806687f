#!/usr/bin/env bash
# Byte identity of two builds' outputs, for refactors that must not change behaviour:
#   bench/output_identity.sh BIN_A BIN_B [WORK]
# Runs the same set with each build's executables in the same folder (WORK/run, so that paths
# and fingerprints match) and compares every file: rasters, PLYs, match files byte for byte,
# JSON sidecars without their volatile fields (timings, created_utc, command_line, tool
# version, peak memory). The set: diastereo run on the Pléiades ROI 700 with 300-px tiles,
# synth-scene synchronic seed 1 and diastereo run on it, lightglue-match --rpc-filter, rpc-info.
# Prints the files that differ and "N files identical, M differ"; exit 1 when any differs.
set -euo pipefail
a="$1"; b="$2"; work="${3:-/tmp/output_identity}"
data="${DIASTEREO_TEST_DATA:-$(cd "$(dirname "$0")/.." && pwd)/../shared/data}/pleiades_pair"
run_set() {  # BIN
  local bin="$1" out="$work/run"
  rm -rf "$out"; mkdir -p "$out"
  cat > "$out/pleiades.json" <<J
{"images": ["$data/img_01.tif", "$data/img_02.tif"], "roi": {"x": 150, "y": 150, "w": 700, "h": 700},
 "tiles": {"size": 300}, "output": "$out/pleiades"}
J
  "$bin/diastereo" run "$out/pleiades.json" --quiet
  "$bin/synth-scene" --preset synchronic --seed 1 -o "$out/synth" --quiet
  cat > "$out/synth.json" <<J
{"images": ["$out/synth/left.tif", "$out/synth/right.tif"], "altitude_range": [-40, 60],
 "tiles": {"size": 256}, "dsm": {"like": "$out/synth/gt_dsm.tif"}, "output": "$out/synth_run"}
J
  "$bin/diastereo" run "$out/synth.json" --quiet
  "$bin/lightglue-match" "$data/img_01.tif" "$data/img_02.tif" -o "$out/m.json" --rpc-filter --quiet
  "$bin/rpc-info" "$data/img_01.tif" --json > "$out/rpcinfo.json"
}
mkdir -p "$work"
run_set "$a"; rm -rf "$work/a"; mv "$work/run" "$work/a"
run_set "$b"; rm -rf "$work/b"; mv "$work/run" "$work/b"
python3 - "$work/a" "$work/b" <<'PY'
import filecmp, json, os, sys
a, b = sys.argv[1], sys.argv[2]
VOLATILE = {"created_utc", "timings_s", "seconds", "command_line", "tool_version", "timings",
            "points_per_second", "per_pixel_points_per_second", "peak_memory_mib"}
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
same, differ = 0, 0
for root, _, files in os.walk(a):
    for name in files:
        pa = os.path.join(root, name)
        pb = os.path.join(b, os.path.relpath(pa, a))
        if not os.path.exists(pb):
            ok = False
        elif name.endswith(".json"):
            try:
                ok = strip(json.load(open(pa))) == strip(json.load(open(pb)))
            except ValueError:
                ok = filecmp.cmp(pa, pb, shallow=False)
        else:
            ok = filecmp.cmp(pa, pb, shallow=False)
        same += ok
        differ += not ok
        if not ok:
            print("differs:", os.path.relpath(pa, a))
print(f"{same} files identical, {differ} differ")
sys.exit(1 if differ else 0)
PY
