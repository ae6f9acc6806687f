#!/usr/bin/env python3
"""Fine-tune MonSter (github.com/Junda24/MonSter, or the paper's vendored copy) on the training
set scripts/make_dataset.py writes, as the paper's released training does (docs/finetune.md).

  finetune_monster.py --monster-repo DIR --checkpoint mix_all.pth --dataset TRAIN --out RUN
                      [--steps 50000] [--batch 4] [--crop 512 512] [--lr 5e-5] [...]
                      [--resume] [--slurm [--sbatch-arg ARG ...] [--dry-run]]

The model is built exactly as scripts/export_monster.py builds it (that script is imported as a
module: same import of the user's checkout, same in-memory patches, same checkpoint checks);
nothing of MonSter is copied here. Defaults are the paper's training_configs/train_dfc.yaml:
AdamW at 5e-5 (feature decoder 2.5e-5), weight decay 1e-5, 50 000 steps of 4 random 512×512
crops, 22 GRU iterations, max_disp 576, the released augmentation, bf16 autocast on CUDA.

Writes RUN/checkpoints/step_NNNNNN.pth (the released state-dict layout, `module.` keys: give it
to export_monster.py --checkpoint) and step_NNNNNN.state.pth (optimiser, schedule, RNG, data
order; only the newest is kept), RUN/log.csv, RUN/val.csv, RUN/curves.png and RUN/config.json,
each written under a temporary name and renamed. --resume continues from RUN's newest
checkpoint (bit-identical on the CPU). SIGTERM, SIGUSR1 or Ctrl-C: the run saves at the end of
the step and exits 5; under Slurm it also requeues its job (scontrol requeue), whose restart
resumes. Several GPUs: torchrun --nproc_per_node N finetune_monster.py ..., or one Slurm task
per GPU (--slurm with --sbatch-arg=--ntasks-per-node=N --sbatch-arg=--gpus-per-task=1).

Exit status: 0 done; 2 usage; 3 bad input (dataset, checkpoint, crop); 4 resources (no CUDA,
out of memory, no sbatch); 5 stopped early by a signal (resumable); 1 anything else.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
import warnings
from datetime import datetime, timezone
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent
sys.path.insert(0, str(SCRIPTS))

import numpy as np  # noqa: E402
import torch  # noqa: E402

import export_monster  # noqa: E402  (the model is built as the export builds it)
import finetune_data as data  # noqa: E402
import finetune_support as support  # noqa: E402
from finetune_support import RunError  # noqa: E402

# Options that change what a step computes: a resumed run must be given the same ones.
TRAINING_OPTIONS = ["dataset", "steps", "batch", "crop", "lr", "weight_decay", "train_iters",
                    "max_disp", "border", "encoder", "seed", "synchronic_only", "val_aois",
                    "exclude_aois", "augment", "overfit_batch", "precision", "world_size"]


class Parser(argparse.ArgumentParser):
    """argparse's usage errors as the project prints errors: one `error:` line, exit 2."""

    def error(self, message):
        print(f"error: {message} (--help lists the options)", file=sys.stderr)
        sys.exit(2)


