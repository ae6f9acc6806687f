#!/usr/bin/env python3
"""DISK + LightGlue from the real upstream code against the C++ runner (ctest
match_net.lightglue_parity).

Random weights in the released layouts (DISK's depth-save.pth: the kornia state under
"extractor"; disk_lightglue.pth: LightGlue's old `self_attn.<i>` / `cross_attn.<i>` names) are
exported by scripts/export_lightglue.py --combined from another working folder. Then, on a real
Pléiades pair (640x480 crops, resized to a long side of 512 as the export's metadata says):
  * lightglue-match --method disk-lightglue --features (C++) and LightGlue's own
    Extractor.extract + DISK + LightGlue in Python give the same keypoints (<= 1e-3 px), the same
    descriptors (<= 1e-4) and the same matches;
  * rpc-rectify --matcher disk-lightglue runs on the pair with that export.

LightGlue and kornia (v0.7.0) are read from DIASTEREO_LIGHTGLUE_REPO / DIASTEREO_KORNIA_REPO
(default LightGlue and kornia in CMake's DIASTEREO_THIRD_PARTY, ../shared/third_party); absent
sources skip (exit 77) with a message.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "support"))
from parity_support import fail, read_float_raster, run, test_data, third_party  # noqa: E402
CROP = ["300", "300", "640", "480"]  # x y w h, in both images (they overlap there)
# Random weights score every match low: threshold 0 keeps every mutual nearest neighbour of the
# assignment, so that there are matches to compare.
LONG_SIDE, MAX_KEYPOINTS, THRESHOLD = 512, 1024, 0.0


def tool(name: str) -> Path:
    return Path(os.environ["DIASTEREO_BIN_DIR"]) / name


def stretched_u8(band):
    """diastereo's io::stretch_to_u8 (0.5 and 99.5 %: the k-th finite values, k = ⌊p·(n−1)⌋),
    in float32 as there, rounded half away from zero: what the C++ side hands the network."""
    import numpy as np
    finite = np.sort(band[np.isfinite(band)])
    lo = finite[int(0.005 * (finite.size - 1))]
    hi = finite[int(0.995 * (finite.size - 1))]
    scale = np.float32(hi - lo if hi > lo else 1.0)
    x = (band.astype(np.float32) - np.float32(lo)) / scale * np.float32(255.0)
    rounded = np.where(x >= 0, np.floor(x + 0.5), -np.floor(-x + 0.5))
    return np.clip(np.nan_to_num(rounded, nan=0.0), 0, 255).astype(np.uint8)


# ----------------------------------------------------------------------------------------------


def random_weights(exporter, lightglue, work: Path):
    import kornia.feature
    import torch
    torch.manual_seed(0)
    torch.save({"extractor": kornia.feature.DISK().state_dict()}, work / "depth-save.pth")
    matcher = lightglue.LightGlue(features=None, input_dim=128)
    released = {}
    for key, value in matcher.state_dict().items():
        if key == "confidence_thresholds":  # a buffer built in __init__, not in the release
            continue
        for i in range(matcher.conf.n_layers):
            key = key.replace(f"transformers.{i}.self_attn", f"self_attn.{i}")
            key = key.replace(f"transformers.{i}.cross_attn", f"cross_attn.{i}")
        released[key] = value
    torch.save(released, work / "disk_lightglue.pth")


def export(work: Path, repo: Path, kornia: Path) -> Path:
    elsewhere = Path(tempfile.mkdtemp(prefix="export_cwd_"))
    run([sys.executable, ROOT / "scripts" / "export_lightglue.py", "--lightglue-repo", repo,
         "--kornia-repo", kornia, "--disk-weights", work / "depth-save.pth",
         "--lightglue-weights", work / "disk_lightglue.pth", "--long-side", str(LONG_SIDE),
         "--combined", "--out-dir", work / "models"], cwd=elsewhere)
    return work / "models" / "disk_lightglue.pt"


def crops(work: Path):
    data = test_data() / "pleiades_pair"
    out = []
    for name in ("img_01", "img_02"):
        path = work / f"{name}_crop.tif"
        run(["gdal_translate", "-q", "-srcwin", *CROP, data / f"{name}.tif", path])
        out.append(path)
    return out


def python_features(exporter, lightglue, work: Path, image_path: Path):
    """LightGlue's Extractor.extract with its DISK, on the image the C++ side sees, then the
    runner's cap: the strongest MAX_KEYPOINTS in the model's order (stable among ties)."""
    import numpy as np
    import torch
    disk = exporter.make_disk(lightglue, work / "depth-save.pth", torch.device("cpu"))
    u8 = stretched_u8(read_float_raster(image_path)[..., 0])
    image = torch.from_numpy(u8.astype(np.float32) / 255.0)[None].repeat(3, 1, 1)
    with torch.no_grad():
        feats = disk.extract(image, resize=LONG_SIDE)
    scores = feats["keypoint_scores"][0]
    keep = np.sort(np.argsort(-scores.numpy(), kind="stable")[:MAX_KEYPOINTS])
    keep = torch.from_numpy(keep)
    return {"keypoints": feats["keypoints"][:, keep], "descriptors": feats["descriptors"][:, keep],
            "keypoint_scores": scores[keep][None], "image_size": feats["image_size"]}


def python_matches(exporter, lightglue, work: Path, f0, f1):
    import torch
    matcher = exporter.make_lightglue(lightglue, work / "disk_lightglue.pth", torch.device("cpu"))
    with torch.no_grad():
        out = matcher({"image0": f0, "image1": f1})
    pairs, scores = out["matches"][0], out["scores"][0]
    return [(int(i), int(j)) for (i, j), s in zip(pairs.tolist(), scores.tolist())
            if s > THRESHOLD]


def compare_side(name: str, ours: dict, theirs: dict) -> None:
    import numpy as np
    a = np.asarray(ours["keypoints"], dtype=np.float64)
    b = theirs["keypoints"][0].double().numpy()
    if a.shape != b.shape:
        fail(f"{name}: {a.shape[0]} keypoints in C++, {b.shape[0]} in Python")
    dk = float(np.abs(a - b).max())
    dd = float(np.abs(np.asarray(ours["descriptors"], dtype=np.float32)
                      - theirs["descriptors"][0].numpy()).max())
    print(f"{name}: {a.shape[0]} keypoints, max |Δxy| {dk:.2e} px, max |Δdescriptor| {dd:.2e}")
    if dk > 1e-3 or dd > 1e-4:
        fail(f"{name}: keypoints differ by {dk} px or descriptors by {dd} (bars 1e-3, 1e-4)")


def index_of(keypoints):
    return {(round(x, 2), round(y, 2)): i for i, (x, y) in enumerate(keypoints)}


def main(work: Path) -> None:
    repo = third_party("DIASTEREO_LIGHTGLUE_REPO", "LightGlue", "lightglue/lightglue.py")
    kornia = third_party("DIASTEREO_KORNIA_REPO", "kornia", "kornia/feature/disk")
    work.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(ROOT / "scripts"))
    import export_lightglue as exporter
    lightglue = exporter.import_lightglue(repo, kornia)
    import torch
    torch.set_num_threads(2)
    random_weights(exporter, lightglue, work)
    model = export(work, repo, kornia)
    left, right = crops(work)

    matches_file, features_file = work / "matches.json", work / "features.json"
    run([tool("lightglue-match"), left, right, "-o", matches_file, "--method", "disk-lightglue",
         "--model", model, "--device", "cpu", "--max-keypoints", str(MAX_KEYPOINTS),
         "--ransac", "0", "--match-threshold", str(THRESHOLD), "--features", features_file, "--quiet", "--threads", "2"])
    ours = json.loads(features_file.read_text())
    f0 = python_features(exporter, lightglue, work, left)
    f1 = python_features(exporter, lightglue, work, right)
    compare_side("left", ours["left"], f0)
    compare_side("right", ours["right"], f1)

    expected = set(python_matches(exporter, lightglue, work, f0, f1))
    i0, i1 = index_of(ours["left"]["keypoints"]), index_of(ours["right"]["keypoints"])
    got = set()
    for xl, yl, xr, yr, _score in json.loads(matches_file.read_text())["matches"]:
        got.add((i0[(round(xl, 2), round(yl, 2))], i1[(round(xr, 2), round(yr, 2))]))
    print(f"matches: {len(got)} in C++, {len(expected)} in Python, {len(got & expected)} shared")
    if not expected or got != expected:
        fail("the matches differ (or there are none to compare)")

    rect = work / "rect"
    data = test_data() / "pleiades_pair"
    run([tool("rpc-rectify"), data / "img_01.tif", data / "img_02.tif", "-o", rect, "--roi",
         "300", "300", "400", "400", "--matcher", "disk-lightglue", "--model", model, "-q"])
    print(f"rpc-rectify --matcher disk-lightglue: {json.loads((rect / 'rect.json').read_text())['range']}")


if __name__ == "__main__":
    if len(sys.argv) != 2 or "DIASTEREO_BIN_DIR" not in os.environ:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
