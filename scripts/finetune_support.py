"""What scripts/finetune_monster.py needs besides the data: the loss, the validation metrics,
the optimiser and its schedule, the processes of a distributed run, the checkpoints and the
run's other outputs (docs/finetune.md says where each choice comes from)."""

from __future__ import annotations

import csv
import json
import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

SPLITS = ("synchronic", "diachronic")


class RunError(Exception):
    """A failure with the project's exit status (2 usage, 3 bad input, 4 resources, 5 partial,
    1 other): printed as one `error:` line."""

    def __init__(self, message: str, status: int = 3):
        super().__init__(message)
        self.status = status


# ----------------------------------------------------------------------------------------------
# The loss (upstream MonSter's sequence loss with the paper's border; docs/finetune.md)


def valid_mask(gt: torch.Tensor, max_disp: float, border: int) -> torch.Tensor:
    """GT in (0, max_disp), less `border` px on every side of the crop (the paper: predictions
    near a crop's edge see half a context)."""
    valid = (gt > 0) & (gt < max_disp)
    if border > 0:
        valid[..., :border, :] = False
        valid[..., -border:, :] = False
        valid[..., :border] = False
        valid[..., -border:] = False
    return valid


def prediction_weights(count: int, gamma: float = 0.9) -> list[float]:
    """γ' = γ^(15 / (N − 1)) and w_i = γ'^(N − 1 − i): the last prediction weighs 1 and the
    first γ^15 whatever the number of iterations."""
    if count == 1:
        return [1.0]
    adjusted = gamma ** (15 / (count - 1))
    return [adjusted ** (count - 1 - i) for i in range(count)]


def sequence_loss(init_disp, disp_preds, gt, valid, gamma: float = 0.9) -> torch.Tensor | None:
    """Smooth-L1 of the initial disparity plus the weighted L1 of every prediction (the mono
    branch's included), each a mean over the valid pixels. None when no pixel is valid."""
    keep = valid & ~torch.isnan(init_disp)
    if not bool(keep.any()):
        return None
    loss = F.smooth_l1_loss(init_disp[keep].float(), gt[keep], reduction="mean")
    for weight, pred in zip(prediction_weights(len(disp_preds), gamma), disp_preds):
        error = (pred.float() - gt).abs()
        loss = loss + weight * error[valid & ~torch.isnan(error)].mean()
    return loss


def split_losses(outputs, gt, diachronic, max_disp, border):
    """The sequence loss of the batch's synchronic and diachronic samples, each weighted by its
    share of the batch (the paper's code): total = Σ_split (n_split / B) · loss_split, where
    loss_split averages over that split's valid pixels. Returns the total and, per split,
    (loss or None, n_split)."""
    init_disp, disp_preds, _ = outputs
    batch = gt.shape[0]
    valid = valid_mask(gt, max_disp, border)
    total = init_disp.new_zeros(()).float()
    parts = {}
    for split, members in (("synchronic", ~diachronic), ("diachronic", diachronic)):
        index = torch.nonzero(members, as_tuple=False).squeeze(-1)
        if index.numel() == 0:
            parts[split] = (None, 0)
            continue
        loss = sequence_loss(init_disp[index], [p[index] for p in disp_preds], gt[index],
                             valid[index])
        parts[split] = (loss, int(index.numel()))
        if loss is not None:
            total = total + loss * (index.numel() / batch)
    return total, parts


# ----------------------------------------------------------------------------------------------
# Validation metrics: eval-disparity's definitions (docs/eval-disparity.md)


class DisparityScores:
    """Pooled over every valid GT pixel of every pair: EPE = mean |pred − gt|, bad-τ = share of
    valid GT pixels with |pred − gt| > τ (a missing prediction counts as bad); valid GT = finite
    (NaN is make_dataset.py's nodata)."""

    def __init__(self):
        self.pairs = self.pixels = self.compared = 0
        self.abs_sum = 0.0
        self.good = {1: 0, 3: 0}

    def add(self, pred: np.ndarray, gt: np.ndarray) -> None:
        valid = np.isfinite(gt)
        self.pairs += 1
        self.pixels += int(valid.sum())
        have = valid & np.isfinite(pred)
        error = np.abs(pred[have].astype(np.float64) - gt[have])
        self.compared += int(have.sum())
        self.abs_sum += float(error.sum())
        for tau in self.good:
            self.good[tau] += int((error <= tau).sum())

    def row(self) -> dict:
        if not self.pixels:
            return {"pairs": self.pairs, "pixels": 0, "epe": "", "bad1": "", "bad3": ""}
        return {"pairs": self.pairs, "pixels": self.pixels,
                "epe": self.abs_sum / self.compared if self.compared else "",
                "bad1": 1 - self.good[1] / self.pixels, "bad3": 1 - self.good[3] / self.pixels}


