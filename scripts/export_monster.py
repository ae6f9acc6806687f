#!/usr/bin/env python3
"""Export MonSter (github.com/Junda24/MonSter, or the copy vendored by the paper's code in
thirdparty/MonSter) for diastereo's monster-infer.

Writes one TorchScript archive holding one traced method per input shape (a traced MonSter is
fixed-shape and batch-1, docs/monster.md), with its metadata as the extra file
``diastereo.json`` (docs/monster-infer.md lists the fields):

  forward_<H>x<W>(left, right)   left, right: 1x3xHxW float32 RGB in [0, 255]
      -> disparity 1x1xHxW float32, left-referenced and positive (right pixel = x - d)

(``forward`` alone when one shape is exported.) Before writing, every method is compared with
eager PyTorch on two different inputs (the second one catches data-dependent values frozen
into the trace); the export is refused above --tolerance px.

Works on upstream MonSter and on the paper's vendored copy, from any working folder: upstream's
constructor reads ./pretrained/depth_anything_v2_<encoder>.pth relative to the working folder,
the vendored one reads args.depth_anything_v2_path; the model is built inside a scratch folder
that satisfies both. Patches applied in memory (the MonSter checkout is not modified):
  * core/monster.py compute_scale_shift returns 0-d tensors instead of .item() floats, which a
    trace would freeze into constants;
  * xFormers is disabled (XFORMERS_AVAILABLE = False): its custom operator cannot be exported;
  * DINOv2 attention uses torch.nn.functional.scaled_dot_product_attention when this PyTorch
    has it (>= 2.0; same mathematics as the plain softmax(QK^T)V fallback), else the fallback;
  * modules MonSter imports but never calls at inference are stood in for when missing:
    opt_einsum (its `contract` is torch.einsum) and cv2 (Depth-Anything's image helpers).

Weights are inputs given by path; nothing is downloaded:
  MonSter checkpoint: the paper's fine-tuned weights (Hugging Face emasquil/diachronic-stereo) or
                      MonSter's mix_all.pth (Hugging Face cjd24/MonSter); with or without
                      `module.` prefixes, or under a "state_dict" key
  Depth-Anything-V2:  depth_anything_v2_<encoder>.pth (only the constructor needs it; every
                      tensor is overwritten by the checkpoint, so without --depth-anything a
                      freshly initialised state dict is used)

Example (Debian's python3-torch, python3-torchvision and python3-matplotlib, a clone in
~/src/MonSter):

  python3 scripts/export_monster.py --monster-repo ~/src/MonSter --checkpoint mix_all.pth \\
      --shapes 512x512 768x768 1024x1024 --iters 32 --device cuda --out models/monster.pt

Export on the device you will run on (a trace hard-codes it; the metadata records it and
monster-infer refuses the other one), in fp32. To load with Debian's LibTorch 1.13 export with
PyTorch 1.13. With --aoti (PyTorch >= 2.6) it also writes one AOTInductor package per shape,
<out>_<H>x<W>.pt2, with its metadata beside as <out>_<H>x<W>.json.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import inspect
import json
import os
import sys
import tempfile
import textwrap
from pathlib import Path

import torch
import torch.nn.functional as F

from export_support import stand_in_for_missing_modules

ENCODERS = {  # Monster.__init__'s mono_model_configs, and the ViT width that identifies each
    "vits": {"features": 64, "out_channels": [48, 96, 192, 384], "embed_dim": 384},
    "vitb": {"features": 128, "out_channels": [96, 192, 384, 768], "embed_dim": 768},
    "vitl": {"features": 256, "out_channels": [256, 512, 1024, 1024], "embed_dim": 1024},
    "vitg": {"features": 384, "out_channels": [1536, 1536, 1536, 1536], "embed_dim": 1536},
}


class ExportError(Exception):
    """A user-facing failure: printed as one `error:` line, exit status 3."""


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--monster-repo", type=Path, required=True,
                   help="checkout of MonSter (the folder holding core/ and "
                        "Depth-Anything-V2-list3/)")
    p.add_argument("--checkpoint", type=Path, required=True, help="MonSter state dict (.pth)")
    p.add_argument("--depth-anything", type=Path,
                   help="depth_anything_v2_<encoder>.pth (default: a fresh state dict)")
    p.add_argument("--shapes", nargs="+", default=["1024x1024"],
                   help="input shapes HxW, multiples of 32 (one traced method each)")
    p.add_argument("--iters", type=int, default=32, help="GRU iterations (paper: 32; >= 8)")
    p.add_argument("--max-disp", type=int, default=192,
                   help="cost-volume reach (the released evaluation: 192)")
    p.add_argument("--encoder", default="vitl", choices=sorted(ENCODERS))
    p.add_argument("--device", choices=["cpu", "cuda"], default="cpu",
                   help="device to trace on, and the only one the export runs on")
    p.add_argument("--tolerance", type=float, default=1e-3,
                   help="largest |trace - eager| accepted, in px")
    p.add_argument("--aoti", action="store_true",
                   help="also write AOTInductor packages (PyTorch >= 2.6)")
    p.add_argument("--out", type=Path, required=True, help="output archive (.pt)")
    return p.parse_args(argv)


def parse_shape(text: str) -> tuple[int, int]:
    try:
        h, w = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ExportError(f"--shapes {text}: expected HxW, for example 512x768") from None
    if h <= 0 or w <= 0 or h % 32 or w % 32:
        raise ExportError(f"--shapes {text}: H and W must be positive multiples of 32 "
                          "(MonSter's 1/32 feature maps)")
    if h < 64 or w < 64:
        raise ExportError(f"--shapes {text}: at least 64x64 (the hourglass downsamples 1/4 by 8)")
    return h, w


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


# ----------------------------------------------------------------------------------------------
# Importing MonSter, with the in-memory patches listed in the module docstring.


def import_monster(repo: Path):
    repo = repo.expanduser().resolve()
    if not (repo / "core" / "monster.py").is_file():
        raise ExportError(f"--monster-repo {repo}: no core/monster.py there (expected a "
                          "checkout of MonSter, the folder holding core/ and "
                          "Depth-Anything-V2-list3/)")
    if not (repo / "Depth-Anything-V2-list3" / "depth_anything_v2").is_dir():
        raise ExportError(f"--monster-repo {repo}: no Depth-Anything-V2-list3/depth_anything_v2")
    for path in (repo / "Depth-Anything-V2-list3", repo):
        sys.path.insert(0, str(path))
    stand_in_for_missing_modules()
    disable_xformers()
    import core.monster as monster_module  # noqa: E402  (needs the paths above)
    disable_xformers()
    patch_scale_shift(monster_module)
    patch_attention()
    return monster_module


def disable_xformers() -> None:
    for module in list(sys.modules.values()):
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


def constructor_kind(monster_module) -> str:
    """'vendored' when Monster.__init__ reads args.depth_anything_v2_path, else 'upstream'."""
    source = inspect.getsource(monster_module.Monster.__init__)
    return "vendored" if "depth_anything_v2_path" in source else "upstream"


# ----------------------------------------------------------------------------------------------
# Building and loading (the paper's build_monster: "state_dict" unwrapped, every "module."
# removed, strict).


def evaluation_args(encoder: str, max_disp: int, depth_anything: Path) -> argparse.Namespace:
    return argparse.Namespace(
        encoder=encoder, hidden_dims=[128, 128, 128], n_gru_layers=3, corr_levels=2,
        corr_radius=4, max_disp=max_disp, n_downsample=2, corr_implementation="reg",
        shared_backbone=False, mixed_precision=False, slow_fast_gru=False,
        depth_anything_v2_path=str(depth_anything))


@contextlib.contextmanager
def working_folder(path: Path):
    previous = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)


def fresh_depth_anything(encoder: str, path: Path) -> None:
    from depth_anything_v2.dpt import DepthAnythingV2  # noqa: E402
    c = ENCODERS[encoder]
    model = DepthAnythingV2(encoder=encoder, features=c["features"],
                            out_channels=c["out_channels"])
    torch.save(model.state_dict(), path)


def construct(monster_module, encoder: str, max_disp: int, depth_anything: Path | None):
    """Monster(args) in a scratch folder holding pretrained/depth_anything_v2_<encoder>.pth, the
    path upstream's constructor reads; the vendored one reads depth_anything_v2_path."""
    with tempfile.TemporaryDirectory(prefix="export_monster_") as scratch:
        pretrained = Path(scratch) / "pretrained"
        pretrained.mkdir()
        dav2 = pretrained / f"depth_anything_v2_{encoder}.pth"
        if depth_anything is None:
            fresh_depth_anything(encoder, dav2)
        else:
            if not depth_anything.is_file():
                raise ExportError(f"--depth-anything {depth_anything}: no such file")
            dav2.symlink_to(depth_anything.expanduser().resolve())
        with working_folder(Path(scratch)):
            try:
                return monster_module.Monster(evaluation_args(encoder, max_disp, dav2))
            except RuntimeError as e:  # a Depth-Anything file of another encoder
                raise ExportError(f"Depth-Anything weights {depth_anything} do not fit "
                                  f"--encoder {encoder}: {str(e).splitlines()[0]}") from None