def parse_args(argv=None) -> argparse.Namespace:
    p = Parser(description=__doc__.split("\n\n")[0],
               formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    io = p.add_argument_group("inputs and outputs")
    io.add_argument("--monster-repo", type=Path, required=True,
                    help="checkout of MonSter (the folder holding core/ and "
                         "Depth-Anything-V2-list3/)")
    io.add_argument("--checkpoint", type=Path, required=True,
                    help="starting weights: MonSter's mix_all.pth or a previous run's "
                         "step_NNNNNN.pth")
    io.add_argument("--depth-anything", type=Path,
                    help="depth_anything_v2_<encoder>.pth for the constructor (every tensor is "
                         "overwritten by --checkpoint; default: a fresh state dict)")
    io.add_argument("--dataset", type=Path, required=True,
                    help="folder written by scripts/make_dataset.py")
    io.add_argument("--out", type=Path, required=True, help="run folder RUN")
    tr = p.add_argument_group("training (defaults: the paper's train_dfc.yaml)")
    tr.add_argument("--steps", type=int, default=50000, help="optimiser steps")
    tr.add_argument("--batch", type=int, default=4, help="pairs per step, over all processes")
    tr.add_argument("--crop", type=int, nargs=2, default=[512, 512], metavar=("H", "W"),
                    help="training crop, multiples of 32")
    tr.add_argument("--lr", type=float, default=5e-5,
                    help="peak learning rate (the feature decoder gets half)")
    tr.add_argument("--weight-decay", type=float, default=1e-5, help="AdamW weight decay")
    tr.add_argument("--train-iters", type=int, default=22, help="GRU iterations in training")
    tr.add_argument("--max-disp", type=int, default=576,
                    help="cost-volume reach, and the largest GT disparity trained on")
    tr.add_argument("--border", type=int, default=32,
                    help="px of every crop side left out of the loss")
    tr.add_argument("--encoder", default="vitl", choices=sorted(export_monster.ENCODERS))
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--synchronic-only", action="store_true",
                    help="train on the synchronic pairs only (the paper's ablation)")
    tr.add_argument("--no-augment", action="store_true",
                    help="centre crops at scale 1, no colour jitter, no eraser")
    tr.add_argument("--overfit-batch", action="store_true",
                    help="train on one batch (the first step's, centre crops, no augmentation) "
                         "every step: a check that the loop can learn")
    tr.add_argument("--precision", choices=["auto", "bf16", "fp32"], default="auto",
                    help="autocast of the forward pass; auto: bf16 on CUDA (the paper), fp32 on "
                         "the CPU")
    va = p.add_argument_group("validation")
    va.add_argument("--val-aois", nargs="+", metavar="AOI",
                    help="AOIs held out for validation (names, or files of one AOI per line; "
                         "'none': no validation). Default: 5 %% of the AOIs, at least one, "
                         "drawn with --seed")
    va.add_argument("--exclude-aois", nargs="+", default=[], metavar="AOI",
                    help="AOIs used neither for training nor for validation (e.g. the test "
                         "AOIs; names or files)")
    va.add_argument("--val-every", type=int, default=2000,
                    help="validate every N steps and at the end (0: only at the end)")
    va.add_argument("--val-iters", type=int, default=32, help="GRU iterations in validation")
    va.add_argument("--val-crop", type=int, nargs=2, metavar=("H", "W"),
                    help="validation centre crop (default: --crop)")
    ru = p.add_argument_group("running")
    ru.add_argument("--device", choices=["auto", "cpu", "cuda"], default="auto",
                    help="auto: CUDA when this PyTorch sees a GPU")
    ru.add_argument("--workers", type=int, default=4, help="DataLoader worker processes")
    ru.add_argument("--threads", type=int, default=0, help="CPU threads of torch (0: its default)")
    ru.add_argument("--save-every", type=int, default=2000,
                    help="checkpoint every N steps and at the end")
    ru.add_argument("--log-every", type=int, default=20, help="progress line every N steps")
    ru.add_argument("--stop-after", type=int, default=0, metavar="N",
                    help="stop after step N as a preemption does: save, exit 5, --resume "
                         "continues (0: no stop)")
    ru.add_argument("--resume", action="store_true",
                    help="continue from RUN's newest checkpoint (none yet: start)")
    ru.add_argument("--slurm", action="store_true",
                    help="submit this command as a requeueable Slurm job and return")
    ru.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                    help="option for sbatch (repeatable), e.g. --sbatch-arg=--gres=gpu:1")
    ru.add_argument("--dry-run", action="store_true", help="with --slurm: print the sbatch command")
    ru.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p.parse_args(argv)


# ----------------------------------------------------------------------------------------------
# Checking the options (nothing is written before every check has passed)


