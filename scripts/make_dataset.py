#!/usr/bin/env python3
"""The fine-tuning set the paper trains MonSter on, from a DFC2019 Track-3 folder
(docs/reproduce.md, "Training set"): per AOI the paper's curation of pairs, each pair rectified
with the diachronic rectification (rpc-rectify --warp paper), its ground-truth disparity from
the LiDAR DSM (dsm-to-disparity), in MonSter's training layout, plus a manifest. Restartable:
pairs already in the layout are not recomputed.

  scripts/make_dataset.py --dataset ROOT --out DIR [--diachronic N] [--synchronic M]
                          [--synchronic-only] [--per-aoi AOI=N ...] [--seed S] [-j N]
                          [--slurm [--sbatch-arg ARG ...] [--dry-run]] [--bin DIR] [--quiet]

Curation (pair-classify --screen train, the paper's training rule): diachronic pairs are more
than 30 days apart in the season and have fewer than 40 SIFT matches; synchronic pairs are at
most 30 days apart (the paper: >= 40 matches). --diachronic N pairs per AOI (default 30, the
paper's OMA count; --per-aoi JAX_068=3 overrides one AOI), --synchronic M per AOI (default 5),
drawn with --seed; --synchronic-only drops the diachronic ones (the paper's ablation).
Writes DIR/L/, DIR/R/, DIR/disparity/, DIR/homography/ (names <LEFT>-<RIGHT>),
sinchronic_pairs.csv / diachronic_pairs.csv (as MonSter reads them), DIR/manifest.csv (aoi,
split, left, right, left_date, right_date, days, sift_matches, qa_valid_fraction,
qa_match_offset_px, status) and per pair DIR/work/<AOI>/<LEFT>-<RIGHT>/ (rect/, gt_disp.tif).

--slurm: the curation runs here, then one Slurm array task per pair (this script with
--pair-index, DIR/work/slurm/pair-<job>_<task>.log) and, after the whole array (afterany), a job
that reruns this command without --slurm: it reuses every finished pair and writes the manifest.
Prints "array ID" and "manifest ID". --sbatch-arg passes an option to both sbatch calls (e.g.
--sbatch-arg=--partition=cpu); --dry-run prints the sbatch commands instead of running them.
"""
import argparse, concurrent.futures, csv, fcntl, json, os, random, shlex, subprocess, sys
import threading

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from reproduce_table import DFC_IMAGE, InputError, discover, tool  # noqa: E402


def curate(args, aois):
    rng = random.Random(args.seed)
    pairs = []
    os.makedirs(os.path.join(args.out, "work", "labels"), exist_ok=True)
    for aoi in sorted(aois):
        labels = os.path.join(args.out, "work", "labels", aoi + ".csv")
        if not os.path.exists(labels):
            paths = [p for p, _ in aois[aoi]["images"].values()]
            subprocess.run([tool(args, "pair-classify"), *paths, "-o", labels, "--screen", "train",
                            "--quiet"], check=True)
        with open(labels, newline="") as f:
            rows = list(csv.DictReader(f))
        wanted = {"synchronic": args.synchronic,
                  "diachronic": 0 if args.synchronic_only else args.per_aoi.get(aoi, args.diachronic)}
        for split, n in wanted.items():
            # The training rule screens only the diachronic side; the paper's synchronic
            # training pairs also have >= 40 SIFT matches.
            candidates = sorted((r for r in rows if r["label"] == split and
                                 (split == "diachronic" or int(r["sift_matches"]) >= 40)),
                                key=lambda r: (r["left"], r["right"]))
            for r in sorted(rng.sample(candidates, min(n, len(candidates))),
                            key=lambda r: (r["left"], r["right"])):
                pairs.append({"aoi": aoi, "split": split, "left": os.path.basename(r["left"]),
                              "right": os.path.basename(r["right"]), "days": r["days"],
                              "sift_matches": r["sift_matches"]})
    return pairs


LAYOUT_LOCK = threading.Lock()  # dsm-to-disparity rewrites the shared pair CSVs, unlocked


