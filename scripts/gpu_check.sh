#!/usr/bin/env bash
# The learned stereo path on a CUDA machine, in one go (docs/monster.md, "GPU check"):
#   1. builds monster-infer and rpc-rectify against the LibTorch bundled with this machine's
#      PyTorch >= 2 (torch.utils.cmake_prefix_path), in build-gpu/;
#   2. exports MonSter-vitl with random weights in the released layout on CUDA at 512x512 and
#      1024x1024 (32 iterations; trace vs eager checked by the export), and with PyTorch >= 2.6
#      the AOTInductor packages (.pt2) too;
#   3. runs monster-infer on real rectified Pléiades tiles that fit each shape, in fp32 and bf16,
#      3 times each, and times the forward (the sidecar's tiles[].seconds);
#   4. compares the C++ fp32 disparity with the paper's inference in Python on the same GPU;
#   5. runs the .pt2 path when both sides have it;
#   6. fine-tunes MonSter-vitl (scripts/finetune_monster.py) for 50 steps of 4 random 512x512
#      crops in bf16 on one GPU, from the random weights of step 2, on a small synthetic set in
#      make_dataset.py's layout: seconds per step and peak GPU memory (docs/finetune.md).
# Writes one JSON report (default gpu_check/report.json) and prints it. Each step has its own
# time limit, and a failed step is recorded, not fatal, so the report always comes out; the
# whole script is meant to finish within 8 minutes on one H100.
#
#   scripts/gpu_check.sh [--out DIR] [--python PYTHON] [--jobs N]
#
# Needs: a CUDA PyTorch >= 2 with torchvision, cmake, a compiler, and diastereo's other build
# dependencies (scripts/setup.sh lists them); MonSter's sources and the Pléiades pair where the
# tests look for them (DIASTEREO_MONSTER_REPO, DIASTEREO_MONSTER_PAPER_REPO,
# DIASTEREO_TEST_DATA, or ../shared/).
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/gpu_check"
python="${PYTHON:-python3}"
jobs="$(nproc 2>/dev/null || echo 4)"
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift ;;
    --python) python="$2"; shift ;;
    --jobs) jobs="$2"; shift ;;
    *) echo "usage: $0 [--out DIR] [--python PYTHON] [--jobs N]" >&2; exit 2 ;;
  esac
  shift
done
mkdir -p "$out"
steps="$out/steps.jsonl"
: > "$steps"
start_all=$(date +%s)

# step NAME LIMIT_S COMMAND...: runs it with a time limit, logs to $out/NAME.log, records the
# outcome as one JSON line.
step() {
  local name="$1" limit="$2"; shift 2
  local t0=$(date +%s) rc
  echo "gpu_check: $name ..." >&2
  timeout "$limit" "$@" > "$out/$name.log" 2>&1
  rc=$?
  printf '{"step": "%s", "exit": %d, "seconds": %d, "log": "%s"}\n' \
    "$name" "$rc" "$(( $(date +%s) - t0 ))" "$name.log" >> "$steps"
  [ "$rc" -eq 0 ] || echo "gpu_check: $name failed (exit $rc, see $out/$name.log)" >&2
  return "$rc"
}

"$python" - > "$out/environment.json" <<'EOF'
import json, torch
info = {"torch": torch.__version__, "cuda_available": torch.cuda.is_available(),
        "cuda": torch.version.cuda, "cmake_prefix_path": torch.utils.cmake_prefix_path}
if torch.cuda.is_available():
    info["device"] = torch.cuda.get_device_name(0)
print(json.dumps(info))
EOF
prefix="$("$python" -c 'import torch; print(torch.utils.cmake_prefix_path)' 2>/dev/null)"

step build 300 bash -c "cmake -S '$root' -B '$root/build-gpu' -DCMAKE_BUILD_TYPE=Release \
    -DDIASTEREO_BUILD_TESTS=OFF -DCMAKE_PREFIX_PATH='$prefix' && \
    cmake --build '$root/build-gpu' --parallel $jobs --target monster-infer rpc-rectify"
bin="$root/build-gpu/bin"

# Tiles: a ~400 px ROI rectifies into 512x512, a ~900 px one into 1024x1024.
step rectify 120 bash -c "
  data=\"\${DIASTEREO_TEST_DATA:-$root/../shared/data}/pleiades_pair\"
  '$bin/rpc-rectify' \"\$data/img_01.tif\" \"\$data/img_02.tif\" -o '$out/rect512' --roi 300 300 400 400 -q &&
  '$bin/rpc-rectify' \"\$data/img_01.tif\" \"\$data/img_02.tif\" -o '$out/rect1024' --roi 60 60 880 880 -q"