def check_options(args) -> None:
    def usage(message):
        raise RunError(message, status=2)
    if args.steps < 1 or args.batch < 1:
        usage("--steps and --batch must be at least 1")
    for name in ("crop", "val_crop"):
        value = getattr(args, name)
        if value is not None and (min(value) < 64 or any(v % 32 for v in value)):
            usage(f"--{name.replace('_', '-')} {value[0]} {value[1]}: H and W must be multiples "
                  "of 32 (MonSter's 1/32 feature maps) and at least 64")
    if args.train_iters < 1 or args.val_iters < 8:
        usage("--train-iters must be at least 1 and --val-iters at least 8 (the mono fusion "
              "runs at iters - 7)")
    if args.max_disp < 4 or args.lr <= 0 or args.border < 0:
        usage("--max-disp must be at least 4, --lr positive and --border non-negative")
    if min(args.val_every, args.save_every, args.workers, args.threads, args.stop_after) < 0 \
            or args.log_every < 1:
        usage("--val-every, --save-every, --workers, --threads and --stop-after must be >= 0, "
              "--log-every >= 1")
    if args.dry_run and not args.slurm:
        usage("--dry-run goes with --slurm")
    if args.save_every == 0:
        args.save_every = args.steps
    args.val_crop = args.val_crop or args.crop
    args.augment = not (args.no_augment or args.overfit_batch)


def choose_device(requested: str) -> str:
    if requested == "cuda" and not torch.cuda.is_available():
        raise RunError("--device cuda, but this PyTorch sees no CUDA device", status=4)
    if requested == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return requested


def check_crop_fits(dataset: data.Dataset, crop) -> None:
    """Every training canvas must hold the crop at scale 1 (the augmentation's down-scaling may
    still need the released reflect padding)."""
    smallest = min(dataset.train, key=lambda p: min(p.shape[0] - crop[0], p.shape[1] - crop[1]))
    h, w = smallest.shape
    if crop[0] > h or crop[1] > w:
        raise RunError(f"--crop {crop[0]} {crop[1]} is larger than the training pair "
                       f"{smallest.name} ({h}x{w} px); give a crop of at most its size",
                       status=3)


def check_batch(args, dataset, world: int) -> None:
    if args.batch % world:
        raise RunError(f"--batch {args.batch} is not a multiple of the {world} processes",
                       status=2)
    if args.batch > len(dataset.train):
        raise RunError(f"--batch {args.batch} is larger than the {len(dataset.train)} training "
                       "pairs", status=3)


# ----------------------------------------------------------------------------------------------
# The model: export_monster.py's import, construction and checkpoint checks


def build_model(args, monster_module, checkpoint: Path):
    try:
        state = export_monster.read_checkpoint(checkpoint)
        found = export_monster.checkpoint_encoder(state)
        if found is not None and found != args.encoder:
            raise RunError(f"--checkpoint {checkpoint} holds a {found} MonSter, not --encoder "
                           f"{args.encoder}; pass --encoder {found}", status=3)
        model = export_monster.construct(monster_module, args.encoder, args.max_disp,
                                         args.depth_anything)
        export_monster.load_weights(model, state, checkpoint, args.encoder)
    except export_monster.ExportError as e:
        raise RunError(str(e), status=3) from None
    return model


@contextlib.contextmanager
def monster_chatter(quiet: bool):
    """MonSter's import logs "xFormers not available" (DINOv2's logger) and its constructor
    prints the Depth-Anything channel lists on stdout: sent to stderr as progress, or dropped
    with --quiet (stdout stays clean either way)."""
    logging.getLogger("dinov2").setLevel(logging.ERROR if quiet else logging.WARNING)
    with open(os.devnull, "w") as devnull:
        with contextlib.redirect_stdout(devnull if quiet else sys.stderr):
            yield


def quiet_monster_warnings() -> None:
    """MonSter wraps parts of its forward in torch.autocast('cuda', float32), which PyTorch
    refuses with a warning at every call (on the CPU, and for float32 on CUDA): expected."""
    warnings.filterwarnings("ignore", message=".*autocast.*")
    warnings.filterwarnings("ignore", message=".*CUDA is not available.*")
    # grid_sample without align_corners, in MonSter's warp: its default is what MonSter means.
    warnings.filterwarnings("ignore", message="Default grid_sample and affine_grid behavior")
    warnings.filterwarnings("ignore", message="The given NumPy array is not writable")


# ----------------------------------------------------------------------------------------------
# The run folder


def resolved_options(args, world: int) -> dict:
    options = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    options["dataset"] = str(args.dataset.expanduser().resolve())
    options["world_size"] = world
    return options


