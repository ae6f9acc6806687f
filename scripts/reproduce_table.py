#!/usr/bin/env python3
"""The paper's table in one command (docs/reproduce.md): a DFC2019 Track-3 or IARPA folder,
a pair list (or --select N pairs per AOI and split drawn with pair-classify's rule), one or more
methods; one config per pair and method with the paper's protocol, every run, eval-mae on every
DSM and eval-table over all of them. Restartable: a pair whose report.json exists is not run
again.

  scripts/reproduce_table.py --dataset ROOT (--pairs PAIRS.csv | --select N [--seed S])
                             --method sgm [--method monster:MODEL.pt ...] --out DIR
                             [--layout dfc|iarpa] [--gt GT.tif] [-j N] [--threads T]
                             [--device auto] [--dataset-name NAME] [--slurm] [--bin DIR]
                             [--quiet]

PAIRS.csv: header aoi,split,left,right (left/right: image file names, or the DFC image number
NNN). Writes DIR/pairs.csv (the pairs used), DIR/runs/<method>/<split>/<AOI>/<L>-<R>/
{config.json, out/, report.json, run.log}, DIR/failures.csv, DIR/table.md and DIR/table.csv.
Exit 0 when every pair gave a report, 5 when some failed (counted in the table), 2 on usage
errors, 3 on bad input data. Executables from --bin, DIASTEREO_BIN, or the PATH.
"""
import argparse, concurrent.futures, csv, json, os, random, re, shutil, subprocess, sys

DFC_IMAGE = re.compile(r"^([A-Za-z]+_\d+)_(\d+)_RGB\.tif$")


class InputError(Exception):
    pass


def tool(args, name):
    for d in [args.bin, os.environ.get("DIASTEREO_BIN")]:
        if d and os.path.exists(os.path.join(d, name)):
            return os.path.join(d, name)
    path = shutil.which(name)
    if not path:
        raise InputError(f"{name} not found: give --bin DIR (the build's bin folder)")
    return path


def is_rpc_json(path):
    """The DFC2019 RPC JSON ({"rpc": ...}) or our RPC sidecar; not another sidecar of that name
    (synth-scene's view description), whose image then keeps its own RPC metadata."""
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and "rpc" in doc and doc.get("schema", "diastereo.rpc") == \
        "diastereo.rpc"


def discover(args):
    """{aoi: {"images": {name: (path, rpc or None)}, "gt": path}} of the dataset folder."""
    root = args.dataset
    if not os.path.isdir(root):
        raise InputError(f"{root}: no such dataset folder")
    aois = {}
    if args.layout == "dfc":
        for dirpath, _, files in sorted(os.walk(root)):
            for f in sorted(files):
                m = DFC_IMAGE.match(f)
                if not m:
                    continue
                rpc = os.path.join(dirpath, f[:-4] + ".json")
                a = aois.setdefault(m.group(1), {"images": {}, "gt": None})
                a["images"][f] = (os.path.join(dirpath, f), rpc if is_rpc_json(rpc) else None)
        for dirpath, _, files in os.walk(root):
            for aoi in aois:
                if aoi + "_DSM.tif" in files:
                    aois[aoi]["gt"] = os.path.join(dirpath, aoi + "_DSM.tif")
    else:  # iarpa: one AOI, the folder's images and the LiDAR DSM given with --gt
        if not args.gt:
            raise InputError("--layout iarpa needs --gt (the LiDAR DSM of the area)")
        name = os.path.basename(os.path.normpath(root))
        imgs = {f: (os.path.join(root, f), None) for f in sorted(os.listdir(root))
                if f.lower().endswith((".ntf", ".tif")) and os.path.join(root, f) != args.gt}
        aois[name] = {"images": imgs, "gt": args.gt}
    if not aois:
        raise InputError(f"{root}: no image named <AOI>_<NNN>_RGB.tif (the DFC2019 layout)")
    for aoi, a in aois.items():
        if not a["gt"]:
            raise InputError(f"{root}: no {aoi}_DSM.tif for AOI {aoi}")
    return aois


def image_name(aois, aoi, given):
    imgs = aois[aoi]["images"]
    if given in imgs:
        return given
    for name in imgs:  # the DFC image number
        m = DFC_IMAGE.match(name)
        if m and m.group(2) == given.zfill(3):
            return name
    raise InputError(f"pairs: AOI {aoi} has no image {given!r}")