def read_checkpoint(path: Path) -> dict:
    if not path.is_file():
        raise ExportError(f"--checkpoint {path}: no such file")
    try:
        state = torch.load(str(path), map_location="cpu")
    except Exception as e:  # torch raises several types for a file that is not a checkpoint
        raise ExportError(f"--checkpoint {path}: not a PyTorch checkpoint ({e})") from None
    if isinstance(state, dict) and isinstance(state.get("state_dict"), dict):
        state = state["state_dict"]
    if not isinstance(state, dict) or not all(torch.is_tensor(v) for v in state.values()):
        raise ExportError(f"--checkpoint {path}: expected a state dict (name -> tensor), "
                          f"optionally under \"state_dict\"; got {type(state).__name__}")
    return {k.replace("module.", ""): v for k, v in state.items()}


def checkpoint_encoder(state: dict) -> str | None:
    weight = state.get("mono_encoder.cls_token")
    if weight is None:
        return None
    for name, c in ENCODERS.items():
        if weight.shape[-1] == c["embed_dim"]:
            return name
    return None


def listed(keys, limit=8) -> str:
    keys = sorted(keys)
    more = f" (and {len(keys) - limit} more)" if len(keys) > limit else ""
    return ", ".join(keys[:limit]) + more


def load_weights(model, state: dict, path: Path, encoder: str) -> None:
    expected = model.state_dict()
    missing = set(expected) - set(state)
    unexpected = set(state) - set(expected)
    if missing or unexpected:
        raise ExportError(
            f"--checkpoint {path} is not a MonSter-{encoder} state dict: "
            f"{len(missing)} missing keys [{listed(missing)}], "
            f"{len(unexpected)} unexpected keys [{listed(unexpected)}]")
    wrong = [k for k in expected if expected[k].shape != state[k].shape]
    if wrong:
        k = wrong[0]
        raise ExportError(f"--checkpoint {path}: {len(wrong)} tensors of another shape, first "
                          f"{k}: {tuple(state[k].shape)} where MonSter-{encoder} has "
                          f"{tuple(expected[k].shape)}")
    model.load_state_dict(state, strict=True)