def existing_run(run: Path, args) -> int | None:
    """The step to resume from (None: start), after checking RUN against the options."""
    has_checkpoint = (run / "checkpoints").is_dir() and support.last_checkpoint(run) is not None
    if not args.resume:
        if has_checkpoint or (run / "config.json").exists():
            raise RunError(f"--out {run} already holds a run; pass --resume to continue it or "
                           "choose another folder", status=2)
        return None
    if not has_checkpoint:
        return None
    return support.last_checkpoint(run)


def check_resumable(run: Path, options: dict) -> None:
    saved = json.loads((run / "config.json").read_text())["options"]
    changed = [k for k in TRAINING_OPTIONS if saved.get(k) != options.get(k)]
    if changed:
        detail = ", ".join(f"--{k.replace('_', '-')} {saved.get(k)!r} -> {options.get(k)!r}"
                           for k in changed)
        raise RunError(f"--resume with other training options than {run}'s: {detail}", status=2)


def run_config(args, options, dataset, constructor, device_kind, resumed_from) -> dict:
    return {"options": options, "torch_version": torch.__version__,
            "python": sys.version.split()[0], "device": device_kind,
            "monster_constructor": constructor,
            "start_checkpoint": {"path": str(args.checkpoint.expanduser().resolve()),
                                 "sha256": export_monster.sha256(args.checkpoint)},
            "dataset": {"path": str(dataset.root), "pairs": dataset.counts(),
                        "pair_lists": [n for n in data.PAIR_LISTS.values()
                                       if (dataset.root / n).is_file()]},
            "resumed": resumed_from}


# ----------------------------------------------------------------------------------------------
# Stopping on a signal


class StopRequest:
    """SIGTERM / SIGUSR1 (Slurm's preemption and time-limit warnings) and SIGINT ask the run to
    save at the end of the current step and stop; a second SIGINT stops at once."""

    def __init__(self):
        self.signal = None
        for sig in (signal.SIGTERM, signal.SIGUSR1, signal.SIGINT):
            signal.signal(sig, self.handle)

    def handle(self, signum, _frame):
        if self.signal == signal.SIGINT and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signal = signum

    def agreed(self, device, world: int) -> bool:
        """Every process stops at the same step (the signal may reach them at different
        times)."""
        return support.all_ranks_sum([float(self.signal is not None)], device, world)[0] > 0


# ----------------------------------------------------------------------------------------------
# Training