def read_pairs(args, aois):
    pairs = []
    with open(args.pairs, newline="") as f:
        rows = list(csv.DictReader(f))
    for k, row in enumerate(rows, start=2):
        if not {"aoi", "split", "left", "right"} <= set(row):
            raise InputError(f"{args.pairs}: header must be aoi,split,left,right")
        aoi = row["aoi"].strip()
        if aoi not in aois:
            raise InputError(f"{args.pairs}:{k}: AOI {aoi!r} is not in {args.dataset}")
        pairs.append((aoi, row["split"].strip(), image_name(aois, aoi, row["left"].strip()),
                      image_name(aois, aoi, row["right"].strip())))
    return pairs


def select_pairs(args, aois):
    """pair-classify's labels per AOI, then N pairs per AOI and split, drawn with the seed."""
    rng = random.Random(args.seed)
    pairs = []
    os.makedirs(os.path.join(args.out, "labels"), exist_ok=True)
    for aoi in sorted(aois):
        labels = os.path.join(args.out, "labels", aoi + ".csv")
        if not os.path.exists(labels):
            paths = [p for p, _ in aois[aoi]["images"].values()]
            subprocess.run([tool(args, "pair-classify"), *paths, "-o", labels, "--quiet"],
                           check=True)
        with open(labels, newline="") as f:
            rows = list(csv.DictReader(f))
        for split in ("synchronic", "diachronic"):
            candidates = sorted((os.path.basename(r["left"]), os.path.basename(r["right"]))
                                for r in rows if r["label"] == split)
            chosen = rng.sample(candidates, min(args.select, len(candidates)))
            pairs += [(aoi, split, l, r) for l, r in sorted(chosen)]
    return pairs


def method_name(spec):
    return "sgm" if spec == "sgm" else "monster-" + os.path.splitext(os.path.basename(spec[8:]))[0]


def paper_config(args, aois, aoi, split, left, right, method, out):
    """The paper's protocol: 1024-px tiles, the 32-px border trim, max on the LiDAR grid."""
    def entry(name):
        path, rpc = aois[aoi]["images"][name]
        return {"image": os.path.abspath(path), "rpc": os.path.abspath(rpc)} if rpc else \
            {"image": os.path.abspath(path)}
    matcher = {"method": "sgm"}
    if method != "sgm":
        matcher = {"method": "monster", "model": os.path.abspath(method[8:]), "device": args.device}
    return {"images": [entry(left), entry(right)], "rectification": {"matcher": "sift"},
            "matcher": matcher, "tiles": {"size": 1024, "margin": 32},
            "triangulation": {"border_trim": 32},
            "dsm": {"like": os.path.abspath(aois[aoi]["gt"]), "aggregation": "max"},
            "output": os.path.abspath(os.path.join(out, "out"))}


def pair_id(left, right):
    def short(name):
        m = DFC_IMAGE.match(name)
        return m.group(2) if m else os.path.splitext(name)[0]
    return short(left) + "-" + short(right)


def run_pair(args, aois, job):
    aoi, split, left, right, method = job
    d = os.path.join(args.out, "runs", method_name(method), split, aoi, pair_id(left, right))
    report = os.path.join(d, "report.json")
    if os.path.exists(report):
        return job, "reused", None
    os.makedirs(d, exist_ok=True)
    cfg = os.path.join(d, "config.json")
    with open(cfg, "w") as f:
        json.dump(paper_config(args, aois, aoi, split, left, right, method, d), f, indent=1)
    if args.slurm:
        r = subprocess.run([os.path.join(os.path.dirname(__file__), "slurm", "submit.sh"), cfg],
                           capture_output=True, text=True)
        return job, "submitted" if r.returncode == 0 else "failed", r.stderr.strip()[-300:]
    with open(os.path.join(d, "run.log"), "w") as log:
        cmd = [tool(args, "diastereo"), "run", cfg, "--quiet"]
        if args.threads:
            cmd += ["--threads", str(args.threads)]
        code = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    return evaluate(args, aois, job, d, code)


