#!/usr/bin/env bash
# What diastereo does, in one command on a fresh clone: installs the Debian packages
# (scripts/setup.sh), builds, makes a synthetic diachronic pair (snowy winter against hazy
# summer, with exact ground truth), runs the whole pipeline with the classical matcher (SGM),
# scores the DSM against the ground truth as the paper does (eval-mae) and prints the table.
#
#   scripts/demo.sh [--no-setup] [--build-dir DIR] [--out DIR]
#
# Defaults: build/ (as scripts/test.sh) and demo/ in the repository.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build"
out="$root/demo"
setup=1
while [ $# -gt 0 ]; do
  case "$1" in
    --no-setup) setup=0 ;;
    --build-dir) build="${2:?--build-dir needs a folder}"; shift ;;
    --out) out="${2:?--out needs a folder}"; shift ;;
    -h|--help) sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "error: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
say() { echo "demo: $*" >&2; }

if [ "$setup" -eq 1 ]; then
  "$root/scripts/setup.sh"
fi

say "building in $build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --parallel "$(nproc 2>/dev/null || echo 2)" \
  --target diastereo synth-scene eval-mae eval-table
bin="$build/bin"

mkdir -p "$out"
out="$(cd "$out" && pwd)"
scene="$out/scene"
if [ ! -f "$scene/scene.json" ]; then  # deterministic: an existing scene is the same scene
  say "synthetic diachronic scene in $scene"
  "$bin/synth-scene" --preset diachronic -o "$scene" --quicklook
fi

# The DSM on the ground truth's grid (the paper's protocol rasterises on the GT grid), in
# 256 px tiles so that the run shows the tiling too.
cat >"$out/config.json" <<EOF
{
  "images": [{"image": "scene/winter.tif"}, {"image": "scene/summer.tif"}],
  "matcher": {"method": "sgm"},
  "tiles": {"size": 256},
  "dsm": {"like": "scene/gt_dsm.tif"},
  "output": "run"
}
EOF
say "pipeline: $bin/diastereo run $out/config.json"
# Exit 5 is part of the story: across the seasons the classical matcher keeps almost nothing
# on some tiles, which the pipeline refuses (named above) and leaves out of the DSM it writes
# from the others.
status=0
"$bin/diastereo" run "$out/config.json" || status=$?
if [ "$status" -eq 5 ]; then
  say "some tiles were refused (exit 5): the classical matcher's failure on this pair"
elif [ "$status" -ne 0 ]; then
  exit "$status"
fi

run="$out/run"
say "evaluation against the ground truth"
"$bin/eval-mae" --pred "$run/dsm.tif" --gt "$scene/gt_dsm.tif" -o "$run/report.json" \
  --method sgm --dataset synthetic --split diachronic --aoi demo --pair winter_summer \
  --error-map "$run/error.tif" --quicklook "$run/error.png"

echo
echo "MAE against the ground truth (metres):"
if [ -x "$bin/eval-table" ]; then
  "$bin/eval-table" "$run/report.json"
else
  python3 -c 'import json, sys; print(json.dumps(json.load(open(sys.argv[1]))["mae"], indent=2))' \
    "$run/report.json"
fi
cat <<EOF

DSM              $run/dsm.tif
DSM quicklook    $run/dsm.png
error map        $run/error.tif  (aligned DSM - GT, trees and water masked)
error quicklook  $run/error.png  (blue: too low, red: too high)
report, run log  $run/report.json, $run/run.json
EOF
