#!/usr/bin/env python3
"""Seconds per tile of the real MonSter architecture through monster-infer, on this machine.

For each encoder: random weights in the released layout, scripts/export_monster.py at the given
shape (fp32, CPU, --iters as the paper), then monster-infer on a real rectified Pléiades tile
that fits the shape, --repeats times. Prints one row per encoder with the median forward seconds
per tile (the sidecar's tiles[].seconds), the model load, and the export's trace-vs-eager figure.

  /usr/bin/python3 bench/monster_cpu_bench.py --bin build/bin --encoders vits vitl \\
      --shape 512x512 --repeats 3

Weights are random, so the disparities mean nothing; the time does not depend on them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "stereo_net"))
import monster_parity  # noqa: E402  (random checkpoints and paths, shared with the tests)


def run(command, **kwargs):
    result = subprocess.run([str(c) for c in command], capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        sys.exit(f"{' '.join(map(str, command))} exited {result.returncode}:\n"
                 f"{result.stderr[-2000:]}")
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bin", type=Path, default=ROOT / "build" / "bin")
    p.add_argument("--work", type=Path, default=Path("/tmp/monster_cpu_bench"))
    p.add_argument("--encoders", nargs="+", default=["vits", "vitl"])
    p.add_argument("--shape", default="512x512")
    p.add_argument("--iters", type=int, default=32)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 2)
    args = p.parse_args()
    os.environ["DIASTEREO_BIN_DIR"] = str(args.bin.resolve())
    h, w = (int(v) for v in args.shape.split("x"))
    work = args.work
    work.mkdir(parents=True, exist_ok=True)
    data = monster_parity.test_data() / "pleiades_pair"
    # A left ROI of about 80 % of the shape rectifies to a canvas that fits it.
    roi = [str(v) for v in (300, 300, int(0.8 * w), int(0.8 * h))]
    rect = work / "rect"
    run([args.bin / "rpc-rectify", data / "img_01.tif", data / "img_02.tif", "-o", rect,
         "--roi", *roi, "-q"])
    size = json.loads((rect / "rect.json").read_text())["size"]
    repo = monster_parity.third_party("DIASTEREO_MONSTER_REPO", "MonSter")
    exporter, module = monster_parity.export_module(repo)
    rows = []
    for encoder in args.encoders:
        checkpoint = work / f"monster_{encoder}_random.pth"
        if not checkpoint.exists():
            monster_parity.random_checkpoint(exporter, module, checkpoint, encoder)
        model = work / f"monster_{encoder}_{args.shape}.pt"
        start = time.monotonic()
        if not model.exists():
            run([sys.executable, ROOT / "scripts" / "export_monster.py", "--monster-repo", repo,
                 "--checkpoint", checkpoint, "--encoder", encoder, "--iters", str(args.iters),
                 "--shapes", args.shape, "--out", model])
        export_s = time.monotonic() - start
        extra = {"diastereo.json": ""}
        import torch
        torch.jit.load(str(model), _extra_files=extra)
        parity = max(json.loads(extra["diastereo.json"])["trace_vs_eager_px"].values())
        forward, load = [], []
        for i in range(args.repeats):
            out = work / f"disp_{encoder}_{i}.tif"
            run([args.bin / "monster-infer", rect / "rect.json", "--model", model, "-o", out,
                 "--device", "cpu", "--quiet", "--threads", str(args.threads)])
            doc = json.loads(out.with_suffix(".json").read_text())
            forward += [t["seconds"] for t in doc["tiles"]]
            load.append(doc["timings_s"]["load"])
        rows.append((encoder, statistics.median(forward), min(forward), max(forward),
                     statistics.median(load), export_s, parity, len(forward)))
    print(f"\nMonSter on CPU ({args.threads} threads), shape {args.shape}, iters {args.iters}, "
          f"rectified tile {size[0]}x{size[1]}, torch {torch.__version__}")
    print("| encoder | s/tile (median) | min | max | load s | export s | trace vs eager px | runs |")
    print("|---|---|---|---|---|---|---|---|")
    for e, med, lo, hi, ld, ex, par, n in rows:
        print(f"| {e} | {med:.1f} | {lo:.1f} | {hi:.1f} | {ld:.1f} | {ex:.0f} | {par:.1e} | {n} |")
    if len(rows) == 2:
        print(f"ratio {rows[1][0]}/{rows[0][0]}: {rows[1][1] / rows[0][1]:.2f}")


if __name__ == "__main__":
    main()