# ----------------------------------------------------------------------------------------------
# Optimiser and schedule (upstream's fetch_optimizer, the paper's values as defaults)


def optimiser_and_schedule(model, lr: float, weight_decay: float, steps: int):
    """AdamW, `feat_decoder` at lr/2 and every other trainable parameter at lr (the frozen
    Depth-Anything encoder and depth head are left out), OneCycle over steps + 100 with 1 %
    warm-up, linear annealing, no momentum cycling."""
    decoder = list(model.feat_decoder.parameters())
    decoder_ids = {id(p) for p in decoder}
    rest = [p for p in model.parameters() if p.requires_grad and id(p) not in decoder_ids]
    optimiser = torch.optim.AdamW([{"params": decoder, "lr": lr / 2}, {"params": rest, "lr": lr}],
                                  lr=lr, weight_decay=weight_decay, eps=1e-8)
    schedule = torch.optim.lr_scheduler.OneCycleLR(
        optimiser, [lr / 2, lr], steps + 100, pct_start=0.01, cycle_momentum=False,
        anneal_strategy="linear")
    return optimiser, schedule


# ----------------------------------------------------------------------------------------------
# Processes: torchrun (RANK, WORLD_SIZE, LOCAL_RANK) or Slurm (SLURM_PROCID, SLURM_NTASKS,
# SLURM_LOCALID)


def process_layout() -> dict:
    env = os.environ
    if "WORLD_SIZE" in env:
        return {"rank": int(env.get("RANK", 0)), "world": int(env["WORLD_SIZE"]),
                "local": int(env.get("LOCAL_RANK", 0)), "launcher": "torchrun"}
    if int(env.get("SLURM_NTASKS", "1")) > 1 and "SLURM_PROCID" in env:
        return {"rank": int(env["SLURM_PROCID"]), "world": int(env["SLURM_NTASKS"]),
                "local": int(env.get("SLURM_LOCALID", 0)), "launcher": "slurm"}
    return {"rank": 0, "world": 1, "local": 0, "launcher": "single"}


def slurm_rendezvous() -> None:
    """MASTER_ADDR / MASTER_PORT for a Slurm-launched group: the job's first node and a port
    derived from the job id (every task computes the same)."""
    if "MASTER_ADDR" not in os.environ:
        nodes = os.environ.get("SLURM_JOB_NODELIST", "localhost")
        try:
            first = subprocess.run(["scontrol", "show", "hostnames", nodes], capture_output=True,
                                   text=True, check=True).stdout.split()[0]
        except (OSError, subprocess.CalledProcessError, IndexError):
            first = nodes.split(",")[0]
        os.environ["MASTER_ADDR"] = first
    job = int(os.environ.get("SLURM_JOB_ID", 0))
    os.environ.setdefault("MASTER_PORT", str(20000 + job % 20000))


def start_processes(layout: dict, device_kind: str):
    """The device of this process; joins the process group when there are several."""
    if device_kind == "cuda":
        torch.cuda.set_device(layout["local"])
        device = torch.device("cuda", layout["local"])
    else:
        device = torch.device("cpu")
    if layout["world"] > 1:
        if layout["launcher"] == "slurm":
            slurm_rendezvous()
        torch.distributed.init_process_group(
            backend="nccl" if device_kind == "cuda" else "gloo", rank=layout["rank"],
            world_size=layout["world"])
    return device


def all_ranks_sum(values: list[float], device, world: int) -> list[float]:
    if world == 1:
        return values
    tensor = torch.tensor(values, dtype=torch.float64, device=device)
    torch.distributed.all_reduce(tensor)
    return tensor.tolist()


# ----------------------------------------------------------------------------------------------
# Checkpoints: RUN/checkpoints/step_NNNNNN.pth is the released layout (a flat state dict, every
# key `module.`-prefixed as upstream's DataParallel saves it), which export_monster.py and
# MonSter's evaluation load; the optimiser, schedule, RNG and data-order state sits beside it in
# step_NNNNNN.state.pth.


def atomic_torch_save(obj, path: Path) -> None:
    partial = path.with_name(path.name + ".partial")
    torch.save(obj, partial)
    os.replace(partial, path)


def atomic_write_text(path: Path, text: str) -> None:
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    os.replace(partial, path)


def weights_path(run: Path, step: int) -> Path:
    return run / "checkpoints" / f"step_{step:06d}.pth"


def state_path(run: Path, step: int) -> Path:
    return run / "checkpoints" / f"step_{step:06d}.state.pth"


