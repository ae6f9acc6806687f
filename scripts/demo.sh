#!/usr/bin/env bash
# What diastereo does, in one command on a fresh clone: installs the Debian packages
# (scripts/setup.sh), builds, and makes two synthetic pairs with exact ground truth: a
# synchronic one (two autumn images a minute apart), where the classical matcher works, and a
# diachronic one (snowy winter against hazy summer), where it breaks. Each goes through the
# whole pipeline with SGM (and with MonSter when --model is given), is scored against its
# ground truth as the paper does (eval-mae), and the rows are printed side by side.
#
#   scripts/demo.sh [--no-setup] [--build-dir DIR] [--out DIR] [--model MONSTER.pt]
#
# Defaults: build/ (as scripts/test.sh) and demo/ in the repository. --model is a TorchScript
# MonSter exported by scripts/export_monster.py (docs/monster.md); diastereo never downloads it.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build"
out="$root/demo"
setup=1
model=""
while [ $# -gt 0 ]; do
  case "$1" in
    --no-setup) setup=0 ;;
    --build-dir) build="${2:?--build-dir needs a folder}"; shift ;;
    --out) out="${2:?--out needs a folder}"; shift ;;
    --model) model="${2:?--model needs a TorchScript file}"; shift ;;
    -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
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
  --target diastereo synth-scene eval-mae
bin="$build/bin"

if [ -n "$model" ]; then
  [ -f "$model" ] || { echo "error: --model $model: no such file" >&2; exit 3; }
  model="$(cd "$(dirname "$model")" && pwd)/$(basename "$model")"
fi
mkdir -p "$out/runs"
out="$(cd "$out" && pwd)"

# Deterministic: an existing scene folder is the same scene, so it is kept.
scene() {  # PRESET
  if [ ! -f "$out/$1/scene.json" ]; then
    say "synthetic $1 scene in $out/$1"
    "$bin/synth-scene" --preset "$1" -o "$out/$1" --quicklook -q
  fi
}
scene synchronic
scene diachronic

# One run: the DSM on the ground truth's grid (the paper's protocol rasterises on the GT grid),
# in 256 px tiles so that the run shows the tiling too, then eval-mae.
run() {  # SCENE LEFT RIGHT METHOD
  local name="$1_$4" matcher='{"method": "sgm"}' status=0
  [ "$4" = monster ] && matcher="{\"method\": \"monster\", \"model\": \"$model\"}"
  cat > "$out/$name.json" << JSON
{
  "images": [{"image": "$1/$2.tif"}, {"image": "$1/$3.tif"}],
  "matcher": $matcher,
  "tiles": {"size": 256},
  "dsm": {"like": "$1/gt_dsm.tif"},
  "output": "runs/$name"
}
JSON
  say "$1 pair, $4: $bin/diastereo run $out/$name.json"
  # Exit 5 is part of the story: across the seasons the classical matcher keeps almost nothing
  # on some tiles, which the pipeline refuses (it names them) and leaves out of the DSM.
  "$bin/diastereo" run "$out/$name.json" -q || status=$?
  echo "$status" > "$out/runs/$name.exit"
  if [ "$status" -ne 0 ] && [ "$status" -ne 5 ]; then
    say "$name: diastereo exited $status"
    return 0
  fi
  [ -f "$out/runs/$name/dsm.tif" ] || return 0
  "$bin/eval-mae" --pred "$out/runs/$name/dsm.tif" --gt "$out/$1/gt_dsm.tif" \
    -o "$out/runs/$name/report.json" --method "$4" --dataset synthetic --split "$1" \
    --aoi demo --pair "$2_$3" --error-map "$out/runs/$name/error.tif" \
    --quicklook "$out/runs/$name/error.png" -q
}
methods=(sgm)
[ -n "$model" ] && methods+=(monster)
for method in "${methods[@]}"; do
  run synchronic left right "$method"
  run diachronic winter summer "$method"
done

echo
echo "Against the ground truth (metres; completeness: share of GT cells within 1 m):"
/usr/bin/python3 "$root/scripts/demo_table.py" "$out/runs" "${methods[@]}"
cat << EOF

The classical matcher does well on the synchronic pair and breaks on the diachronic one: tiles
refused (exit 5) and a large error on what is kept.
EOF
[ -z "$model" ] && echo "Give --model MONSTER.pt for the learned rows (docs/monster.md)."
cat << EOF

Each run's folder, $out/runs/<pair>_<method>/, holds dsm.tif and its quicklook dsm.png, the
error map error.tif / error.png (DSM - GT: blue too low, red too high), report.json, run.json.
EOF