class Trainer:
    def __init__(self, args, model, dataset, device, layout, run: Path):
        self.args, self.dataset, self.device, self.run = args, dataset, device, run
        self.rank, self.world = layout["rank"], layout["world"]
        self.main_process = self.rank == 0
        self.net = model.to(device)
        self.model = self.net
        if self.world > 1:  # some parameters see no gradient at few iterations: unused ones
            self.net = torch.nn.parallel.DistributedDataParallel(
                self.net, device_ids=[device.index] if device.type == "cuda" else None,
                find_unused_parameters=True)
        self.optimiser, self.schedule = support.optimiser_and_schedule(
            self.model, args.lr, args.weight_decay, args.steps)
        self.bf16 = args.precision == "bf16"
        self.log_rows: list[dict] = []
        self.val_rows: list[dict] = []

    def say(self, message: str) -> None:
        if self.main_process and not self.args.quiet:
            print(message, file=sys.stderr, flush=True)

    # -- state --------------------------------------------------------------------------------

    def resume(self, step: int) -> None:
        state = torch.load(str(support.state_path(self.run, step)), map_location="cpu")
        self.optimiser.load_state_dict(state["optimizer"])
        self.schedule.load_state_dict(state["scheduler"])
        support.restore_rng_states(state["rng"])
        self.log_rows = support.read_rows(self.run / "log.csv", step)
        self.val_rows = support.read_rows(self.run / "val.csv", step)

    def data_order(self, step: int) -> dict:
        pairs, epoch = data.step_pairs(self.args.seed, 1 if self.args.overfit_batch else step,
                                       len(self.dataset.train), self.args.batch)
        return {"seed": self.args.seed, "next_step": step + 1, "epoch": int(epoch),
                "batch_pairs": [self.dataset.train[i].name for i in pairs],
                "rule": "finetune_data.step_pairs: per epoch a permutation seeded by "
                        "(seed, 1, epoch); per sample a generator seeded by (seed, 2, step, slot)"}

    def save(self, step: int) -> None:
        if self.main_process:
            path = support.save_checkpoint(self.run, step, self.model, self.optimiser,
                                           self.schedule, self.data_order(step))
            self.write_tables()
            self.say(f"step {step}: wrote {path}")
        if self.world > 1:
            torch.distributed.barrier()

    def write_tables(self) -> None:
        support.write_rows(self.run / "log.csv", support.LOG_FIELDS, self.log_rows)
        support.write_rows(self.run / "val.csv", support.VAL_FIELDS, self.val_rows)
        support.plot_curves(self.run / "curves.png", self.log_rows, self.val_rows)

    # -- one step -----------------------------------------------------------------------------

    def autocast(self):
        if self.bf16:
            return torch.autocast(device_type=self.device.type, dtype=torch.bfloat16)
        return contextlib.nullcontext()

    def train_mode(self) -> None:
        self.net.train()
        self.model.freeze_bn()  # MonSter's own: its 2-D BatchNorms in eval mode (as released)

    def step(self, batch) -> dict:
        left = batch["left"].to(self.device, non_blocking=True)
        right = batch["right"].to(self.device, non_blocking=True)
        gt = batch["disparity"].to(self.device, non_blocking=True)
        diachronic = batch["diachronic"].to(self.device)
        lr = self.optimiser.param_groups[-1]["lr"]  # this step's (the schedule moves it after)
        with self.autocast():
            outputs = self.net(left, right, iters=self.args.train_iters)
        total, parts = support.split_losses(outputs, gt, diachronic, self.args.max_disp,
                                            self.args.border)
        # Keeps the graph whole when no pixel of this process's batch is valid (DDP needs every
        # process to run backward).
        total = total + 0.0 * outputs[0].float().sum()
        self.optimiser.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(self.net.parameters(), 1.0)
        self.optimiser.step()
        self.schedule.step()
        row = dict(self.reduced_losses(total, parts), lr=lr)
        if self.device.type == "cuda":  # the most this process has held since it started
            row["peak_memory_gib"] = round(torch.cuda.max_memory_allocated(self.device) / 2**30, 3)
        return row

    def reduced_losses(self, total, parts) -> dict:
        """The step's losses over all processes: the total averaged, each split's loss averaged
        over the samples of that split."""
        values = [float(total.detach())]
        for split in support.SPLITS:
            loss, count = parts[split]
            counted = count if loss is not None else 0
            values += [float(loss.detach()) * counted if loss is not None else 0.0, counted, count]
        values = support.all_ranks_sum(values, self.device, self.world)
        row = {"loss": values[0] / self.world}
        for i, split in enumerate(support.SPLITS):
            weighted, counted, count = values[1 + 3 * i:4 + 3 * i]
            row[f"loss_{split}"] = weighted / counted if counted else ""
            row[f"samples_{split}"] = int(count)
        return row

    # -- validation ---------------------------------------------------------------------------

    def validate(self, step: int) -> None:
        if self.main_process and self.dataset.val:
            scores = {s: support.DisparityScores() for s in ("all",) + support.SPLITS}
            reader = data.PairReader(self.dataset.root)
            self.model.eval()
            with torch.no_grad():
                for pair in self.dataset.val:
                    sample = data.validation_sample(reader, pair, self.args.val_crop)
                    pred = self.model(sample["left"].to(self.device),
                                      sample["right"].to(self.device),
                                      iters=self.args.val_iters, test_mode=True)
                    top, left, h, w = sample["window"]
                    pred = pred[0, 0, top:top + h, left:left + w].float().cpu().numpy()
                    gt = sample["gt"].numpy()
                    scores["all"].add(pred, gt)
                    scores[pair.split].add(pred, gt)
            self.train_mode()
            for split, score in scores.items():
                if score.pairs:
                    self.val_rows.append({"step": step, "split": split, **score.row()})
            overall = scores["all"].row()
            self.say(f"step {step}: validation over {overall['pairs']} pairs: EPE "
                     f"{overall['epe']:.3f} px, bad-1 {overall['bad1']:.3f}, bad-3 "
                     f"{overall['bad3']:.3f}" if overall["pixels"] else
                     f"step {step}: validation pairs have no GT pixel")
            self.write_tables()
        if self.world > 1:
            torch.distributed.barrier()

    # -- the loop -----------------------------------------------------------------------------

    def loader(self, first: int):
        sampler = data.StepBatches(self.args.seed, len(self.dataset.train), self.args.batch,
                                   first, self.args.steps, self.rank, self.world,
                                   repeat_first=self.args.overfit_batch)
        samples = data.TrainingSamples(self.dataset, tuple(self.args.crop),
                                       data.Augmentation(enabled=self.args.augment))
        return torch.utils.data.DataLoader(samples, batch_sampler=sampler,
                                           num_workers=self.args.workers,
                                           pin_memory=self.device.type == "cuda")

    def progress(self, step: int, row: dict, seconds: float) -> None:
        if step != 1 and step % self.args.log_every and step != self.args.steps:
            return
        split = ", ".join(f"{s[:3]} {row[f'loss_{s}']:.3f}" for s in support.SPLITS
                          if row[f"loss_{s}"] != "")
        left = (self.args.steps - step) * seconds
        self.say(f"step {step}/{self.args.steps}: loss {row['loss']:.4f} ({split}), lr "
                 f"{row['lr']:.2e}, {seconds:.2f} s/step, {left / 3600:.1f} h left")

    def train(self, first: int, stop: StopRequest) -> int:
        self.train_mode()
        step = first - 1
        clock = time.time()
        for step, batch in enumerate(self.loader(first), start=first):
            row = self.step(batch)
            row.update(step=step, seconds=round(time.time() - clock, 4))  # loading + step
            self.log_rows.append(row)
            self.progress(step, row, row["seconds"])
            stopping = stop.agreed(self.device, self.world) or step == self.args.stop_after
            if step % self.args.save_every == 0 or step == self.args.steps or stopping:
                self.save(step)
            if step == self.args.steps or (self.args.val_every and
                                           step % self.args.val_every == 0):
                self.validate(step)
            if stopping:
                return step
            clock = time.time()  # checkpoints and validation are not the step's time
        return step


