#!/usr/bin/env python3
"""scripts/finetune_monster.py on the real MonSter architecture (ctest finetune.*, label python).

  dataset WORK   a tiny synthetic DFC dataset (synth-scene --layout dfc, two AOIs) through
                 scripts/make_dataset.py, and random MonSter-vits weights in the released layout
                 (tests/stereo_net/monster_parity.py's random_checkpoint)
  overfit WORK [--full]
                 one batch, 96×96, --train-iters 4, 20 steps (--full: 40, ~2.5 min on 2
                 cores, too long for CI): the last loss at most half the first; the run folder's
                 files (checkpoint layout, state, log, val, curves, config)
  resume   WORK  12 steps straight (64×64, augmented) against 6 (--stop-after) + 6 resumed:
                 identical weights and losses
  export   WORK  the overfit run's last checkpoint through export_monster.py and monster-infer
  errors   WORK  bad input: one `error:` line, the documented exit status, no run folder left

MonSter's sources come from DIASTEREO_MONSTER_REPO (default MonSter in CMake's
DIASTEREO_THIRD_PARTY); without them, or without torch for /usr/bin/python3, every case skips
(exit 77) with a message. DIASTEREO_BIN_DIR names the built executables.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "support"))
sys.path.insert(0, str(ROOT / "tests" / "stereo_net"))
from parity_support import fail, run, skip, third_party  # noqa: E402

SCRIPT = ROOT / "scripts" / "finetune_monster.py"
AOIS = {"SYN_101": 1, "SYN_102": 2}  # AOI -> synth-scene seed (as tests/e2e/reproduce_test.sh)
VAL_AOI = "SYN_102"


def requirements() -> Path:
    """The MonSter checkout, after checking torch; skips when either is missing."""
    try:
        import torch  # noqa: F401
    except ImportError:
        skip(f"{sys.executable} cannot import torch (scripts/setup.sh installs python3-torch)")
    if "DIASTEREO_BIN_DIR" not in os.environ:
        fail("DIASTEREO_BIN_DIR must name the folder of the built executables")
    return third_party("DIASTEREO_MONSTER_REPO", "MonSter", "core/monster.py")


def tool(name: str) -> Path:
    return Path(os.environ["DIASTEREO_BIN_DIR"]) / name


def finetune(repo: Path, work: Path, out: Path, *extra, expect=0, checkpoint=None):
    """finetune_monster.py with the cheap settings every case shares."""
    command = [sys.executable, SCRIPT, "--monster-repo", repo,
               "--checkpoint", checkpoint or work / "vits_random.pth", "--encoder", "vits",
               "--dataset", work / "train", "--out", out, "--val-aois", VAL_AOI,
               "--max-disp", "192", "--workers", "0", "--threads", "2", *extra]
    started = time.time()
    result = run(command, cwd=work, expect=expect)
    return result, time.time() - started


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def needs(work: Path, *files: str) -> None:
    for name in files:
        if not (work / name).exists():
            fail(f"{work / name} missing: the finetune.dataset / finetune.overfit tests make it")


# ----------------------------------------------------------------------------------------------


def dataset(work: Path) -> None:
    repo = requirements()
    work.mkdir(parents=True, exist_ok=True)
    started = time.time()
    for aoi, seed in AOIS.items():
        if not (work / "data" / aoi / "scene.json").is_file():
            run([tool("synth-scene"), "--preset", "multidate", "--views", "4", "--layout", "dfc",
                 "--aoi", aoi, "--seed", str(seed), "-o", work / "data" / aoi, "--quiet"])
    run([sys.executable, ROOT / "scripts" / "make_dataset.py", "--dataset", work / "data",
         "--out", work / "train", "--diachronic", "2", "--synchronic", "1",
         "--bin", tool(""), "-j", "2", "--quiet"])
    import monster_parity
    export_monster, monster_module = monster_parity.export_module(repo)
    monster_parity.random_checkpoint(export_monster, monster_module, work / "vits_random.pth")
    rows = read_csv(work / "train" / "manifest.csv")
    print(f"dataset: {len(rows)} pairs ({sum(r['split'] == 'synchronic' for r in rows)} "
          f"synchronic) in {time.time() - started:.0f} s")


def overfit(work: Path, full: bool) -> None:
    repo = requirements()
    needs(work, "train/manifest.csv", "vits_random.pth")
    out = work / "overfit"
    if out.exists():
        import shutil
        shutil.rmtree(out)
    steps = 40 if full else 20
    result, seconds = finetune(repo, work, out, "--overfit-batch", "--steps", str(steps),
                               "--batch", "1", "--crop", "96", "96", "--train-iters", "4",
                               "--lr", "1e-3", "--val-every", "0", "--val-iters", "8",
                               "--save-every", str(steps // 2), "--quiet")
    if result.stderr.strip() or result.stdout.strip():
        fail(f"--quiet printed:\n{result.stdout[-1000:]}{result.stderr[-2000:]}")
    log = read_csv(out / "log.csv")
    losses = [float(r["loss"]) for r in log]
    if [int(r["step"]) for r in log] != list(range(1, steps + 1)):
        fail(f"log.csv steps {[r['step'] for r in log]}")
    print(f"overfit: loss {losses[0]:.2f} -> {losses[-1]:.2f} in {steps} steps ({seconds:.0f} s)")
    if not losses[-1] <= 0.5 * losses[0]:
        fail(f"the last loss {losses[-1]:.3f} is not at most half the first {losses[0]:.3f}")
    check_run_folder(out, steps)
    (work / "overfit_last.txt").write_text(f"step_{steps:06d}.pth\n")  # for the export case


def check_run_folder(out: Path, steps: int) -> None:
    import torch
    checkpoints = sorted(p.name for p in (out / "checkpoints").iterdir())
    last = f"step_{steps:06d}"
    expected = [f"step_{steps // 2:06d}.pth", f"{last}.pth", f"{last}.state.pth"]
    if checkpoints != expected:
        fail(f"checkpoints/ holds {checkpoints} (expected {expected}: the newest state only)")
    weights = torch.load(str(out / "checkpoints" / f"{last}.pth"), map_location="cpu")
    if not all(k.startswith("module.") and torch.is_tensor(v) for k, v in weights.items()):
        fail(f"{last}.pth is not the released layout (a flat state dict of module. keys)")
    state = torch.load(str(out / "checkpoints" / f"{last}.state.pth"), map_location="cpu")
    if sorted(state) != ["data_order", "optimizer", "rng", "scheduler", "step"]:
        fail(f"{last}.state.pth keys {sorted(state)}")
    val = read_csv(out / "val.csv")
    if (not val or {r["step"] for r in val} != {str(steps)}
            or "all" not in {r["split"] for r in val}):
        fail(f"val.csv {val}")
    for r in val:
        if not (float(r["epe"]) >= 0 and 0 <= float(r["bad1"]) <= 1 and int(r["pixels"]) > 0):
            fail(f"val.csv row {r}")
    if (out / "curves.png").read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        fail("curves.png is not a PNG")
    config = json.loads((out / "config.json").read_text())
    pairs = config["dataset"]["pairs"]
    if (config["options"]["crop"] != [96, 96] or config["torch_version"] != torch.__version__
            or sum(pairs["val"].values()) == 0 or pairs["val_aois"] != [VAL_AOI]):
        fail(f"config.json {config}")
    leftovers = [p for p in out.rglob("*") if ".partial" in p.name]
    if leftovers:
        fail(f"temporary files left: {leftovers}")


def resume(work: Path) -> None:
    repo = requirements()
    needs(work, "train/manifest.csv", "vits_random.pth")
    import shutil
    import torch
    common = ["--steps", "12", "--batch", "1", "--crop", "64", "64", "--border", "8",
              "--train-iters", "2", "--val-iters", "8", "--val-every", "0",
              "--save-every", "6", "--quiet"]
    for name in ("straight", "resumed"):
        shutil.rmtree(work / name, ignore_errors=True)
    _, straight = finetune(repo, work, work / "straight", *common)
    _, first = finetune(repo, work, work / "resumed", *common, "--stop-after", "6", expect=5)
    _, second = finetune(repo, work, work / "resumed", *common, "--resume")
    a = torch.load(str(work / "straight" / "checkpoints" / "step_000012.pth"))
    b = torch.load(str(work / "resumed" / "checkpoints" / "step_000012.pth"))
    different = [k for k in a if not torch.equal(a[k], b[k])]
    print(f"resume: 12 steps {straight:.0f} s; 6 + 6 resumed {first:.0f} + {second:.0f} s; "
          f"{len(a) - len(different)}/{len(a)} tensors identical")
    if different or sorted(a) != sorted(b):
        fail(f"{len(different)} tensors differ after resuming, first {different[:3]}")
    log_a, log_b = (read_csv(work / n / "log.csv") for n in ("straight", "resumed"))
    if [r["loss"] for r in log_a] != [r["loss"] for r in log_b]:
        fail("the resumed run's log.csv losses differ from the straight run's")
    config = json.loads((work / "resumed" / "config.json").read_text())
    if [r["step"] for r in config["resumed"]] != [6]:
        fail(f"config.json resumed {config['resumed']}")
    # A resumed run must be given the same training options.
    result, _ = finetune(repo, work, work / "resumed", *common[:-1], "--lr", "1e-4", "--resume",
                         "--quiet", expect=2)
    if "--lr" not in result.stderr.strip().splitlines()[-1]:
        fail(f"--resume with another --lr: {result.stderr[-500:]}")


def export(work: Path) -> None:
    repo = requirements()
    needs(work, "overfit_last.txt")
    checkpoint = work / "overfit" / "checkpoints" / (work / "overfit_last.txt").read_text().strip()
    if not tool("monster-infer").is_file():
        skip(f"no monster-infer in {tool('')}")
    version = subprocess.run([str(tool("monster-infer")), "--version"], capture_output=True,
                             text=True).stdout
    if "LibTorch none" in version:
        skip("monster-infer of a build without LibTorch: it cannot run the export")
    model = work / "finetuned.pt"
    started = time.time()
    run([sys.executable, ROOT / "scripts" / "export_monster.py", "--monster-repo", repo,
         "--checkpoint", checkpoint, "--encoder", "vits", "--iters", "8", "--shapes", "128x128",
         "--out", model], cwd=work)
    exported = time.time() - started
    rect = next((work / "train" / "work" / VAL_AOI).glob("*/rect/rect.json"))
    out = work / "finetuned_disp.tif"
    run([tool("monster-infer"), rect, "--model", model, "-o", out, "--device", "cpu",
         "--centre-crop", "128", "--threads", "2", "--quiet"])
    sidecar = json.loads(out.with_suffix(".json").read_text())
    from parity_support import read_float_raster
    import numpy as np
    disparity = read_float_raster(out)[..., 0]
    finite = float(np.isfinite(disparity).mean())
    print(f"export: {exported:.0f} s; monster-infer {time.time() - started - exported:.0f} s on "
          f"{rect.parent.parent.name}, {finite:.1%} of the canvas finite")
    if sidecar["model"]["sha256"] is None or finite == 0:
        fail(f"monster-infer output: {finite:.1%} finite, sidecar model {sidecar.get('model')}")


def errors(work: Path) -> None:
    repo = requirements()
    needs(work, "train/manifest.csv", "vits_random.pth")
    import torch
    (work / "no_lists").mkdir(exist_ok=True)
    cases = [
        ("a dataset without its pair lists", ["--dataset", work / "no_lists"], 3,
         "neither sinchronic_pairs.csv nor diachronic_pairs.csv"),
        ("a checkpoint of another encoder", ["--encoder", "vitl"], 3,
         "holds a vits MonSter, not --encoder vitl; pass --encoder vits"),
        ("a crop larger than the images", ["--crop", "2048", "2048"], 3,
         "is larger than the training pair"),
        ("a crop that is not a multiple of 32", ["--crop", "100", "128"], 2, "multiples of 32"),
    ]
    if not torch.cuda.is_available():
        cases.append(("--device cuda without CUDA", ["--device", "cuda"], 4, "no CUDA device"))
    for what, extra, status, expected in cases:
        out = work / "refused"
        command = [sys.executable, SCRIPT, "--monster-repo", repo, "--checkpoint",
                   work / "vits_random.pth", "--encoder", "vits", "--dataset", work / "train",
                   "--out", out, "--crop", "128", "128", "--steps", "1", "--batch", "1",
                   "--workers", "0", *extra]
        started = time.time()
        result = subprocess.run([str(c) for c in command], cwd=work, capture_output=True,
                                text=True)
        lines = result.stderr.strip().splitlines()
        errors_printed = [line for line in lines if line.startswith("error:")]
        print(f"errors: {what}: exit {result.returncode} in {time.time() - started:.1f} s: "
              f"{errors_printed[-1] if errors_printed else result.stderr[-300:]}")
        if (result.returncode != status or len(errors_printed) != 1
                or lines[-1] != errors_printed[0] or expected not in errors_printed[0]):
            fail(f"{what}: expected exit {status} and one 'error: ...{expected}...' line, got "
                 f"exit {result.returncode}:\n{result.stderr[-2000:]}")
        if out.exists():
            fail(f"{what}: the refused run left {out}")


if __name__ == "__main__":
    cases = {"dataset": dataset, "overfit": overfit, "resume": resume, "export": export,
             "errors": errors}
    given = sys.argv[1:]
    full = given[2:] == ["--full"] and given[0] == "overfit"
    if len(given) != 2 + full or given[0] not in cases:
        sys.exit(__doc__)
    work = Path(given[1]).resolve()
    if given[0] == "overfit":
        overfit(work, full)
    else:
        cases[given[0]](work)