def rng_states() -> dict:
    states = {"python": random.getstate(), "numpy": np.random.get_state(),
              "torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        states["cuda"] = torch.cuda.get_rng_state_all()
    return states


def restore_rng_states(states: dict) -> None:
    random.setstate(states["python"])
    np.random.set_state(states["numpy"])
    torch.set_rng_state(states["torch"])
    if "cuda" in states and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])


def save_checkpoint(run: Path, step: int, model, optimiser, schedule, data_order: dict) -> Path:
    """Weights first, then the state: a state file always has its weights. Only the newest
    state file is kept (resuming needs no other; each is about twice the trainable weights)."""
    weights = weights_path(run, step)
    atomic_torch_save({f"module.{k}": v.detach().cpu()
                       for k, v in model.state_dict().items()}, weights)
    atomic_torch_save({"step": step, "optimizer": optimiser.state_dict(),
                       "scheduler": schedule.state_dict(), "rng": rng_states(),
                       "data_order": data_order}, state_path(run, step))
    for old in (run / "checkpoints").glob("step_*.state.pth"):
        if old != state_path(run, step):
            old.unlink()
    return weights


def last_checkpoint(run: Path) -> int | None:
    """The newest step whose weights and state are both complete."""
    steps = []
    for path in (run / "checkpoints").glob("step_*.state.pth"):
        step = int(path.name[len("step_"):-len(".state.pth")])
        if weights_path(run, step).is_file():
            steps.append(step)
    return max(steps) if steps else None


# ----------------------------------------------------------------------------------------------
# log.csv, val.csv, curves.png


LOG_FIELDS = ["step", "loss", "loss_synchronic", "loss_diachronic", "samples_synchronic",
              "samples_diachronic", "lr", "seconds", "peak_memory_gib"]
VAL_FIELDS = ["step", "split", "pairs", "pixels", "epe", "bad1", "bad3"]


def read_rows(path: Path, up_to_step: int | None = None) -> list[dict]:
    """A CSV's rows, those after `up_to_step` dropped (steps a resumed run does again)."""
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if up_to_step is None or int(r["step"]) <= up_to_step]


def write_rows(path: Path, fields: list[str], rows: list[dict]) -> None:
    partial = path.with_name(path.name + ".partial")
    with open(partial, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(partial, path)


def number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def plot_curves(path: Path, log_rows: list[dict], val_rows: list[dict]) -> None:
    """Training losses (total and per split) and learning rate against step, and the validation
    EPE / bad-3 per split (matplotlib's Agg backend: no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, (losses, validation) = plt.subplots(1, 2, figsize=(12, 4.5))
    steps = [int(r["step"]) for r in log_rows]
    for key, label in (("loss", "loss"), ("loss_synchronic", "synchronic"),
                       ("loss_diachronic", "diachronic")):
        values = [number(r[key]) for r in log_rows]
        if any(np.isfinite(values)):
            losses.plot(steps, values, label=label, linewidth=1)
    losses.set_xlabel("step")
    losses.set_ylabel("sequence loss")
    losses.set_yscale("log")
    losses.legend(loc="upper right")
    rate = losses.twinx()
    rate.plot(steps, [number(r["lr"]) for r in log_rows], color="grey", linestyle=":",
              linewidth=1)
    rate.set_ylabel("lr (dotted)")
    for split in ("all",) + SPLITS:
        rows = [r for r in val_rows if r["split"] == split and r["epe"] != ""]
        if rows:
            validation.plot([int(r["step"]) for r in rows], [number(r["epe"]) for r in rows],
                            marker="o", label=f"EPE {split}")
    validation.set_xlabel("step")
    validation.set_ylabel("validation EPE (px)")
    if val_rows:
        validation.legend(loc="upper right")
    figure.tight_layout()
    partial = path.with_name(path.stem + ".partial.png")
    figure.savefig(partial, dpi=100)
    plt.close(figure)
    os.replace(partial, path)


def write_json(path: Path, value: dict) -> None:
    atomic_write_text(path, json.dumps(value, indent=2, sort_keys=True) + "\n")


# ----------------------------------------------------------------------------------------------
# Slurm


def requeue_this_job() -> bool:
    """scontrol requeue of the running job (its next start runs the same command, which
    resumes: --slurm always adds --resume)."""
    job = os.environ.get("SLURM_JOB_ID")
    if not job or shutil.which("scontrol") is None:
        return False
    result = subprocess.run(["scontrol", "requeue", job], capture_output=True, text=True)
    if result.returncode != 0:
        print(f"scontrol requeue {job} failed: {result.stderr.strip()}", file=sys.stderr)
    return result.returncode == 0