class layout_lock:
    """The layout steps one at a time: across this process's threads, and across the processes
    of a Slurm array writing the same DIR (a POSIX lock on DIR/work/layout.lock)."""

    def __init__(self, out):
        self.path = os.path.join(out, "work", "layout.lock")

    def __enter__(self):
        LAYOUT_LOCK.acquire()
        self.file = open(self.path, "a")
        fcntl.lockf(self.file, fcntl.LOCK_EX)

    def __exit__(self, *exc):
        fcntl.lockf(self.file, fcntl.LOCK_UN)
        self.file.close()
        LAYOUT_LOCK.release()


def stem(name):
    return os.path.splitext(name)[0]


def make_pair(args, aois, pair):
    aoi, split = pair["aoi"], pair["split"]
    name = stem(pair["left"]) + "-" + stem(pair["right"])
    work = os.path.join(args.out, "work", aoi, name)
    done = os.path.join(args.out, "disparity", name + ".iio")
    record = os.path.join(work, "pair.json")
    if os.path.exists(done) and os.path.exists(record):
        return dict(pair, **json.load(open(record)), status="reused")
    os.makedirs(work, exist_ok=True)
    (lp, lrpc), (rp, rrpc) = aois[aoi]["images"][pair["left"]], aois[aoi]["images"][pair["right"]]
    cmd = [tool(args, "rpc-rectify"), lp, rp, "-o", os.path.join(work, "rect"), "--warp", "paper",
           "--quiet"]
    if lrpc:
        cmd += ["--left-rpc", lrpc]
    if rrpc:
        cmd += ["--right-rpc", rrpc]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return dict(pair, status="failed: rpc-rectify: " + r.stderr.strip()[-200:])
    cmd = [tool(args, "dsm-to-disparity"), os.path.join(work, "rect", "rect.json"),
           "--dsm", aois[aoi]["gt"], "-o", os.path.join(work, "gt_disp.tif"), "--format", "npy",
           "--npy-root", args.out, "--split", split, "--sift-matches", str(pair["sift_matches"]),
           "--quiet"]
    matches = os.path.join(work, "rect", "matches.json")
    if os.path.exists(matches):
        cmd += ["--matches", matches]  # QA (c): the sparse matches against the GT disparity
    with layout_lock(args.out):
        r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return dict(pair, status="failed: dsm-to-disparity: " + r.stderr.strip()[-200:])
    qa = json.load(open(os.path.join(work, "gt_disp.json"))).get("qa", {})
    extra = {"qa_valid_fraction": qa.get("valid_fraction"),
             "qa_match_offset_px": (qa.get("match_offset") or {}).get("median")}
    with open(record, "w") as f:
        json.dump(extra, f)
    return dict(pair, **extra, status="ok")


def submit(args, pairs):
    """One array task per pair, then the manifest job; the curation is deterministic (seeded,
    and the labels are cached in DIR/work/labels), so every task sees the same pair list."""
    if not pairs:
        print("error: the curation selected no pair: nothing to submit", file=sys.stderr)
        return 3
    logs = os.path.join(os.path.abspath(args.out), "work", "slurm")
    os.makedirs(logs, exist_ok=True)
    argv, given = [], iter(sys.argv[1:])
    for a in given:  # this command less the submission's own options
        if a == "--sbatch-arg":
            next(given, None)
        elif a not in ("--slurm", "--dry-run") and not a.startswith("--sbatch-arg="):
            argv.append(a)
    me = [sys.executable, os.path.abspath(__file__)] + argv
    base = ["sbatch", "--parsable", *args.sbatch_arg]
    array = base + ["--job-name=diastereo-dataset", f"--array=0-{len(pairs) - 1}",
                    f"--output={logs}/pair-%A_%a.log",
                    "--wrap", shlex.join(me) + " --pair-index $SLURM_ARRAY_TASK_ID"]
    manifest = base + ["--job-name=diastereo-dataset-manifest", f"--output={logs}/manifest-%j.log"]
    if args.dry_run:
        print(shlex.join(array), file=sys.stderr)
        print(shlex.join(manifest + ["--dependency=afterany:ARRAY", "--wrap", shlex.join(me)]),
              file=sys.stderr)
        return 0
    try:
        array_id = subprocess.run(array, capture_output=True, text=True,
                                  check=True).stdout.strip().split(";")[0]
        manifest_id = subprocess.run(manifest + [f"--dependency=afterany:{array_id}", "--wrap",
                                                 shlex.join(me)], capture_output=True, text=True,
                                     check=True).stdout.strip().split(";")[0]
    except FileNotFoundError:
        print("error: sbatch not found: --slurm needs Slurm's client on PATH (or drop --slurm "
              "and use -j)", file=sys.stderr)
        return 4
    except (OSError, subprocess.CalledProcessError) as e:
        detail = getattr(e, "stderr", "") or str(e)
        print(f"error: sbatch failed: {detail.strip()}", file=sys.stderr)
        return 4
    print(f"array {array_id}\nmanifest {manifest_id}")
    if not args.quiet:
        print(f"submitted {len(pairs)} pairs; the manifest job writes "
              f"{os.path.join(args.out, 'manifest.csv')} when they are done", file=sys.stderr)
    return 0


