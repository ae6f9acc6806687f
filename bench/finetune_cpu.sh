#!/usr/bin/env bash
# scripts/finetune_monster.py on this machine's CPU (docs/finetune.md, "CPU figures"):
#   1. seconds per training step, MonSter-vits and -vitl, 128² and 256² crops, batch 1, the
#      paper's 22 training iterations and max_disp 576 (the median of the steps after the first);
#   2. a curve: the loss and the validation EPE over STEPS steps from random vits weights on the
#      synthetic dataset (128² crops with the released augmentation, 4 iterations, lr 2e-4,
#      validation every STEPS/6 steps at 8 iterations on the held-out AOI).
# Random weights in the released layout (tests/stereo_net/monster_parity.py), the synthetic
# DFC dataset of the CI test (tests/scripts/finetune_test.py dataset). Writes WORK/steps.csv,
# WORK/curve.csv and WORK/curve.png (the run's own log.csv, val.csv, curves.png are in
# WORK/curve/), and prints the table.
#
#   bench/finetune_cpu.sh [BIN_DIR] [WORK] [STEPS] [TIMED_STEPS]
#     defaults: build/bin, /tmp/finetune_cpu_bench, 300 curve steps, 4 timed steps per row
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$(cd "${1:-$root/build/bin}" && pwd)"
work="${2:-/tmp/finetune_cpu_bench}"
steps="${3:-300}"
timed="${4:-4}"
py=/usr/bin/python3
threads="$(nproc)"
export DIASTEREO_BIN_DIR="$bin" PYTHONDONTWRITEBYTECODE=1
repo="${DIASTEREO_MONSTER_REPO:-$root/../shared/third_party/MonSter}"
mkdir -p "$work"
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "load average before: $(load)" >&2

# The dataset and the vits weights (the CI test's fixture), and vitl weights.
[ -f "$work/train/manifest.csv" ] || "$py" "$root/tests/scripts/finetune_test.py" dataset "$work" >&2
if [ ! -f "$work/vitl_random.pth" ]; then
  "$py" - "$work" "$repo" "$root" <<'PY' >&2
import sys
from pathlib import Path
sys.path.insert(0, sys.argv[3] + "/tests/stereo_net")
import monster_parity as mp
exporter, module = mp.export_module(Path(sys.argv[2]))
mp.random_checkpoint(exporter, module, Path(sys.argv[1]) / "vitl_random.pth", "vitl")
PY
fi

finetune() {  # finetune OUT ENCODER EXTRA...
  local out="$1" encoder="$2"; shift 2
  rm -rf "$out"
  "$py" "$root/scripts/finetune_monster.py" --monster-repo "$repo" \
    --checkpoint "$work/${encoder}_random.pth" --encoder "$encoder" --dataset "$work/train" \
    --out "$out" --val-aois SYN_102 --workers 1 --threads "$threads" --quiet "$@"
}

# 1. Seconds per step.
echo "encoder,crop,batch,train_iters,max_disp,steps,median_s_per_step,min_s,max_s" > "$work/steps.csv"
for encoder in vits vitl; do
  for crop in 128 256; do
    echo "timing $encoder ${crop}² ..." >&2
    finetune "$work/time_${encoder}_$crop" "$encoder" --steps "$timed" --batch 1 \
      --crop "$crop" "$crop" --val-aois none --save-every 0 --log-every 1000
    "$py" - "$work/time_${encoder}_$crop/log.csv" "$encoder" "$crop" "$timed" \
      >> "$work/steps.csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
seconds = [float(r["seconds"]) for r in rows[1:]] or [float(rows[0]["seconds"])]
print(f"{sys.argv[2]},{sys.argv[3]},1,22,576,{sys.argv[4]},{statistics.median(seconds):.2f},"
      f"{min(seconds):.2f},{max(seconds):.2f}")
PY
    rm -rf "$work/time_${encoder}_$crop/checkpoints"
  done
done

# 2. The curve.
every=$(( steps / 6 > 0 ? steps / 6 : 1 ))
echo "curve: $steps steps, validation every $every ..." >&2
finetune "$work/curve" vits --steps "$steps" --batch 1 --crop 128 128 --train-iters 4 \
  --lr 2e-4 --max-disp 192 --val-every "$every" --val-iters 8 --val-crop 128 128 \
  --save-every "$steps"
"$py" - "$work" <<'PY'
import csv, sys
from pathlib import Path
work = Path(sys.argv[1])
log = list(csv.DictReader(open(work / "curve" / "log.csv")))
val = {int(r["step"]): r for r in csv.DictReader(open(work / "curve" / "val.csv"))
       if r["split"] == "all"}
with open(work / "curve.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["step", "loss", "val_epe", "val_bad3"])
    for r in log:
        v = val.get(int(r["step"]), {})
        w.writerow([r["step"], r["loss"], v.get("epe", ""), v.get("bad3", "")])
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
fig, ax = plt.subplots(figsize=(7, 4))
ax.plot([int(r["step"]) for r in log], [float(r["loss"]) for r in log], lw=0.8, label="training loss")
ax.set_yscale("log"); ax.set_xlabel("step"); ax.set_ylabel("sequence loss")
ax2 = ax.twinx()
steps = sorted(val)
ax2.plot(steps, [float(val[s]["epe"]) for s in steps], "o-", color="C3", label="validation EPE")
ax2.set_ylabel("validation EPE (px)")
fig.legend(loc="upper right"); fig.tight_layout(); fig.savefig(work / "curve.png", dpi=100)
print("step,loss,val_epe,val_bad3 (validation steps)")
for s in steps:
    r = next(x for x in log if int(x["step"]) == s)
    print(f"{s},{float(r['loss']):.3f},{float(val[s]['epe']):.3f},{float(val[s]['bad3']):.3f}")
PY
echo
column -s, -t "$work/steps.csv"
echo "load average after: $(load); $threads cores; curve: $work/curve.csv, $work/curve.png"
