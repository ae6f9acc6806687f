#!/usr/bin/env bash
# The dense-matching accuracy sweep (issue 15): synthetic scenes scored against their ground
# truth, diastereo at its defaults (and any --variant) next to s2p on the same views.
#   bench/accuracy_sweep.sh [--bin DIR] [--work DIR] [--presets "synchronic hard multidate"]
#                           [--seeds "1 2 3"] [--variant NAME 'JSON patch of the config']...
#                           [--no-s2p]
# Each scene is rendered by synth-scene, matched on its first two views (multidate: a leaf-off
# and a summer view, a diachronic pair) without and with the altitude range ("blind" and
# "altrange"), rasterized on the GT grid (dsm.like) and scored by eval-mae (aligned, raw
# variant). s2p runs when it is built as docs/s2p-peer.md says ($S2PWORK/s2p,
# default /tmp/s2pwork), with its defaults and the same views. Prints a markdown table: per
# preset and mode, the mean over seeds of MAE, median |e| and completeness (|e| < 1 m), and the
# ratio of each MAE to s2p's. Results stay in WORK (default /tmp/accuracy_sweep); a rerun
# reuses the scores it finds (delete WORK/NAME to recompute one).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin="$here/../build/bin"; work=/tmp/accuracy_sweep; presets="synchronic hard multidate"
seeds="1 2 3"; run_s2p=1; variants=("defaults" "{}")
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --presets) presets="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --variant) variants+=("$2" "$3"); shift 3 ;;
    --no-s2p) run_s2p=0; shift ;;
    *) echo "usage: see the head of $0" >&2; exit 2 ;;
  esac
done
bin=$(cd "$bin" && pwd)
peers="${DIASTEREO_PEERS:-$here/../../shared/peers}/s2p"
s2pwork="${S2PWORK:-${TMPDIR:-/tmp}/s2pwork}"
if [ $run_s2p = 1 ] && { [ ! -x "$peers/s2p_run" ] || [ ! -d "$s2pwork/s2p" ]; }; then
  echo "note: s2p is not built ($s2pwork/s2p, $peers/s2p_run): the table has no s2p column" >&2
  run_s2p=0
fi
mkdir -p "$work/scenes"
py=/usr/bin/python3
for preset in $presets; do for seed in $seeds; do
  scene="$work/scenes/${preset}_$seed"
  [ -f "$scene/scene.json" ] || "$bin/synth-scene" --preset "$preset" --seed "$seed" -o "$scene" --quiet
  for mode in blind altrange; do
    run="${preset}_${seed}_$mode"
    if [ $run_s2p = 1 ] && [ ! -f "$work/s2p/$run/report.json" ]; then
      dir="$work/s2p/$run"; mkdir -p "$dir"
      "$peers/make_configs.py" "$scene" "$dir" "$mode" > /dev/null
      "$py" "$here/accuracy_table.py" --two-views "$dir/s2p_config.json"
      (cd "$dir" && rm -rf s2p_out && "$peers/s2p_run" s2p_config.json > s2p.log 2>&1) || true
      [ -f "$dir/s2p_out/dsm.tif" ] && "$bin/eval-mae" -q --pred "$dir/s2p_out/dsm.tif" \
        --gt "$scene/gt_dsm.tif" -o "$dir/report.json" --method s2p
    fi
    for ((i = 0; i < ${#variants[@]}; i += 2)); do
      name="${variants[i]}"; dir="$work/$name/$run"
      [ -f "$dir/report.json" ] && continue
      mkdir -p "$dir"
      "$py" "$here/accuracy_table.py" --config "$scene" "$mode" "${variants[i + 1]}" "$dir" \
        > "$dir/config.json"
      rm -rf "$dir/out"
      if "$bin/diastereo" run "$dir/config.json" --quiet --force > "$dir/run.log" 2>&1; then
        "$bin/eval-mae" -q --pred "$dir/out/dsm.tif" --gt "$scene/gt_dsm.tif" \
          -o "$dir/report.json" --method "$name"
      else
        echo "$name $run: diastereo failed (see $dir/run.log)" >&2
      fi
    done
  done
done; done
names=(); for ((i = 0; i < ${#variants[@]}; i += 2)); do names+=("${variants[i]}"); done
"$py" "$here/accuracy_table.py" --table "$work" ${names[@]}