export DIASTEREO_BIN_DIR="$bin" PYTHONDONTWRITEBYTECODE=1
step export 600 bash -c "
  cd '$root/tests/stereo_net' && '$python' -c '
import sys, subprocess, torch
from pathlib import Path
sys.path.insert(0, \".\")
import monster_parity as mp
out = Path(\"$out\")
repo = mp.third_party(\"DIASTEREO_MONSTER_REPO\", \"MonSter\")
exporter, module = mp.export_module(repo)
ckpt = out / \"monster_vitl_random.pth\"
if not ckpt.exists():
    mp.random_checkpoint(exporter, module, ckpt, \"vitl\")
command = [sys.executable, str(mp.ROOT / \"scripts\" / \"export_monster.py\"), \"--monster-repo\",
           str(repo), \"--checkpoint\", str(ckpt), \"--encoder\", \"vitl\", \"--iters\", \"32\",
           \"--device\", \"cuda\", \"--shapes\", \"512x512\", \"1024x1024\",
           \"--out\", str(out / \"monster_vitl.pt\")]
subprocess.run(command, check=True)
major, minor = (int(v) for v in torch.__version__.split(\"+\")[0].split(\".\")[:2])
if (major, minor) >= (2, 6):
    subprocess.run(command[:-1] + [str(out / \"monster_vitl_aoti.pt\"), \"--aoti\"], check=False)
'"

for precision in fp32 bf16; do
  for shape in 512 1024; do
    for i in 1 2 3; do
      step "infer_${precision}_${shape}_$i" 180 "$bin/monster-infer" "$out/rect$shape/rect.json" \
        --model "$out/monster_vitl.pt" --device cuda --precision "$precision" --quiet \
        -o "$out/disp_${precision}_${shape}_$i.tif"
    done
  done
done

step parity 240 bash -c "
  cd '$root/tests/stereo_net' && '$python' -c '
import json, sys
from pathlib import Path
sys.path.insert(0, \".\")
import monster_parity as mp
out = Path(\"$out\")
ours = mp.read_float_raster(out / \"disp_fp32_512_1.tif\")[..., 0]
expected = mp.reference_disparity(out / \"rect512\" / \"rect.json\",
                                  out / \"monster_vitl_random.pth\", \"vitl\", 32, \"cuda\")
worst, kept = mp.compare_with_reference(ours, expected)
json.dump({\"max_abs_px\": worst, \"pixels\": kept}, open(out / \"parity.json\", \"w\"))
print(worst, kept)
'"

# The fine-tuning step: a synthetic training set in make_dataset.py's layout (textured
# 640x640 pairs, disparity 64 px, NaN where the match leaves the image; two AOIs, one held out
# for validation), then 50 steps of the paper's configuration but its length.
step finetune 420 bash -c "
  '$python' - '$out/finetune_data' <<'PY'
import csv, sys
from pathlib import Path
import numpy as np
import torch
root = Path(sys.argv[1])
for d in ('L', 'R', 'disparity'):
    (root / d).mkdir(parents=True, exist_ok=True)
rows = {'synchronic': [], 'diachronic': []}
for k in range(6):
    g = torch.Generator().manual_seed(k)
    base = torch.nn.functional.interpolate(torch.rand(1, 3, 80, 88, generator=g), scale_factor=8,
                                           mode='bilinear', align_corners=False)[0] * 255
    left, right = base[:, :640, :640], base[:, :640, 64:704]
    disparity = np.full((640, 640, 1), 64.0, np.float32)
    disparity[:, :64] = np.nan
    aoi = 'GPU_001' if k < 4 else 'GPU_002'
    name = f'{aoi}_{2 * k + 1:03d}_RGB-{aoi}_{2 * k + 2:03d}_RGB'
    np.save(root / 'L' / f'{name}.npy', left.permute(1, 2, 0).numpy().astype(np.float32))
    np.save(root / 'R' / f'{name}.npy', right.permute(1, 2, 0).numpy().astype(np.float32))
    np.save(root / 'disparity' / f'{name}.npy', disparity)
    for d in ('L', 'R', 'disparity'):
        (root / d / f'{name}.npy').rename(root / d / f'{name}.iio')
    rows['synchronic' if k % 2 else 'diachronic'].append(name.split('-'))
with open(root / 'sinchronic_pairs.csv', 'w', newline='') as f:
    w = csv.writer(f); w.writerow(['left_image', 'right_image'])
    w.writerows([[l + '.tif', r + '.tif'] for l, r in rows['synchronic']])
with open(root / 'diachronic_pairs.csv', 'w', newline='') as f:
    w = csv.writer(f); w.writerow(['left_image', 'right_image', 'num_sift_matches'])
    w.writerows([[l + '.tif', r + '.tif', 10] for l, r in rows['diachronic']])
PY
  ckpt='$out/monster_vitl_random.pth'
  if [ ! -f \"\$ckpt\" ]; then
    cd '$root/tests/stereo_net' && '$python' -c '
import sys; from pathlib import Path; sys.path.insert(0, \".\"); import monster_parity as mp
e, m = mp.export_module(mp.third_party(\"DIASTEREO_MONSTER_REPO\", \"MonSter\"))
mp.random_checkpoint(e, m, Path(sys.argv[1]), \"vitl\")' \"\$ckpt\"
  fi
  repo=\"\${DIASTEREO_MONSTER_REPO:-$root/../shared/third_party/MonSter}\"
  rm -rf '$out/finetune'
  '$python' '$root/scripts/finetune_monster.py' --monster-repo \"\$repo\" --checkpoint \"\$ckpt\" \
    --encoder vitl --dataset '$out/finetune_data' --out '$out/finetune' --steps 50 --batch 4 \
    --crop 512 512 --device cuda --precision bf16 --val-aois GPU_002 --val-every 0 \
    --save-every 50 --log-every 10 --workers 4"

if ls "$out"/monster_vitl_aoti_512x512.pt2 >/dev/null 2>&1; then
  step infer_pt2_512 180 "$bin/monster-infer" "$out/rect512/rect.json" \
    --model "$out/monster_vitl_aoti_512x512.pt2" --device cuda --quiet -o "$out/disp_pt2_512.tif"
fi

"$python" - "$out" "$(( $(date +%s) - start_all ))" <<'EOF'
import json, statistics, sys
from pathlib import Path
out, total = Path(sys.argv[1]), int(sys.argv[2])
report = {"environment": json.loads((out / "environment.json").read_text() or "{}"),
          "steps": [json.loads(l) for l in (out / "steps.jsonl").read_text().splitlines() if l],
          "total_seconds": total, "forward_s": {}, "trace_vs_eager_px": None}
for precision in ("fp32", "bf16"):
    for shape in (512, 1024):
        times = []
        for i in (1, 2, 3):
            sidecar = out / f"disp_{precision}_{shape}_{i}.json"
            if sidecar.exists():
                times += [t["seconds"] for t in json.loads(sidecar.read_text())["tiles"]]
        if times:
            report["forward_s"][f"{precision}_{shape}"] = {
                "median": statistics.median(times), "first": times[0], "runs": len(times)}
try:
    import torch
    extra = {"diastereo.json": ""}
    torch.jit.load(str(out / "monster_vitl.pt"), map_location="cpu", _extra_files=extra)
    report["trace_vs_eager_px"] = json.loads(extra["diastereo.json"])["trace_vs_eager_px"]
except Exception as e:  # the export step failed: its log says why
    report["trace_vs_eager_px"] = f"unavailable: {e}"
if (out / "parity.json").exists():
    report["cpp_vs_python_fp32"] = json.loads((out / "parity.json").read_text())
if (out / "disp_pt2_512.json").exists():
    report["pt2_forward_s"] = json.loads((out / "disp_pt2_512.json").read_text())["tiles"][0]["seconds"]
log = out / "finetune" / "log.csv"
if log.exists():
    import csv
    rows = list(csv.DictReader(open(log)))
    timed = [float(r["seconds"]) for r in rows[5:]]  # after the warm-up steps
    val = [r for r in csv.DictReader(open(out / "finetune" / "val.csv")) if r["split"] == "all"]
    report["finetune_vitl_512_bf16"] = {
        "steps": len(rows), "batch": 4,
        "s_per_step_median": statistics.median(timed) if timed else None,
        "peak_memory_gib": max(float(r["peak_memory_gib"] or 0) for r in rows),
        "first_loss": float(rows[0]["loss"]), "last_loss": float(rows[-1]["loss"]),
        "val_epe": float(val[-1]["epe"]) if val else None}
(out / "report.json").write_text(json.dumps(report, indent=2))
print(json.dumps(report, indent=2))
EOF