def dates(scene_images):
    """Acquisition dates from the images' TIFF metadata, through gdalinfo's JSON."""
    out = {}
    for name, (path, _) in scene_images.items():
        try:
            info = json.loads(subprocess.run(["gdalinfo", "-json", path], capture_output=True,
                                             text=True, check=True).stdout)
            out[name] = info.get("metadata", {}).get("", {}).get("TIFFTAG_DATETIME", "")
        except (OSError, subprocess.CalledProcessError, ValueError):
            out[name] = ""
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--diachronic", type=int, default=30)
    p.add_argument("--synchronic", type=int, default=5)
    p.add_argument("--synchronic-only", action="store_true")
    p.add_argument("--per-aoi", action="append", default=[], metavar="AOI=N")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-j", type=int, default=1)
    p.add_argument("--bin")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--slurm", action="store_true")
    p.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG")
    p.add_argument("--dry-run", action="store_true")
    p.add_argument("--pair-index", type=int, help=argparse.SUPPRESS)  # one Slurm array task
    args = p.parse_args()
    args.layout, args.gt = "dfc", None
    try:
        args.per_aoi = {k: int(v) for k, v in (s.split("=", 1) for s in args.per_aoi)}
    except ValueError:
        p.error("--per-aoi takes AOI=N, e.g. JAX_068=3")
    if args.j < 1 or args.diachronic < 0 or args.synchronic < 0:
        p.error("-j must be >= 1 and the counts >= 0")
    if args.bin:
        args.bin = os.path.abspath(args.bin)
    try:
        aois = discover(args)
        os.makedirs(args.out, exist_ok=True)
        pairs = curate(args, aois)
    except (InputError, OSError, subprocess.CalledProcessError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    if args.pair_index is not None:
        if not 0 <= args.pair_index < len(pairs):
            print(f"error: --pair-index {args.pair_index}: the curation gives {len(pairs)} pairs",
                  file=sys.stderr)
            return 2
        result = make_pair(args, aois, pairs[args.pair_index])
        print(f"{result['aoi']} {result['split']} {result['left']}-{result['right']}: "
              f"{result['status']}", file=sys.stderr)
        return 5 if result["status"].startswith("failed") else 0
    if args.slurm:
        return submit(args, pairs)
    # The rectifications run in parallel; the layout steps one at a time (LAYOUT_LOCK).
    results, done = [], 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.j) as pool:
        for result in pool.map(lambda pr: make_pair(args, aois, pr), pairs):
            done += 1
            results.append(result)
            if not args.quiet:
                print(f"[{done}/{len(pairs)}] {result['aoi']} {result['split']} "
                      f"{result['left']}-{result['right']}: {result['status']}", file=sys.stderr)
    when = {aoi: dates(a["images"]) for aoi, a in aois.items()}
    fields = ["aoi", "split", "left", "right", "left_date", "right_date", "days", "sift_matches",
              "qa_valid_fraction", "qa_match_offset_px", "status"]
    tmp = os.path.join(args.out, "manifest.csv.partial")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in results:
            w.writerow(dict(r, left_date=when[r["aoi"]].get(r["left"], ""),
                            right_date=when[r["aoi"]].get(r["right"], "")))
    os.replace(tmp, os.path.join(args.out, "manifest.csv"))
    failed = sum(r["status"].startswith("failed") for r in results)
    return 5 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
