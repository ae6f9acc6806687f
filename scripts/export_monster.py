#!/usr/bin/env python3
"""Export MonSter (github.com/Junda24/MonSter, or the copy vendored by the paper's code in
thirdparty/MonSter) for diastereo's monster-infer.

Writes one TorchScript archive holding one traced method per input shape (a traced MonSter is
fixed-shape and batch-1, MONSTER.md section 4), with its metadata as the extra file
``diastereo.json`` (docs/monster-infer.md lists the fields):

  forward_<H>x<W>(left, right)   left, right: 1x3xHxW float32 RGB in [0, 255]
      -> disparity 1x1xHxW float32, left-referenced and positive (right pixel = x - d)

(``forward`` alone when one shape is exported.) Before writing, every method is compared with
eager PyTorch on two different inputs (the second one catches data-dependent values frozen
into the trace); the export is refused above --tolerance px.

Patches applied in memory (the MonSter checkout is not modified), MONSTER.md section 4:
  * core/monster.py compute_scale_shift returns 0-d tensors instead of .item() floats, which a
    trace would freeze into constants;
  * xFormers is disabled (XFORMERS_AVAILABLE = False): its custom operator cannot be exported;
  * DINOv2 attention uses torch.nn.functional.scaled_dot_product_attention when this PyTorch
    has it (>= 2.0; same mathematics as the plain softmax(QK^T)V fallback), else the fallback.

Weights are inputs given by path; nothing is downloaded:
  MonSter checkpoint: the paper's fine-tuned weights (Hugging Face emasquil/diachronic-stereo) or
                      MonSter's mix_all.pth (Hugging Face cjd24/MonSter)
  Depth-Anything-V2:  depth_anything_v2_vitl.pth (only the constructor needs it; every tensor is
                      overwritten by the checkpoint, so without --depth-anything a freshly
                      initialised state dict is used)

Example (PyTorch and MonSter's Python dependencies installed, a clone in ~/src/MonSter):

  python scripts/export_monster.py --monster-repo ~/src/MonSter --checkpoint mix_all.pth \\
      --shapes 512x512 768x768 1024x1024 --iters 32 --device cuda --out models/monster.pt

Export on the device you will run on (a trace hard-codes it; the metadata records it and
monster-infer refuses the other one), in fp32. To load with Debian's LibTorch 1.13 export with
PyTorch 1.13. With --aoti (PyTorch >= 2.6) it also writes one AOTInductor package per shape,
<out>_<H>x<W>.pt2, with its metadata beside as <out>_<H>x<W>.json.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import sys
import tempfile
import textwrap
from pathlib import Path

import torch
import torch.nn.functional as F


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--monster-repo", type=Path, required=True,
                   help="checkout of MonSter (the folder holding core/ and "
                        "Depth-Anything-V2-list3/)")
    p.add_argument("--checkpoint", type=Path, required=True, help="MonSter state dict (.pth)")
    p.add_argument("--depth-anything", type=Path,
                   help="depth_anything_v2_vitl.pth (default: a fresh state dict)")
    p.add_argument("--shapes", nargs="+", default=["1024x1024"],
                   help="input shapes HxW, multiples of 32 (one traced method each)")
    p.add_argument("--iters", type=int, default=32, help="GRU iterations (paper: 32; >= 8)")
    p.add_argument("--max-disp", type=int, default=192,
                   help="cost-volume reach (the released evaluation: 192)")
    p.add_argument("--encoder", default="vitl", choices=["vits", "vitb", "vitl", "vitg"])
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu",
                   help="device to trace on, and the only one the export runs on")
    p.add_argument("--tolerance", type=float, default=1e-3,
                   help="largest |trace - eager| accepted, in px")
    p.add_argument("--aoti", action="store_true",
                   help="also write AOTInductor packages (PyTorch >= 2.6)")
    p.add_argument("--out", type=Path, required=True, help="output archive (.pt)")
    return p.parse_args()


def parse_shape(text: str) -> tuple[int, int]:
    h, w = (int(v) for v in text.lower().split("x"))
    if h <= 0 or w <= 0 or h % 32 or w % 32:
        sys.exit(f"shape {text}: H and W must be positive multiples of 32")
    if h < 64 or w < 64:
        sys.exit(f"shape {text}: at least 64x64 (the hourglass downsamples 1/4 by 8)")
    return h, w


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


# ----------------------------------------------------------------------------------------------
# The patches of MONSTER.md section 4, applied to the imported modules.


def import_monster(repo: Path):
    repo = repo.resolve()
    for path in (repo / "Depth-Anything-V2-list3", repo):
        sys.path.insert(0, str(path))
    disable_xformers()
    import core.monster as monster_module  # noqa: E402  (needs the paths above)
    disable_xformers()
    patch_scale_shift(monster_module)
    patch_attention()
    return monster_module


def disable_xformers() -> None:
    for name, module in list(sys.modules.items()):
        if module is not None and hasattr(module, "XFORMERS_AVAILABLE"):
            module.XFORMERS_AVAILABLE = False


def patch_scale_shift(monster_module) -> None:
    """Re-defines compute_scale_shift with its `.item()` calls removed."""
    target = getattr(monster_module, "compute_scale_shift", None)
    owner = monster_module
    if target is None:  # a method in some versions
        owner = monster_module.Monster
        target = getattr(owner, "compute_scale_shift")
    source = textwrap.dedent(inspect.getsource(target))
    if ".item()" not in source:
        print("compute_scale_shift has no .item() (already patched?)", file=sys.stderr)
        return
    namespace = dict(vars(monster_module))
    exec(compile(source.replace(".item()", ""), "<patched compute_scale_shift>", "exec"),
         namespace)
    setattr(owner, "compute_scale_shift", namespace["compute_scale_shift"])
    monster_module.compute_scale_shift = namespace["compute_scale_shift"]


def patch_attention() -> None:
    if not hasattr(F, "scaled_dot_product_attention"):
        return
    for name, module in list(sys.modules.items()):
        if module is None or not name.endswith("attention") or not hasattr(module, "Attention"):
            continue

        def forward(self, x, attn_bias=None):
            b, n, c = x.shape
            qkv = self.qkv(x).reshape(b, n, 3, self.num_heads, c // self.num_heads)
            q, k, v = qkv.permute(2, 0, 3, 1, 4).unbind(0)
            y = F.scaled_dot_product_attention(q, k, v, scale=self.scale)
            return self.proj_drop(self.proj(y.transpose(1, 2).reshape(b, n, c)))

        module.Attention.forward = forward
        if hasattr(module, "MemEffAttention"):
            module.MemEffAttention.forward = forward


# ----------------------------------------------------------------------------------------------
# Building, loading (MONSTER.md section 1.4) and tracing.


def build(monster_module, args, device):
    dav2 = args.depth_anything
    if dav2 is None:
        from depth_anything_v2.dpt import DepthAnythingV2  # noqa: E402
        features = {"vits": 64, "vitb": 128, "vitl": 256, "vitg": 384}[args.encoder]
        channels = {"vits": [48, 96, 192, 384], "vitb": [96, 192, 384, 768],
                    "vitl": [256, 512, 1024, 1024], "vitg": [1536, 1536, 1536, 1536]}
        fresh = DepthAnythingV2(encoder=args.encoder, features=features,
                                out_channels=channels[args.encoder])
        dav2 = Path(tempfile.mkdtemp()) / f"depth_anything_v2_{args.encoder}.pth"
        torch.save(fresh.state_dict(), dav2)
    cfg = argparse.Namespace(
        encoder=args.encoder, hidden_dims=[128, 128, 128], n_gru_layers=3, corr_levels=2,
        corr_radius=4, max_disp=args.max_disp, n_downsample=2, corr_implementation="reg",
        shared_backbone=False, mixed_precision=False, slow_fast_gru=False,
        depth_anything_v2_path=str(dav2))
    model = monster_module.Monster(cfg)
    state = torch.load(args.checkpoint, map_location="cpu")
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    state = {k.replace("module.", ""): v for k, v in state.items()}
    model.load_state_dict(state, strict=True)
    return model.to(device).eval()


class Wrapper(torch.nn.Module):
    def __init__(self, model, iters: int):
        super().__init__()
        self.model, self.iters = model, iters

    def forward(self, left, right):
        return self.model(left, right, iters=self.iters, test_mode=True)


def example(h: int, w: int, seed: int, device) -> tuple[torch.Tensor, torch.Tensor]:
    """A smooth random texture and its copy shifted by a few px: a plausible stereo pair."""
    g = torch.Generator().manual_seed(seed)
    base = F.interpolate(torch.rand(1, 3, h // 8, w // 8 + 8, generator=g), scale_factor=8,
                         mode="bilinear", align_corners=False) * 255
    shift = 8 + seed % 24
    left = base[..., shift:shift + w].contiguous()
    right = base[..., 0:w].contiguous()
    return left.to(device), right.to(device)


def method_name(h: int, w: int, count: int) -> str:
    return "forward" if count == 1 else f"forward_{h}x{w}"


def check(traced, eager, method: str, h: int, w: int, device, tolerance: float) -> float:
    worst = 0.0
    for seed in (1, 2):  # the second input catches constants frozen from the first
        left, right = example(h, w, seed, device)
        with torch.no_grad():
            expected = eager(left, right)
            got = getattr(traced, method)(left, right)
        worst = max(worst, (got - expected).abs().max().item())
    print(f"{method}: max |trace - eager| = {worst:.2e} px", file=sys.stderr)
    if worst > tolerance:
        sys.exit(f"{method}: the trace differs from eager PyTorch by {worst:.3g} px "
                 f"(> {tolerance}); not written")
    return worst


def metadata(args, shapes, device: str) -> dict:
    count = len(shapes)
    return {
        "version": 1, "architecture": "monster", "output": "disparity",
        "input_shapes": [{"height": h, "width": w, "method": method_name(h, w, count)}
                         for h, w in shapes],
        "size_multiple": 32, "iterations": args.iters, "max_disp": args.max_disp,
        "channels": 3, "value_range": [0, 255], "batch": 1, "device": device,
        "dtype": "float32", "encoder": args.encoder, "torch_version": torch.__version__,
        "checkpoint": args.checkpoint.name, "checkpoint_sha256": sha256(args.checkpoint),
        "normalization": "paper (MONSTER.md 2.2)",
    }


def export_aoti(wrapper, args, shapes, meta, device) -> None:
    version = tuple(int(v) for v in torch.__version__.split("+")[0].split(".")[:2])
    if version < (2, 6):
        sys.exit(f"--aoti needs PyTorch >= 2.6 (this is {torch.__version__})")
    for h, w in shapes:
        left, right = example(h, w, 1, device)
        program = torch.export.export(wrapper, (left, right))
        stem = args.out.with_suffix("")
        package = Path(f"{stem}_{h}x{w}.pt2")
        torch._inductor.aoti_compile_and_package(program, package_path=str(package))
        single = dict(meta, input_shapes=[{"height": h, "width": w, "method": "forward"}])
        package.with_suffix(".json").write_text(json.dumps(single, indent=2))
        print(f"wrote {package}", file=sys.stderr)


def main() -> None:
    args = parse_args()
    if args.iters < 8:
        sys.exit("--iters must be at least 8 (the mono fusion runs at iters - 7)")
    if args.device == "cuda" and not torch.cuda.is_available():
        sys.exit("--device cuda, but this PyTorch sees no CUDA device")
    device = torch.device(args.device)
    shapes = [parse_shape(s) for s in args.shapes]
    monster_module = import_monster(args.monster_repo)
    wrapper = Wrapper(build(monster_module, args, device), args.iters).eval()
    inputs = {method_name(h, w, len(shapes)): example(h, w, 0, device) for h, w in shapes}
    with torch.no_grad():
        traced = torch.jit.trace_module(wrapper, inputs, check_trace=False)
    for h, w in shapes:
        check(traced, wrapper, method_name(h, w, len(shapes)), h, w, device, args.tolerance)
    meta = metadata(args, shapes, args.device)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.jit.save(traced, str(args.out), _extra_files={"diastereo.json": json.dumps(meta)})
    print(f"wrote {args.out} ({', '.join(f'{h}x{w}' for h, w in shapes)})", file=sys.stderr)
    if args.aoti:
        export_aoti(wrapper, args, shapes, meta, device)


if __name__ == "__main__":
    main()
