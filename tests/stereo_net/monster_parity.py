#!/usr/bin/env python3
"""The learned stereo path checked against the real MonSter code (ctest stereo_net.monster_*).

  export  WORK   random MonSter-vits weights in the released layout (`module.` prefixes), a real
                 rectified Pléiades tile (rpc-rectify), and scripts/export_monster.py run on
                 upstream MonSter from another working folder at two shapes; checks the trace
                 against eager PyTorch (<= 1e-3 px) and the script's errors on bad input.
  infer   WORK   monster-infer (C++) on that tile against the paper's whole inference in Python
                 on the same tile, with the paper's vendored MonSter: image reading and
                 normalisation, MonSter's own InputPadder, the forward and the unpadding
                 (<= 1e-3 px on every pixel monster-infer keeps).

MonSter's sources are read from DIASTEREO_MONSTER_REPO / DIASTEREO_MONSTER_PAPER_REPO (default
MonSter and MonSter-paper in CMake's DIASTEREO_THIRD_PARTY, ../shared/third_party); absent sources skip (exit 77) with a message.
None of MonSter's code is copied here: it is imported from those folders.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "support"))
from parity_support import fail, read_float_raster, run, test_data  # noqa: E402
from parity_support import third_party as source_folder  # noqa: E402
ENCODER, ITERS, MAX_DISP = "vits", 8, 192
# Rectified to about 330 x 140 px, padded by InputPadder to 352 x 160. Wider than high so that a
# good share of the pixels keeps its match inside the image at the ~190 px a random MonSter
# answers (monster-infer masks the others).
ROI = ["400", "300", "110", "320"]  # the rectification turns it by about 90°
TOLERANCE_PX = 1e-3


def third_party(variable: str, folder: str) -> Path:
    return source_folder(variable, folder, "core/monster.py")


def import_torch():
    try:
        import torch
    except ImportError:
        fail(f"{sys.executable} cannot import torch: run scripts/setup.sh (python3-torch, "
             "python3-torchvision, python3-matplotlib)")
    torch.set_num_threads(max(1, min(2, os.cpu_count() or 1)))
    return torch


def export_module(repo: Path):
    """scripts/export_monster.py as a module: the test builds models exactly as it does."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import export_monster
    return export_monster, export_monster.import_monster(repo)


# ----------------------------------------------------------------------------------------------
# export


def random_checkpoint(export_monster, monster_module, path: Path, encoder: str = ENCODER) -> None:
    """Random weights in the released layout: upstream saves a DataParallel state dict, so every
    key starts with `module.`. BatchNorm statistics are randomised too, so that no layer is an
    identity the test could not see through."""
    torch = import_torch()
    torch.manual_seed(0)
    model = export_monster.construct(monster_module, encoder, MAX_DISP, None)
    state = model.state_dict()
    for name, value in state.items():
        if name.endswith("running_mean"):
            value.normal_(0, 0.1)
        elif name.endswith("running_var"):
            value.uniform_(0.5, 1.5)
    torch.save({f"module.{k}": v for k, v in state.items()}, path)


def rectified_tile(work: Path) -> Path:
    data = test_data() / "pleiades_pair"
    out = work / "rect"
    run([Path(os.environ["DIASTEREO_BIN_DIR"]) / "rpc-rectify", data / "img_01.tif",
         data / "img_02.tif", "-o", out, "--roi", *ROI, "-q"])
    return out / "rect.json"


def padded_shape(width: int, height: int) -> tuple[int, int]:
    up = lambda v: (v + 31) // 32 * 32  # noqa: E731
    return up(height), up(width)


def check_errors(work: Path, repo: Path, checkpoint: Path) -> None:
    script = ROOT / "scripts" / "export_monster.py"
    base = [sys.executable, script, "--monster-repo", repo, "--iters", str(ITERS),
            "--out", work / "never.pt"]
    cases = [
        (["--checkpoint", checkpoint, "--encoder", "vitl", "--shapes", "64x64"],
         "holds a vits MonSter, not --encoder vitl"),
        (["--checkpoint", checkpoint, "--encoder", ENCODER, "--shapes", "100x64"],
         "multiples of 32"),
        (["--checkpoint", work / "partial.pth", "--encoder", ENCODER, "--shapes", "64x64"],
         "missing keys [REMP."),
        (["--checkpoint", work / "rect" / "rect.json", "--encoder", ENCODER, "--shapes", "64x64"],
         "not a PyTorch checkpoint"),
    ]
    torch = import_torch()
    state = torch.load(checkpoint)
    torch.save({k: v for k, v in state.items() if not k.startswith("module.REMP.")},
               work / "partial.pth")
    for extra, expected in cases:
        result = run(base + extra, cwd=work, expect=3)
        lines = result.stderr.strip().splitlines()
        if not lines or not lines[-1].startswith("error: ") or expected not in lines[-1]:
            fail(f"export_monster.py {extra}: expected one 'error: ...{expected}...' line, got:\n"
                 f"{result.stderr[-2000:]}")
    if (work / "never.pt").exists() or (work / "never.pt.partial").exists():
        fail("a refused export left a file behind")


