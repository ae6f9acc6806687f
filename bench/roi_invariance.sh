#!/usr/bin/env bash
# The same ground gives the same heights whatever the ROI (issue 33, docs/design/pair-survey.md):
# diastereo run on the whole Pléiades pair, then on N seeded random ROIs of 200–700 px, each DSM
# compared with the whole-image DSM over the cells both have (median and p99 of |Δ|), and with
# s2p's DSM. One table.
#   bench/roi_invariance.sh [BUILD_DIR] [N=20] [SEED=33]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-$root/build}/bin"
n="${2:-20}" seed="${3:-33}"
data="${DIASTEREO_TEST_DATA:-$root/../shared/data}/pleiades_pair"
[ -f "$data/img_01.tif" ] || { echo "no $data/img_01.tif (DIASTEREO_TEST_DATA)"; exit 77; }
work="$(mktemp -d /tmp/diastereo-roi.XXXXXX)"
trap 'rm -rf "$work"' EXIT
config() {  # NAME ROI_JSON
  echo "{\"images\": [\"$data/img_01.tif\", \"$data/img_02.tif\"], $2
 \"dsm\": {\"like\": \"$data/s2p_dsm.tif\"}, \"output\": \"$work/$1\"}" > "$work/$1.json"
  "$bin/diastereo" run "$work/$1.json" --quiet
}
config whole ""
/usr/bin/python3 - "$n" "$seed" > "$work/rois.txt" << 'PY'
import random, sys
n, seed = int(sys.argv[1]), int(sys.argv[2])
rng = random.Random(seed)
for _ in range(n):
    w, h = rng.randint(200, 700), rng.randint(200, 700)
    print(rng.randint(0, 1024 - w), rng.randint(0, 1024 - h), w, h)
PY
i=0
while read -r x y w h; do
  i=$((i + 1))
  config "roi_$i" "\"roi\": {\"x\": $x, \"y\": $y, \"w\": $w, \"h\": $h}," || echo "roi $i exit $?"
done < "$work/rois.txt"
/usr/bin/python3 - "$work" "$data/s2p_dsm.tif" << 'PY'
import sys, numpy as np
from osgeo import gdal
work, s2p = sys.argv[1:]
def read(p):
    return gdal.Open(p).ReadAsArray().astype(float)
whole, theirs = read(f"{work}/whole/dsm.tif"), read(s2p)
rois = [l.split() for l in open(f"{work}/rois.txt")]
print("| ROI (x y w h) | cells | median \\|Δ\\| vs whole (m) | p99 \\|Δ\\| (m) | mean Δ (m) | MAE vs s2p (m) |")
print("|---|---|---|---|---|---|")
med, p99 = [], []
for i, r in enumerate(rois, 1):
    try:
        d = read(f"{work}/roi_{i}/dsm.tif")
    except Exception:
        print(f"| {' '.join(r)} | failed | | | | |"); continue
    m = np.isfinite(d) & np.isfinite(whole)
    e = d[m] - whole[m]
    s = np.isfinite(d) & np.isfinite(theirs)
    med.append(np.median(np.abs(e))); p99.append(np.percentile(np.abs(e), 99))
    print(f"| {' '.join(r)} | {m.sum()} | {med[-1]:.3f} | {p99[-1]:.3f} | {e.mean():+.3f} | "
          f"{np.abs(d[s] - theirs[s]).mean():.3f} |")
print(f"\nworst median |Δ| {max(med):.3f} m, worst p99 {max(p99):.3f} m over {len(med)} ROIs "
      f"(bars: 0.05 and 0.5 m); whole image vs s2p MAE "
      f"{np.nanmean(np.abs(whole - theirs)):.3f} m")
PY