# ----------------------------------------------------------------------------------------------
# Slurm submission


def submission_command(args) -> list[str]:
    """This command less the submission's own options, plus --resume (a requeued job
    continues), run with srun (one task per process; Slurm gives each its SLURM_PROCID)."""
    argv, given = [], iter(sys.argv[1:])
    for a in given:
        if a == "--sbatch-arg":
            next(given, None)
        elif a not in ("--slurm", "--dry-run", "--resume") and not a.startswith("--sbatch-arg="):
            argv.append(a)
    log_dir = args.out.expanduser().resolve() / "slurm"
    me = ["srun", sys.executable, str(Path(__file__).resolve())] + argv + ["--resume"]
    return ["sbatch", "--parsable", "--job-name=diastereo-finetune", "--requeue",
            # USR1 three minutes before the time limit: save, requeue, resume.
            "--signal=USR1@180", f"--output={log_dir}/finetune-%j.log", *args.sbatch_arg,
            "--wrap", shlex.join(me)]


def submit(args) -> int:
    command = submission_command(args)
    if args.dry_run:
        print(shlex.join(command))
        return 0
    if shutil.which("sbatch") is None:
        raise RunError("sbatch not found: --slurm needs Slurm's client on PATH", status=4)
    (args.out / "slurm").mkdir(parents=True, exist_ok=True)
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RunError(f"sbatch failed: {result.stderr.strip()}", status=4)
    print(f"job {result.stdout.strip().split(';')[0]}")
    if not args.quiet:
        print(f"the job writes {args.out} (log in {args.out / 'slurm'}); run the same command "
              "to submit again after it ends", file=sys.stderr)
    return 0


# ----------------------------------------------------------------------------------------------