def evaluate(args, aois, job, d, code):
    aoi, split, left, right, method = job
    dsm = os.path.join(d, "out", "dsm.tif")
    if code not in (0, 5) or not os.path.exists(dsm):
        return job, "failed", f"diastereo exit {code}, see {os.path.join(d, 'run.log')}"
    tmp = os.path.join(d, "report.json.partial.json")
    r = subprocess.run([tool(args, "eval-mae"), "--pred", dsm, "--gt", aois[aoi]["gt"], "-o", tmp,
                        "--method", method_name(method), "--split", split, "--aoi", aoi,
                        "--dataset", args.dataset_name,
                        "--pair", pair_id(left, right), "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        return job, "failed", r.stderr.strip()[-300:]
    os.replace(tmp, os.path.join(d, "report.json"))  # last: a report means the pair is done
    return job, "ok" if code == 0 else "ok (partial DSM)", None


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", required=True)
    p.add_argument("--layout", choices=["dfc", "iarpa"], default="dfc")
    p.add_argument("--gt", help="iarpa: the LiDAR DSM")
    p.add_argument("--dataset-name", help="the table's dataset label (default: DFC2019 or IARPA)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--pairs", help="CSV aoi,split,left,right")
    g.add_argument("--select", type=int, help="pairs per AOI and split, by pair-classify's rule")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--method", action="append", required=True,
                   help="sgm, or monster:MODEL.pt (repeatable)")
    p.add_argument("--out", required=True)
    p.add_argument("-j", type=int, default=1, help="runs at the same time")
    p.add_argument("--threads", type=int, default=0, help="threads per run (0: cores / j)")
    p.add_argument("--device", default="auto")
    p.add_argument("--slurm", action="store_true", help="submit through scripts/slurm/submit.sh "
                   "and stop; run the same command again when the jobs are done")
    p.add_argument("--bin")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args()
    for m in args.method:
        if m != "sgm" and not (m.startswith("monster:") and len(m) > 8):
            p.error(f"--method {m!r}: expected sgm or monster:MODEL.pt")
        if m.startswith("monster:") and not os.path.exists(m[8:]):
            p.error(f"--method {m!r}: no such model file")
    if args.j < 1:
        p.error("-j must be >= 1")
    args.dataset_name = args.dataset_name or ("DFC2019" if args.layout == "dfc" else "IARPA")
    if not args.threads:
        args.threads = max(1, (os.cpu_count() or 1) // args.j)
    try:
        aois = discover(args)
        os.makedirs(args.out, exist_ok=True)
        pairs = read_pairs(args, aois) if args.pairs else select_pairs(args, aois)
    except (InputError, OSError, subprocess.CalledProcessError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    with open(os.path.join(args.out, "pairs.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["aoi", "split", "left", "right"])
        w.writerows(pairs)
    jobs = [(*pair, m) for m in args.method for pair in pairs]
    failures, done = [], 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.j) as pool:
        for job, status, why in pool.map(lambda j: run_pair(args, aois, j), jobs):
            done += 1
            if not args.quiet:
                print(f"[{done}/{len(jobs)}] {method_name(job[4])} {job[1]} {job[0]} "
                      f"{pair_id(job[2], job[3])}: {status}" + (f" ({why})" if why else ""),
                      file=sys.stderr)
            if status == "failed":
                failures.append(job)
    with open(os.path.join(args.out, "failures.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["aoi", "method", "dataset", "split", "pair", "status", "raw"])
        for aoi, split, left, right, m in failures:
            w.writerow([aoi, method_name(m), args.dataset_name, split, pair_id(left, right),
                        "failed", ""])
    if args.slurm:
        print(f"submitted; run the same command again when the jobs are done", file=sys.stderr)
        return 0
    inputs = [os.path.join(args.out, "runs")] + ([os.path.join(args.out, "failures.csv")]
                                                  if failures else [])
    r = subprocess.run([tool(args, "eval-table"), *inputs, "--markdown",
                        os.path.join(args.out, "table.md"), "--csv",
                        os.path.join(args.out, "table.csv"), "--quiet"])
    if r.returncode != 0:
        return r.returncode
    if not args.quiet:  # the product: on stdout, where a script can take it
        print(open(os.path.join(args.out, "table.md")).read())
    return 5 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
