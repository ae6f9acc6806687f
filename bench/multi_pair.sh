#!/usr/bin/env bash
# Several images with pointing errors (issue 16): a multidate synthetic stack whose views each
# have their own RPC bias, run with every pair ("pairs": "all") three ways:
#   none        no correction (dsm.register_heights false)
#   register    height registration of the pairs before fusion (the default)
#   ba+register bundle_adjust true, then registration
# and each pair alone. Prints, per variant, the pairwise agreement of the pairs' DSMs before
# registration (median over the pairs of pairs of |median Δh|, and the largest), the fused MAE
# against the GT on all cells and on the cells of the best single pair, and the run time.
#   bench/multi_pair.sh [--bin DIR] [--work DIR] [--seeds "2"] [--views 4]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin="$here/../build/bin"; work=/tmp/multi_pair; seeds="2"; views=4
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --views) views="$2"; shift 2 ;;
    *) echo "usage: see the head of $0" >&2; exit 2 ;;
  esac
done
bin=$(cd "$bin" && pwd); py=/usr/bin/python3
mkdir -p "$work"
for seed in $seeds; do
  scene="$work/scene_${seed}_$views"
  [ -f "$scene/scene.json" ] || "$py" "$here/multi_pair.py" scene "$bin" "$seed" "$views" "$scene"
  for variant in none register ba+register pairs; do
    "$py" "$here/multi_pair.py" run "$bin" "$scene" "$variant" "$work/${seed}_$variant"
  done
done
MULTI_PAIR_BIN="$bin" "$py" "$here/multi_pair.py" table "$work" $seeds