def export(work: Path) -> None:
    repo = third_party("DIASTEREO_MONSTER_REPO", "MonSter")
    work.mkdir(parents=True, exist_ok=True)
    rect_json = rectified_tile(work)
    width, height = json.loads(rect_json.read_text())["size"]
    shape = padded_shape(width, height)
    other = (128, 128)  # a second, smaller shape: a two-method archive
    export_monster, monster_module = export_module(repo)
    checkpoint = work / "monster_vits_random.pth"
    random_checkpoint(export_monster, monster_module, checkpoint)
    model = work / "monster.pt"
    elsewhere = Path(tempfile.mkdtemp(prefix="export_cwd_"))  # no ./pretrained here
    run([sys.executable, ROOT / "scripts" / "export_monster.py", "--monster-repo", repo,
         "--checkpoint", checkpoint, "--encoder", ENCODER, "--iters", str(ITERS),
         "--shapes", f"{other[0]}x{other[1]}", f"{shape[0]}x{shape[1]}", "--out", model],
        cwd=elsewhere)
    torch = import_torch()
    extra = {"diastereo.json": ""}
    archive = torch.jit.load(str(model), _extra_files=extra)
    meta = json.loads(extra["diastereo.json"])
    methods = [s["method"] for s in meta["input_shapes"]]
    for method in methods:
        if not hasattr(archive, method):
            fail(f"{model} lacks the method {method} its metadata names")
    parity = meta["trace_vs_eager_px"]
    print(f"trace vs eager, max |Δ| px: {parity}")
    if sorted(parity) != sorted(methods) or max(parity.values()) > TOLERANCE_PX:
        fail(f"trace vs eager {parity} (bar {TOLERANCE_PX} px)")
    if meta["monster_constructor"] != "upstream" or meta["encoder"] != ENCODER:
        fail(f"metadata {meta}")
    check_errors(work, repo, checkpoint)
    print(f"exported {model}: {methods}")


# ----------------------------------------------------------------------------------------------
# infer


def paper_image(path: Path):
    """The paper's _read_image_any and normalisation: float32, NaN -> 0, one band copied to 3,
    /255 when the maximum is exactly 255 else min-max over all channels, then x 255."""
    import numpy as np
    image = read_float_raster(path)
    image = np.nan_to_num(image, nan=0.0)
    if image.shape[2] == 1:
        image = np.repeat(image, 3, axis=2)
    image = image[..., :3].astype(np.float64)
    peak = image.max()
    image = image / 255.0 if peak == 255 else (image - image.min()) / (peak - image.min() + 1e-12)
    return (image * 255.0).astype(np.float32)


def reference_disparity(rect_json: Path, checkpoint: Path, encoder: str = ENCODER,
                        iters: int = ITERS, device: str = "cpu"):
    """The paper's inference of the rectified pair of `rect_json`, with the vendored MonSter."""
    paper = third_party("DIASTEREO_MONSTER_PAPER_REPO", "MonSter-paper")
    torch = import_torch()
    export_monster, monster_module = export_module(paper)
    from core.utils.utils import InputPadder  # MonSter's own, from the vendored copy

    model = export_monster.build(monster_module, encoder, MAX_DISP, checkpoint, None,
                                 torch.device(device))
    rect = json.loads(rect_json.read_text())
    tensors = []
    for key in ("left", "right"):
        image = paper_image(rect_json.parent / rect["outputs"][key])
        tensors.append(torch.from_numpy(image).permute(2, 0, 1)[None].contiguous().to(device))
    padder = InputPadder(tensors[0].shape, divis_by=32)
    left, right = padder.pad(*tensors)
    with torch.no_grad():
        disparity = model(left, right, iters=iters, test_mode=True)
    return padder.unpad(disparity)[0, 0].cpu().numpy()


def compare_with_reference(ours, expected) -> tuple[float, int]:
    """Max |Δ| over the pixels monster-infer keeps, after checking that it keeps exactly those
    whose match x − d lies in the image (the same rule applied to the reference, away from the
    rounding boundary)."""
    import numpy as np
    kept = np.isfinite(ours)
    if ours.shape != expected.shape or kept.mean() < 0.3:
        fail(f"shape {ours.shape} vs {expected.shape}, {kept.mean():.1%} kept")
    columns = np.arange(ours.shape[1])[None, :] - expected
    inside = (columns >= -0.5) & (np.rint(columns) < ours.shape[1])
    clear = np.abs(columns + 0.5) > 1e-2
    if np.any((inside != kept) & clear):
        fail(f"{int(np.sum((inside != kept) & clear))} pixels masked unlike the reference's "
             "matches")
    if float(expected.max() - expected.min()) < 0.01:
        fail("the reference disparity is constant: the comparison would see nothing")
    return float(np.abs(ours[kept] - expected[kept]).max()), int(kept.sum())


def infer(work: Path) -> None:
    rect_json, model = work / "rect" / "rect.json", work / "monster.pt"
    if not model.is_file():
        fail(f"{model} missing: the stereo_net.monster_export test makes it")
    out = work / "disp.tif"
    run([Path(os.environ["DIASTEREO_BIN_DIR"]) / "monster-infer", rect_json, "--model", model,
         "-o", out, "--device", "cpu", "--quiet", "--threads", "2"])
    sidecar = json.loads(out.with_suffix(".json").read_text())
    ours = read_float_raster(out)[..., 0]
    expected = reference_disparity(rect_json, work / "monster_vits_random.pth")
    worst, kept = compare_with_reference(ours, expected)
    print(f"monster-infer vs the paper's inference in Python: max |Δ| = {worst:.2e} px over "
          f"{kept} pixels (reference spans {float(expected.max() - expected.min()):.2f} px; "
          f"tile input {sidecar['tiles'][0]['input']})")
    if worst > TOLERANCE_PX:
        fail(f"max |Δ| {worst} px > {TOLERANCE_PX}")


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("export", "infer"):
        sys.exit(__doc__)
    if "DIASTEREO_BIN_DIR" not in os.environ:
        sys.exit("DIASTEREO_BIN_DIR must name the folder of the built executables")
    {"export": export, "infer": infer}[sys.argv[1]](Path(sys.argv[2]))
