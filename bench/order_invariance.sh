#!/usr/bin/env bash
# Listing the same images in another order changes nothing (issue 33,
# docs/design/absolute-heights.md): a synthetic four-view multidate stack whose first view is
# 0.8 px off along its epipolar direction, `diastereo run` with `pairs: all` and the default
# config (bundle adjustment on) in every one of the 24 orders; each fused DSM against order 0123
# (median Δ, median |Δ| over the common cells) and against the ground truth (level). One table.
#   bench/order_invariance.sh [BUILD_DIR] [DEM]   (DEM: also anchor to this DEM)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-$root/build}/bin"
dem="${2:-}"
work="$(mktemp -d /tmp/diastereo-order.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$bin/synth-scene" --preset multidate --views 4 --quiet --view-bias-epipolar 0,1,0.8 -o "$work/scene"
extra=""
[ -n "$dem" ] && extra=", \"dem\": \"$dem\""
orders=$(/usr/bin/python3 -c "import itertools; print(' '.join(''.join(map(str, p)) for p in itertools.permutations(range(4))))")
for o in $orders; do
  images=""
  for k in $(echo "$o" | fold -w1); do images="$images\"$work/scene/view_0$((k + 1)).tif\","; done
  echo "{\"images\": [${images%,}], \"pairs\": \"all\", \"dsm\": {\"like\": \"$work/scene/gt_dsm.tif\"},
   \"output\": \"$work/o$o\"$extra}" > "$work/o$o.json"
  start=$(date +%s.%N)
  "$bin/diastereo" run "$work/o$o.json" --quiet || echo "order $o: exit $?"
  echo "$o $(echo "$(date +%s.%N) - $start" | bc)" >> "$work/times.txt"
done
/usr/bin/python3 - "$work" $orders << 'PY'
import sys, numpy as np
from osgeo import gdal
work, orders = sys.argv[1], sys.argv[2:]
read = lambda p: gdal.Open(p).ReadAsArray().astype(float)
gt, base = read(f"{work}/scene/gt_dsm.tif"), read(f"{work}/o{orders[0]}/dsm.tif")
times = dict(l.split() for l in open(f"{work}/times.txt"))
print("| order | level vs GT (median, m) | median Δ vs 0123 (m) | median \\|Δ\\| (m) | cells | s |")
print("|---|---|---|---|---|---|")
worst = 0
for o in orders:
    d = read(f"{work}/o{o}/dsm.tif")
    g = np.isfinite(d) & np.isfinite(gt)
    m = np.isfinite(d) & np.isfinite(base)
    e = d[m] - base[m]
    worst = max(worst, abs(np.median(e)), np.median(np.abs(e)))
    print(f"| {o} | {np.median(d[g] - gt[g]):+.3f} | {np.median(e):+.4f} | "
          f"{np.median(np.abs(e)):.4f} | {m.sum()} | {float(times[o]):.1f} |")
print(f"\nworst |median Δ| or median |Δ| against order {orders[0]}: {worst:.4f} m (bar: 0.05 m)")
PY