def build(monster_module, encoder: str, max_disp: int, checkpoint: Path,
          depth_anything: Path | None, device):
    state = read_checkpoint(checkpoint)
    found = checkpoint_encoder(state)
    if found is not None and found != encoder:  # before building a big model for nothing
        raise ExportError(f"--checkpoint {checkpoint} holds a {found} MonSter, not --encoder "
                          f"{encoder}; pass --encoder {found}")
    model = construct(monster_module, encoder, max_disp, depth_anything)
    load_weights(model, state, checkpoint, encoder)
    return model.to(device).eval()


# ----------------------------------------------------------------------------------------------
# Tracing: one method per shape, all sharing the weights.


class Wrapper(torch.nn.Module):
    def __init__(self, model, iters: int):
        super().__init__()
        self.model, self.iters = model, iters

    def forward(self, left, right):
        return self.model(left, right, iters=self.iters, test_mode=True)


def method_name(h: int, w: int, count: int) -> str:
    return "forward" if count == 1 else f"forward_{h}x{w}"


def wrapper_with_methods(model, iters: int, names) -> Wrapper:
    """trace_module traces methods that exist on the module: give it one per shape."""
    methods = {n: Wrapper.forward for n in names if n != "forward"}
    cls = type("Wrapper", (Wrapper,), methods) if methods else Wrapper
    return cls(model, iters).eval()