def prepare(args):
    """Every check that can fail on the user's input, before anything is written."""
    check_options(args)
    layout = support.process_layout()
    device_kind = choose_device(args.device)
    if args.precision == "auto":
        args.precision = "bf16" if device_kind == "cuda" else "fp32"
    if args.threads:
        torch.set_num_threads(args.threads)
    if not args.checkpoint.is_file():
        raise RunError(f"--checkpoint {args.checkpoint}: no such file", status=3)
    try:
        dataset = data.load_dataset(args.dataset, args.val_aois, args.exclude_aois,
                                    args.synchronic_only, args.seed)
    except data.DataError as e:
        raise RunError(str(e), status=3) from None
    check_crop_fits(dataset, args.crop)
    check_batch(args, dataset, layout["world"])
    return layout, device_kind, dataset


def train(args, layout, device_kind, dataset) -> int:
    run = args.out.expanduser().resolve()
    options = resolved_options(args, layout["world"])
    resume_step = existing_run(run, args)
    if resume_step is not None:
        check_resumable(run, options)
    start = support.weights_path(run, resume_step) if resume_step else args.checkpoint
    with monster_chatter(args.quiet):
        try:
            monster_module = export_monster.import_monster(args.monster_repo)
        except export_monster.ExportError as e:
            raise RunError(str(e), status=3) from None
        quiet_monster_warnings()
        model = build_model(args, monster_module, start)
    device = support.start_processes(layout, device_kind)
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    created = not run.exists()
    trainer = Trainer(args, model, dataset, device, layout, run)
    stop = StopRequest()
    try:
        if trainer.main_process:
            (run / "checkpoints").mkdir(parents=True, exist_ok=True)
            resumed = []
            if resume_step:
                resumed = json.loads((run / "config.json").read_text()).get("resumed", [])
                resumed.append({"step": resume_step,
                                "utc": datetime.now(timezone.utc).isoformat(timespec="seconds")})
            support.write_json(run / "config.json", run_config(
                args, options, dataset, export_monster.constructor_kind(monster_module),
                device_kind, resumed))
        if resume_step:
            trainer.resume(resume_step)
        counts = dataset.counts()
        trainer.say(f"{len(dataset.train)} training pairs ({counts['train']['synchronic']} "
                    f"synchronic, {counts['train']['diachronic']} diachronic), "
                    f"{len(dataset.val)} validation pairs ({', '.join(dataset.val_aois) or 'none'})"
                    f"; {layout['world']} process(es) on {device_kind}, {args.precision}; "
                    + (f"resuming after step {resume_step}" if resume_step else
                       f"starting from {args.checkpoint}"))
        last = trainer.train((resume_step or 0) + 1, stop)
    except BaseException:
        # A run that failed before its first checkpoint leaves no folder it created.
        if created and trainer.main_process and support.last_checkpoint(run) is None:
            shutil.rmtree(run, ignore_errors=True)
        raise
    if last < args.steps:
        why = f"signal {signal.Signals(stop.signal).name}" if stop.signal else "--stop-after"
        if stop.signal and trainer.main_process and support.requeue_this_job():
            trainer.say(f"stopped after step {last} ({why}); job requeued, it resumes there")
        else:
            trainer.say(f"stopped after step {last} ({why}); --resume continues")
        return 5
    trainer.say(f"done: {support.weights_path(run, last)}")
    return 0


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.slurm:
        check_options(args)
        prepare_light = data.load_dataset(args.dataset, args.val_aois, args.exclude_aois,
                                          args.synchronic_only, args.seed)
        check_crop_fits(prepare_light, args.crop)
        if not args.checkpoint.is_file():
            raise RunError(f"--checkpoint {args.checkpoint}: no such file", status=3)
        return submit(args)
    layout, device_kind, dataset = prepare(args)
    return train(args, layout, device_kind, dataset)


def out_of_memory(error: BaseException) -> bool:
    return isinstance(error, MemoryError) or "out of memory" in str(error)


if __name__ == "__main__":
    try:
        status = main()
    except RunError as e:
        print(f"error: {e}", file=sys.stderr)
        status = e.status
    except data.DataError as e:
        print(f"error: {e}", file=sys.stderr)
        status = 3
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        status = 5
    except (RuntimeError, MemoryError) as e:
        if not out_of_memory(e):
            raise
        print(f"error: out of memory ({str(e).splitlines()[0]}); lower --batch or --crop",
              file=sys.stderr)
        status = 4
    sys.exit(status)
