"""The training data of scripts/finetune_monster.py: the pairs of a make_dataset.py folder, their
train / validation split, the released augmentation and the order the samples are drawn in.

Layout read (docs/reproduce.md, "The training set"; docs/design/monster-contract.md §5.1):
ROOT/L/, ROOT/R/, ROOT/disparity/ hold `<LEFT>-<RIGHT>.iio` (NPY v1.0 float32, images H×W×3 in
[0, 255], disparity H×W×1 in px, NaN = no GT); ROOT/sinchronic_pairs.csv and
ROOT/diachronic_pairs.csv name the pairs (`left_image,right_image[,num_sift_matches]`, the
source `.tif` names) and so give each pair its split.

Every random draw of a sample comes from its own generator, seeded by (seed, step, slot): the
samples of a step do not depend on what ran before, on the number of DataLoader workers, or on
a restart, which is what makes `--resume` bit-identical.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torchvision.transforms.functional as TF

PAIR_LISTS = {"synchronic": "sinchronic_pairs.csv",  # make_dataset.py's (and MonSter's) names
              "diachronic": "diachronic_pairs.csv"}
DFC_STEM = re.compile(r"^(?P<aoi>.+)_\d+_RGB$")  # <AOI>_<NNN>_RGB, the DFC2019 image names


class DataError(Exception):
    """A dataset that cannot be trained on: one `error:` line, exit status 3."""


@dataclass
class Pair:
    name: str    # <LEFT>-<RIGHT>, the file stem in L/, R/, disparity/
    split: str   # synchronic | diachronic
    aoi: str
    shape: tuple[int, int] = (0, 0)  # H, W of the rectified canvas


@dataclass
class Dataset:
    root: Path
    train: list[Pair] = field(default_factory=list)
    val: list[Pair] = field(default_factory=list)
    val_aois: list[str] = field(default_factory=list)

    def counts(self) -> dict:
        def by_split(pairs):
            return {s: sum(p.split == s for p in pairs) for s in PAIR_LISTS}
        return {"train": by_split(self.train), "val": by_split(self.val),
                "train_aois": sorted({p.aoi for p in self.train}), "val_aois": self.val_aois}


# ----------------------------------------------------------------------------------------------
# Reading the layout


def aoi_of(left_stem: str) -> str:
    """The AOI of a DFC image name; other names fall back to the paper's rule, the first 7
    characters (docs/design/monster-contract.md §5.1)."""
    match = DFC_STEM.match(left_stem)
    return match.group("aoi") if match else left_stem[:7]


def npy_shape(path: Path) -> tuple[int, ...]:
    """The array shape from the NPY header, without reading the data."""
    try:
        return tuple(np.load(path, mmap_mode="r").shape)
    except (OSError, ValueError) as e:
        raise DataError(f"{path}: not an NPY array ({e})") from None


def read_pair_list(root: Path, split: str) -> list[Pair]:
    path = root / PAIR_LISTS[split]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    pairs = []
    for row in rows:
        try:
            left, right = Path(row["left_image"]).stem, Path(row["right_image"]).stem
        except KeyError:
            raise DataError(f"{path}: expected the columns left_image,right_image") from None
        pairs.append(Pair(f"{left}-{right}", split, aoi_of(left)))
    return pairs


def check_pair_files(root: Path, pair: Pair) -> None:
    files = {d: root / d / f"{pair.name}.iio" for d in ("L", "R", "disparity")}
    for path in files.values():
        if not path.is_file():
            raise DataError(f"{path} missing: {pair.name} is listed in "
                            f"{PAIR_LISTS[pair.split]} but not in the layout")
    left, right, disparity = (npy_shape(p) for p in files.values())
    if len(left) != 3 or left[2] != 3 or right != left:
        raise DataError(f"{pair.name}: L/R must be two H×W×3 arrays of one shape, got {left} and "
                        f"{right}")
    if disparity[:2] != left[:2] or (len(disparity) == 3 and disparity[2] != 1):
        raise DataError(f"{pair.name}: disparity {disparity} does not fit the images {left}")
    pair.shape = left[:2]


def read_aoi_names(values: list[str]) -> list[str]:
    """AOI names given on the command line, or files of one AOI per line (the paper's
    train_aois.csv / val_aois.csv)."""
    names = []
    for value in values:
        if os.path.isfile(value):
            names += [line.strip() for line in open(value) if line.strip()]
        else:
            names.append(value)
    return names


def held_out_aois(aois: list[str], seed: int) -> list[str]:
    """The default validation AOIs: 5 % of them (the paper's share), at least one when there are
    two or more, drawn with the run's seed."""
    if len(aois) < 2:
        return []
    count = max(1, round(0.05 * len(aois)))
    return sorted(np.random.default_rng(seed).choice(sorted(aois), count, replace=False).tolist())


def load_dataset(root: Path, val_aois: list[str] | None, exclude_aois: list[str],
                 synchronic_only: bool, seed: int) -> Dataset:
    root = root.expanduser().resolve()
    if not root.is_dir():
        raise DataError(f"--dataset {root}: no such folder")
    lists = [s for s, name in PAIR_LISTS.items() if (root / name).is_file()]
    if not lists:
        raise DataError(f"--dataset {root}: neither {PAIR_LISTS['synchronic']} nor "
                        f"{PAIR_LISTS['diachronic']} there (a folder written by "
                        "scripts/make_dataset.py holds them)")
    pairs = [p for split in lists for p in read_pair_list(root, split)]
    excluded = set(read_aoi_names(exclude_aois))
    pairs = [p for p in pairs if p.aoi not in excluded]
    if not pairs:
        raise DataError(f"--dataset {root}: its pair lists name no pair"
                        + (" outside --exclude-aois" if excluded else ""))
    for pair in pairs:
        check_pair_files(root, pair)
    aois = sorted({p.aoi for p in pairs})
    if val_aois is None:
        chosen = held_out_aois(aois, seed)
    else:
        chosen = [] if val_aois == ["none"] else read_aoi_names(val_aois)
        unknown = sorted(set(chosen) - set(aois))
        if unknown:
            raise DataError(f"--val-aois {', '.join(unknown)}: no such AOI in {root} "
                            f"(it has {', '.join(aois)})")
    train = [p for p in pairs if p.aoi not in chosen]
    if synchronic_only:  # the paper's ablation; validation keeps both splits
        train = [p for p in train if p.split == "synchronic"]
    if not train:
        raise DataError(f"--dataset {root}: no training pair left after holding out "
                        f"{', '.join(chosen)} for validation"
                        + (" and dropping the diachronic pairs" if synchronic_only else ""))
    return Dataset(root, train, [p for p in pairs if p.aoi in chosen], chosen)


# ----------------------------------------------------------------------------------------------
# Reading one pair


class PairReader:
    """Memory-mapped arrays and the normalisation of the paper's loader: an image is divided by
    255 when its minimum is 0 and its maximum 255, else stretched min–max to [0, 1]
    (docs/design/monster-contract.md §5.2). The extrema need the whole image once; they are
    cached per pair."""

    def __init__(self, root: Path):
        self.root = root
        self.extrema: dict[tuple[str, str], tuple[float, float]] = {}

    def arrays(self, pair: Pair):
        load = lambda d: np.load(self.root / d / f"{pair.name}.iio", mmap_mode="r")  # noqa: E731
        return load("L"), load("R"), load("disparity")

    def normaliser(self, pair: Pair, side: str, image) -> tuple[float, float]:
        """(offset, scale) so that (image - offset) * scale is the paper's [0, 1] image."""
        key = (pair.name, side)
        if key not in self.extrema:
            self.extrema[key] = (float(np.min(image)), float(np.max(image)))
        low, high = self.extrema[key]
        if low == 0 and high == 255:
            return 0.0, 1 / 255
        return (low, 1 / (high - low)) if high - low > 1e-5 else (0.0, 1.0)


# ----------------------------------------------------------------------------------------------
# Resampling a window of a scaled image (what resizing the whole image bilinearly and then
# cropping gives, computed on the crop alone)


def source_taps(start: int, count: int, size: int, scaled: int):
    """Rows (or columns) [start, start + count) of an image resized from `size` to `scaled`
    pixels, as torch's bilinear interpolation with align_corners=False maps them: the two source
    indices and the weight of the second. Positions past the scaled image are reflected back
    into it (the released crop reflect-pads a scaled image smaller than the crop); `inside`
    says which were not."""
    out = np.arange(start, start + count)
    inside = out < scaled
    if scaled > 1:  # reflection without repeating the edge pixel, as torch's "reflect" pad
        period = 2 * (scaled - 1)
        out = out % period
        out = np.where(out < scaled, out, period - out)
    else:
        out = np.zeros_like(out)
    position = np.maximum((out + 0.5) * (size / scaled) - 0.5, 0.0)
    low = np.minimum(np.floor(position).astype(np.int64), size - 1)
    high = np.minimum(low + 1, size - 1)
    return low, high, (position - low).astype(np.float32), inside


def resample_window(array, rows, cols) -> np.ndarray:
    """Separable bilinear resampling of an H×W×C array at the taps of `source_taps`."""
    (r0, r1, wr, _), (c0, c1, wc, _) = rows, cols
    needed = np.unique(np.concatenate([r0, r1]))
    block = np.asarray(array[needed], dtype=np.float32)  # only the rows the window reads
    index = {v: i for i, v in enumerate(needed)}
    top = block[[index[v] for v in r0]]
    bottom = block[[index[v] for v in r1]]
    vertical = top + (bottom - top) * wr[:, None, None]
    left, right = vertical[:, c0], vertical[:, c1]
    return left + (right - left) * wc[None, :, None]


# ----------------------------------------------------------------------------------------------
# The released augmentation (docs/design/monster-contract.md §5.3, the paper's
# training_configs/train_dfc.yaml): scale and stretch, random crop, colour jitter (asymmetric
# with probability 0.2), eraser on the right image; no flips, gamma off.


@dataclass
class Augmentation:
    enabled: bool = True
    min_scale: float = -0.2
    max_scale: float = 0.4
    stretch_prob: float = 0.8
    max_stretch: float = 0.2
    brightness: float = 0.4
    contrast: float = 0.4
    saturation: tuple[float, float] = (0.0, 1.4)
    hue: float = 0.159
    asymmetric_prob: float = 0.2
    eraser_prob: float = 0.5


def draw_scales(rng: np.random.Generator, aug: Augmentation) -> tuple[float, float]:
    if not aug.enabled:
        return 1.0, 1.0
    scale = 2 ** rng.uniform(aug.min_scale, aug.max_scale)
    if rng.random() < aug.stretch_prob:
        return (scale * 2 ** rng.uniform(-aug.max_stretch, aug.max_stretch),
                scale * 2 ** rng.uniform(-aug.max_stretch, aug.max_stretch))
    return scale, scale


def draw_jitter(rng: np.random.Generator, aug: Augmentation) -> dict:
    """One draw of ColorJitter's four factors and the order it applies them in."""
    return {"order": rng.permutation(4).tolist(),
            "brightness": rng.uniform(1 - aug.brightness, 1 + aug.brightness),
            "contrast": rng.uniform(1 - aug.contrast, 1 + aug.contrast),
            "saturation": rng.uniform(*aug.saturation),
            "hue": rng.uniform(-aug.hue, aug.hue)}


def apply_jitter(image: torch.Tensor, jitter: dict) -> torch.Tensor:
    ops = [lambda x: TF.adjust_brightness(x, jitter["brightness"]),
           lambda x: TF.adjust_contrast(x, jitter["contrast"]),
           lambda x: TF.adjust_saturation(x, jitter["saturation"]),
           lambda x: TF.adjust_hue(x, jitter["hue"])]
    for i in jitter["order"]:
        image = ops[i](image)
    return image.clamp(0, 1)


def photometric(left: torch.Tensor, right: torch.Tensor, rng, aug: Augmentation):
    if rng.random() < aug.asymmetric_prob:
        return apply_jitter(left, draw_jitter(rng, aug)), apply_jitter(right, draw_jitter(rng, aug))
    jitter = draw_jitter(rng, aug)
    return apply_jitter(left, jitter), apply_jitter(right, jitter)


def erase(image: torch.Tensor, rng, aug: Augmentation) -> torch.Tensor:
    """1 to 3 rectangles of 50–100 px filled with the image's mean colour (taken before)."""
    if rng.random() >= aug.eraser_prob:
        return image
    _, h, w = image.shape
    mean = image.mean(dim=(1, 2), keepdim=True)
    for _ in range(int(rng.integers(1, 4))):
        x0, y0 = int(rng.integers(0, w + 1)), int(rng.integers(0, h + 1))
        dx, dy = int(rng.integers(50, 101)), int(rng.integers(50, 101))
        image[:, y0:min(h, y0 + dy), x0:min(w, x0 + dx)] = mean
    return image


def scaled_disparity(disparity, rows, cols, scale_x: float) -> np.ndarray:
    """The GT resampled like the images, in scaled px. Unlike the released code, which
    interpolates the NaN→0 map and so blends zeros into the pixels next to every hole, a pixel
    is kept only when all four source pixels have a GT; pixels outside the scaled image
    (the reflect padding) have none."""
    d = np.asarray(disparity[:, :, :1] if disparity.ndim == 3 else disparity[:, :, None])
    known = np.isfinite(d)
    values = resample_window(np.where(known, d, 0).astype(np.float32), rows, cols)[..., 0]
    support = resample_window(known.astype(np.float32), rows, cols)[..., 0]
    out = np.where(support > 1 - 1e-4, values * scale_x, 0.0).astype(np.float32)
    out[~rows[3], :] = 0
    out[:, ~cols[3]] = 0
    return out


def make_sample(reader: PairReader, pair: Pair, crop: tuple[int, int], seed_words,
                aug: Augmentation) -> dict:
    """One training sample: a crop of the (scaled) pair and its GT, images in [0, 255]."""
    rng = np.random.default_rng(np.random.SeedSequence(seed_words))
    left_a, right_a, disp_a = reader.arrays(pair)
    h, w = pair.shape
    th, tw = crop
    sx, sy = draw_scales(rng, aug)
    nh, nw = (int(h * sy), int(w * sx)) if aug.enabled else (h, w)
    if aug.enabled:
        i = int(rng.integers(0, max(nh, th) - th + 1))
        j = int(rng.integers(0, max(nw, tw) - tw + 1))
    else:  # no augmentation: the centre crop
        i, j = (h - th) // 2, (w - tw) // 2
    rows, cols = source_taps(i, th, h, nh), source_taps(j, tw, w, nw)
    images = []
    for side, array in (("L", left_a), ("R", right_a)):
        offset, scale = reader.normaliser(pair, side, array)
        window = (resample_window(array, rows, cols) - offset) * scale
        images.append(torch.from_numpy(np.ascontiguousarray(window.transpose(2, 0, 1))))
    left, right = images
    if aug.enabled:
        left, right = photometric(left, right, rng, aug)
        right = erase(right, rng, aug)
    disparity = scaled_disparity(disp_a, rows, cols, nw / w)
    return {"left": left * 255.0, "right": right * 255.0,
            "disparity": torch.from_numpy(disparity)[None],
            "diachronic": torch.tensor(pair.split == "diachronic")}


def centre_window(pair_shape, crop) -> tuple[int, int, int, int]:
    """Top, left, height, width of the validation crop: the centre crop of `crop`, or the whole
    canvas along a side shorter than it (docs/design/monster-contract.md §5.2)."""
    (h, w), (ch, cw) = pair_shape, crop
    th, tw = min(h, ch), min(w, cw)
    return (h - th) // 2, (w - tw) // 2, th, tw


def validation_sample(reader: PairReader, pair: Pair, crop) -> dict:
    """The centre crop at scale 1, replicate-padded to a multiple of 32 (MonSter's 1/32 maps);
    `window` says where the crop lies in the padded tensors."""
    top, left0, th, tw = centre_window(pair.shape, crop)
    left_a, right_a, disp_a = reader.arrays(pair)
    images = []
    for side, array in (("L", left_a), ("R", right_a)):
        offset, scale = reader.normaliser(pair, side, array)
        window = (np.asarray(array[top:top + th, left0:left0 + tw], np.float32) - offset) * scale
        images.append(torch.from_numpy(np.ascontiguousarray(window.transpose(2, 0, 1))) * 255.0)
    ph, pw = math.ceil(th / 32) * 32, math.ceil(tw / 32) * 32
    pad = ((pw - tw) // 2, pw - tw - (pw - tw) // 2, (ph - th) // 2, ph - th - (ph - th) // 2)
    padded = [torch.nn.functional.pad(x[None], pad, mode="replicate") for x in images]
    gt = np.asarray(disp_a[top:top + th, left0:left0 + tw], np.float32).reshape(th, tw)
    return {"left": padded[0], "right": padded[1], "gt": torch.from_numpy(gt),
            "window": (pad[2], pad[0], th, tw)}


# ----------------------------------------------------------------------------------------------
# The order of the samples


def epoch_order(seed: int, epoch: int, count: int) -> np.ndarray:
    """The shuffled pair indices of one epoch (a function of the seed and the epoch alone)."""
    return np.random.default_rng(np.random.SeedSequence([seed, 1, epoch])).permutation(count)


def step_pairs(seed: int, step: int, count: int, batch: int) -> tuple[np.ndarray, int]:
    """The pair indices of the global batch of `step` (1-based): epochs of `count // batch`
    batches (the last partial batch dropped, as the released loader does), and the epoch."""
    per_epoch = count // batch
    epoch, position = divmod(step - 1, per_epoch)
    order = epoch_order(seed, epoch, count)
    return order[position * batch:(position + 1) * batch], epoch


class StepBatches(torch.utils.data.Sampler):
    """Yields, for each step from `first` to `last`, this rank's share of the global batch as
    (pair index, seed words) keys. With `repeat_first`, every step gets the first step's keys
    (the overfit mode: one batch, the same crops every step)."""

    def __init__(self, seed, count, batch, first, last, rank, world, repeat_first=False):
        self.seed, self.count, self.batch = seed, count, batch
        self.first, self.last, self.rank, self.world = first, last, rank, world
        self.repeat_first = repeat_first

    def __len__(self):
        return max(0, self.last - self.first + 1)

    def keys(self, step: int) -> list:
        drawn = 1 if self.repeat_first else step
        pairs, _ = step_pairs(self.seed, drawn, self.count, self.batch)
        slots = range(self.rank, self.batch, self.world)
        return [(int(pairs[s]), (self.seed, 2, drawn, s)) for s in slots]

    def __iter__(self):
        for step in range(self.first, self.last + 1):
            yield self.keys(step)


class TrainingSamples(torch.utils.data.Dataset):
    def __init__(self, dataset: Dataset, crop, aug: Augmentation):
        self.pairs, self.crop, self.aug = dataset.train, crop, aug
        self.reader = PairReader(dataset.root)

    def __len__(self):
        return len(self.pairs)

    def __getitem__(self, key):
        index, seed_words = key
        return make_sample(self.reader, self.pairs[index], self.crop, seed_words, self.aug)
