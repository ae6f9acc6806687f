#!/usr/bin/env python3
"""Export DISK + LightGlue (github.com/cvg/LightGlue) as TorchScript for diastereo.

Writes two archives, each carrying its metadata as the extra file ``diastereo.json``
(docs/learned-matching.md gives the contract and every field):

  disk.pt       forward(image)  image: 1x3xHxW float32 in [0, 1], H and W multiples of 16
                -> keypoints Nx2 float32 (x, y) in input pixels, integer = pixel centre,
                   scores N float32 (DISK's detection log-probability),
                   descriptors Nx128 float32 (unit length)
  lightglue.pt  forward(kpts0 1xMx2, desc0 1xMx128, kpts1 1xNx2, desc1 1xNx128,
                        size0 1x2, size1 1x2)   keypoints in full-image pixels, size = [w, h]
                -> matches Sx2 int64 (mutual nearest neighbours of the assignment matrix),
                   scores S float32 (every mutual match: the threshold is applied by the runner)

The networks are the official ones: lightglue.DISK (kornia's DISK underneath) and
lightglue.LightGlue, wrapped only to turn their dict interface into tensors. Weights are inputs
given by path; nothing is downloaded. Get them once, yourself:

  DISK "depth":  https://raw.githubusercontent.com/cvlab-epfl/disk/master/depth-save.pth
  LightGlue:     https://github.com/cvg/LightGlue/releases/download/v0.1_arxiv/disk_lightglue.pth

With --combined it also writes disk_lightglue.pt: one archive with the methods extract (the
DISK contract) and match (the LightGlue one), for tools that take a single --model file.

Example (PyTorch and kornia installed, a clone of cvg/LightGlue in ~/src/LightGlue):

  python scripts/export_lightglue.py --lightglue-repo ~/src/LightGlue \\
      --disk-weights depth-save.pth --lightglue-weights disk_lightglue.pth --out-dir models

A trace fixes the device of the tensors it creates: export with --device cuda for a model that
runs on CUDA (the metadata records it, and diastereo refuses the other device). To load the
archives with Debian's LibTorch 1.13, export with PyTorch 1.13.1 (this script makes LightGlue
import there); a newer PyTorch may record operators that LibTorch 1.13 does not know.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import torch

from export_support import stand_in_for_missing_modules

# Any image size that is a multiple of the DISK U-Net's stride; the check size differs from the
# trace size so that a size frozen into the trace is caught before the file is written.
TRACE_SIZE = (480, 640)  # (h, w)
CHECK_SIZE = (384, 528)
STRIDE = 16
DESCRIPTOR_DIM = 128


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--disk-weights", type=Path, required=True,
                   help="kornia/DISK checkpoint (depth-save.pth), state under 'extractor'")
    p.add_argument("--lightglue-weights", type=Path, required=True,
                   help="LightGlue checkpoint for DISK features (disk_lightglue.pth)")
    p.add_argument("--lightglue-repo", type=Path,
                   help="clone of cvg/LightGlue (default: the installed 'lightglue' package)")
    p.add_argument("--kornia-repo", type=Path,
                   help="clone of kornia (v0.7.0 for PyTorch 1.13; default: the installed one)")
    p.add_argument("--out-dir", type=Path, default=Path("."))
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu",
                   help="device to trace on, and the only one the exports run on")
    p.add_argument("--long-side", type=int, default=1024,
                   help="metadata: resize images so the long side has this length (0: none)")
    p.add_argument("--max-keypoints", type=int, default=0,
                   help="metadata: default cap on keypoints per image (0: all, as LightGlue)")
    p.add_argument("--combined", action="store_true",
                   help="also write disk_lightglue.pt holding both models")
    return p.parse_args()


# ----------------------------------------------------------------------------------------------
# Importing LightGlue without letting it download anything.


def import_lightglue(repo: Path | None, kornia_repo: Path | None = None):
    for path in (kornia_repo, repo):
        if path is not None:
            sys.path.insert(0, str(path.expanduser().resolve()))
    stand_in_for_missing_modules()
    # LightGlue decorates a function with torch.amp.custom_fwd(device_type=...), which exists from
    # PyTorch 2.4 on; on older versions give it the torch.cuda.amp one it would otherwise use.
    if hasattr(torch, "amp") and not hasattr(torch.amp, "custom_fwd"):
        def custom_fwd(cast_inputs=None, device_type=None):  # noqa: ARG001 (device_type unused)
            return torch.cuda.amp.custom_fwd(cast_inputs=cast_inputs)
        torch.amp.custom_fwd = custom_fwd
    import kornia  # noqa: F401 (lightglue.disk imports it too)
    import lightglue
    import lightglue.lightglue
    return lightglue


def load_state(path: Path) -> dict:
    if not path.is_file():
        sys.exit(f"error: weights not found: {path}")
    return torch.load(str(path), map_location="cpu", weights_only=True)


def make_disk(lightglue, weights: Path, device: torch.device):
    """lightglue.DISK with LightGlue's defaults (all keypoints, NMS 5, threshold 0), its kornia
    network loaded from `weights` instead of a URL."""
    import kornia.feature

    state = load_state(weights)
    state = state.get("extractor", state)

    def from_local_file(checkpoint="depth", device=torch.device("cpu")):  # noqa: ARG001
        model = kornia.feature.DISK()
        model.load_state_dict(state)
        return model.eval()

    original = kornia.feature.DISK.from_pretrained
    kornia.feature.DISK.from_pretrained = staticmethod(from_local_file)
    try:
        disk = lightglue.DISK(max_num_keypoints=None, nms_window_size=5, detection_threshold=0.0,
                              pad_if_not_divisible=True)
    finally:
        kornia.feature.DISK.from_pretrained = original
    return disk.eval().to(device)


def make_lightglue(lightglue, weights: Path, device: torch.device):
    """lightglue.LightGlue for DISK features (features=None so that it downloads nothing), with
    LightGlue's defaults except three things a trace needs:
    - depth_confidence = width_confidence = -1: early stopping and point pruning are data-driven
      Python branches a trace would freeze, so all 9 layers run on all points;
    - filter_threshold = 0: every mutual match is returned, the runner applies the threshold;
    - flash off and the einsum attention: scaled_dot_product_attention does not exist in older
      LibTorch, and the result is the same."""
    matcher = lightglue.LightGlue(features=None, input_dim=DESCRIPTOR_DIM, descriptor_dim=256,
                                  n_layers=9, num_heads=4, flash=False, mp=False,
                                  depth_confidence=-1, width_confidence=-1, filter_threshold=0.0)
    state = load_state(weights)
    for i in range(matcher.conf.n_layers):  # the renaming LightGlue.__init__ does
        for old, new in ((f"self_attn.{i}", f"transformers.{i}.self_attn"),
                         (f"cross_attn.{i}", f"transformers.{i}.cross_attn")):
            state = {k.replace(old, new): v for k, v in state.items()}
    missing, _ = matcher.load_state_dict(state, strict=False)
    parameters = {name for name, _ in matcher.named_parameters()}
    if missing_parameters := [k for k in missing if k in parameters]:
        sys.exit(f"error: {weights} lacks LightGlue parameters: {missing_parameters[:5]} ...")
    for module in matcher.modules():
        if isinstance(module, lightglue.lightglue.Attention):
            module.enable_flash = False
            module.has_sdp = False
    return matcher.eval().to(device)


# ----------------------------------------------------------------------------------------------
# The wrappers: tensors in, tensors out, in the order of the contract.


class DiskExport(torch.nn.Module):
    def __init__(self, disk):
        super().__init__()
        self.disk = disk

    def forward(self, image: torch.Tensor):
        features = self.disk({"image": image})
        return (features["keypoints"][0], features["keypoint_scores"][0],
                features["descriptors"][0])


class LightGlueExport(torch.nn.Module):
    def __init__(self, matcher):
        super().__init__()
        self.matcher = matcher

    def forward(self, kpts0, desc0, kpts1, desc1, size0, size1):
        out = self.matcher({
            "image0": {"keypoints": kpts0, "descriptors": desc0, "image_size": size0},
            "image1": {"keypoints": kpts1, "descriptors": desc1, "image_size": size1},
        })
        return out["matches"][0], out["scores"][0]


class CombinedExport(torch.nn.Module):
    """Both traced models in one archive, as the methods the C++ runner calls for output
    "keypoints+matches"."""

    def __init__(self, disk, matcher):
        super().__init__()
        self.disk = disk
        self.matcher = matcher

    def forward(self, image: torch.Tensor):
        return self.disk(image)

    @torch.jit.export
    def extract(self, image: torch.Tensor):
        return self.disk(image)

    @torch.jit.export
    def match(self, kpts0: torch.Tensor, desc0: torch.Tensor, kpts1: torch.Tensor,
              desc1: torch.Tensor, size0: torch.Tensor, size1: torch.Tensor):
        return self.matcher(kpts0, desc0, kpts1, desc1, size0, size1)


# ----------------------------------------------------------------------------------------------
# Example inputs, tracing and checking.


def texture_pair(size, device, seed):
    """A smooth random texture and the same texture shifted by (7, 5) px: enough structure for
    DISK to find keypoints and for LightGlue to match them."""
    generator = torch.Generator().manual_seed(seed)
    h, w = size
    coarse = torch.rand(1, 3, h // 8 + 2, w // 8 + 2, generator=generator)
    big = torch.nn.functional.interpolate(coarse, scale_factor=8, mode="bilinear",
                                          align_corners=False)
    return big[..., 8:8 + h, 8:8 + w].to(device), big[..., 3:3 + h, 1:1 + w].to(device)


def matcher_inputs(disk, pair):
    """Keypoints in the pixels of the images themselves, as the C++ runner passes them for an
    image that needed no resize."""
    inputs = []
    for image in pair:
        keypoints, _, descriptors = disk(image)
        inputs += [keypoints[None], descriptors[None]]
    h, w = pair[0].shape[-2:]
    size = torch.tensor([[float(w), float(h)]], device=pair[0].device)
    return inputs[0], inputs[1], inputs[2], inputs[3], size, size


def same_outputs(a, b) -> bool:
    return all(x.shape == y.shape and torch.allclose(x.float(), y.float(), atol=1e-4)
               for x, y in zip(a, b))


def trace_and_check(name, module, example, check):
    traced = torch.jit.trace(module, example, check_trace=False)
    expected, got = module(*check), traced(*check)
    if not same_outputs(expected, got):
        sys.exit(f"error: the {name} trace does not reproduce the eager model on another input "
                 "size; the installed versions may freeze a shape into the trace")
    return traced


def export(args) -> None:
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        sys.exit("error: --device cuda, but PyTorch sees no CUDA device")
    lightglue = import_lightglue(args.lightglue_repo, args.kornia_repo)
    disk = DiskExport(make_disk(lightglue, args.disk_weights, device))
    matcher = LightGlueExport(make_lightglue(lightglue, args.lightglue_weights, device))
    trace_pair, check_pair = texture_pair(TRACE_SIZE, device, 1), texture_pair(CHECK_SIZE, device, 2)
    with torch.no_grad():
        disk_ts = trace_and_check("DISK", disk, (trace_pair[0],), (check_pair[0],))
        example, check = matcher_inputs(disk, trace_pair), matcher_inputs(disk, check_pair)
        if check[0].shape[1] == 0 or len(matcher(*check)[0]) == 0:
            sys.exit("error: the check images gave no keypoints or matches; the weights look wrong")
        matcher_ts = trace_and_check("LightGlue", matcher, example, check)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    common = provenance(args, device)
    save(disk_ts, args.out_dir / "disk.pt", {**common, **disk_metadata(args)})
    save(matcher_ts, args.out_dir / "lightglue.pt", {**common, **lightglue_metadata(args)})
    if args.combined:
        combined = torch.jit.script(CombinedExport(disk_ts, matcher_ts))
        save(combined, args.out_dir / "disk_lightglue.pt", {**common, **combined_metadata(args)})


# ----------------------------------------------------------------------------------------------
# Metadata (docs/learned-matching.md lists the fields).


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def lightglue_commit(repo: Path | None) -> str:
    if repo is None:
        return "installed package"
    try:
        return subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def provenance(args, device) -> dict:
    import kornia
    return {"version": 1, "device": device.type,
            "source": f"cvg/LightGlue {lightglue_commit(args.lightglue_repo)}",
            "exported_with": f"torch {torch.__version__}, kornia {kornia.__version__}"}


def disk_metadata(args) -> dict:
    return {"architecture": "disk", "output": "keypoints", "channels": 3,
            "value_range": [0, 1], "long_side": args.long_side, "antialias": "gaussian",
            "stride": STRIDE, "padding": "zero", "max_keypoints": args.max_keypoints,
            "descriptor_dim": DESCRIPTOR_DIM, "nms_window": 5, "detection_threshold": 0.0,
            "weights": args.disk_weights.name, "weights_sha256": sha256(args.disk_weights)}


def lightglue_metadata(args) -> dict:
    return {"architecture": "lightglue", "output": "matches", "features": "disk",
            "descriptor_dim": DESCRIPTOR_DIM, "filter_threshold": 0.0, "n_layers": 9,
            "depth_confidence": -1, "width_confidence": -1,
            "weights": args.lightglue_weights.name,
            "weights_sha256": sha256(args.lightglue_weights)}


def combined_metadata(args) -> dict:
    disk, matcher = disk_metadata(args), lightglue_metadata(args)
    merged = {**matcher, **disk}  # the keypoint preprocessing, plus the matcher's threshold
    merged.update(architecture="disk+lightglue", output="keypoints+matches",
                  weights=[disk["weights"], matcher["weights"]],
                  weights_sha256=[disk["weights_sha256"], matcher["weights_sha256"]])
    return merged


def save(module, path: Path, metadata: dict) -> None:
    text = json.dumps(metadata, indent=2, sort_keys=True)
    torch.jit.save(module, str(path), _extra_files={"diastereo.json": text})
    extra = {"diastereo.json": ""}
    torch.jit.load(str(path), map_location="cpu", _extra_files=extra)  # readable as written?
    if json.loads(extra["diastereo.json"]) != metadata:
        sys.exit(f"error: {path} does not read back its metadata")
    print(f"wrote {path}")


if __name__ == "__main__":
    export(parse_args())