def example(h: int, w: int, seed: int, device) -> tuple[torch.Tensor, torch.Tensor]:
    """A smooth random texture and its copy shifted by a few px: a plausible stereo pair."""
    g = torch.Generator().manual_seed(seed)
    base = F.interpolate(torch.rand(1, 3, h // 8, w // 8 + 8, generator=g), scale_factor=8,
                         mode="bilinear", align_corners=False) * 255
    shift = 8 + seed % 24
    left = base[..., shift:shift + w].contiguous()
    right = base[..., 0:w].contiguous()
    return left.to(device), right.to(device)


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
        raise ExportError(f"{method}: the trace differs from eager PyTorch by {worst:.3g} px "
                          f"(> --tolerance {tolerance}); not written")
    return worst


def trace(wrapper, shapes, device):
    count = len(shapes)
    inputs = {method_name(h, w, count): example(h, w, 0, device) for h, w in shapes}
    with torch.no_grad():
        return torch.jit.trace_module(wrapper, inputs, check_trace=False)


def metadata(args, shapes, device: str, constructor: str, parity: dict) -> dict:
    count = len(shapes)
    return {
        "version": 1, "architecture": "monster", "output": "disparity",
        "input_shapes": [{"height": h, "width": w, "method": method_name(h, w, count)}
                         for h, w in shapes],
        "size_multiple": 32, "iterations": args.iters, "max_disp": args.max_disp,
        "channels": 3, "value_range": [0, 255], "batch": 1, "device": device,
        "dtype": "float32", "encoder": args.encoder, "torch_version": torch.__version__,
        "checkpoint": args.checkpoint.name, "checkpoint_sha256": sha256(args.checkpoint),
        "monster_constructor": constructor, "trace_vs_eager_px": parity,
        "normalization": "paper (docs/monster-infer.md, input preparation)",
    }


def save_atomically(traced, out: Path, meta: dict) -> None:
    """Written under a temporary name and renamed: an interrupted export leaves no archive."""
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial")
    torch.jit.save(traced, str(partial), _extra_files={"diastereo.json": json.dumps(meta)})
    os.replace(partial, out)


def export_aoti(wrapper, args, shapes, meta, device) -> None:
    version = tuple(int(v) for v in torch.__version__.split("+")[0].split(".")[:2])
    if version < (2, 6):
        raise ExportError(f"--aoti needs PyTorch >= 2.6 (this is {torch.__version__})")
    for h, w in shapes:
        left, right = example(h, w, 1, device)
        program = torch.export.export(Wrapper(wrapper.model, wrapper.iters).eval(), (left, right))
        stem = args.out.with_suffix("")
        package = Path(f"{stem}_{h}x{w}.pt2")
        torch._inductor.aoti_compile_and_package(program, package_path=str(package))
        single = dict(meta, input_shapes=[{"height": h, "width": w, "method": "forward"}])
        package.with_suffix(".json").write_text(json.dumps(single, indent=2))
        print(f"wrote {package}", file=sys.stderr)


def main(argv=None) -> None:
    args = parse_args(argv)
    if args.iters < 8:
        raise ExportError("--iters must be at least 8 (the mono fusion runs at iters - 7)")
    if args.device == "cuda" and not torch.cuda.is_available():
        raise ExportError("--device cuda, but this PyTorch sees no CUDA device")
    device = torch.device(args.device)
    shapes = [parse_shape(s) for s in args.shapes]
    if len(set(shapes)) != len(shapes):
        raise ExportError(f"--shapes {' '.join(args.shapes)}: a shape is given twice")
    monster_module = import_monster(args.monster_repo)
    constructor = constructor_kind(monster_module)
    print(f"MonSter at {args.monster_repo}: {constructor} constructor", file=sys.stderr)
    model = build(monster_module, args.encoder, args.max_disp, args.checkpoint,
                  args.depth_anything, device)
    names = [method_name(h, w, len(shapes)) for h, w in shapes]
    wrapper = wrapper_with_methods(model, args.iters, names)
    traced = trace(wrapper, shapes, device)
    parity = {name: check(traced, wrapper, name, h, w, device, args.tolerance)
              for name, (h, w) in zip(names, shapes)}
    meta = metadata(args, shapes, args.device, constructor, parity)
    save_atomically(traced, args.out, meta)
    print(f"wrote {args.out} ({', '.join(f'{h}x{w}' for h, w in shapes)})", file=sys.stderr)
    if args.aoti:
        export_aoti(wrapper, args, shapes, meta, device)


if __name__ == "__main__":
    try:
        main()
    except ExportError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(3)
