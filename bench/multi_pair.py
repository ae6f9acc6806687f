#!/usr/bin/env python3
"""Helpers of bench/multi_pair.sh: render the biased stack, run one variant, print the table."""
import json, os, statistics, subprocess, sys, time

# Per-view RPC biases in pixels (x, y); view 1 is the unbiased reference.
BIASES = [(0, 0), (0.6, -0.4), (-0.5, 0.5), (0.3, 0.7), (-0.7, -0.3), (0.4, 0.4)]


def sh(*args):
    subprocess.run([str(a) for a in args], check=True)


def scene(bin_dir, seed, views, out):
    plain = out + "_plain"
    sh(f"{bin_dir}/synth-scene", "--preset", "multidate", "--views", views, "--seed", seed,
       "-o", plain, "--quiet")
    spec = json.load(open(f"{plain}/scene.json"))["params"]
    for view, (bx, by) in zip(spec["views"], BIASES):
        view["rpc_bias_x_px"], view["rpc_bias_y_px"] = bx, by
    json.dump(spec, open(out + "_spec.json", "w"), indent=1)
    sh(f"{bin_dir}/synth-scene", "--scene", out + "_spec.json", "-o", out, "--quiet")


def config(scene_dir, out, pairs, dsm=None, bundle=False):
    views = sorted(f for f in os.listdir(scene_dir) if f.startswith("view_") and f.endswith(".tif"))
    c = {"images": [os.path.join(scene_dir, v) for v in views], "pairs": pairs,
         "dsm": dict({"like": os.path.join(scene_dir, "gt_dsm.tif")}, **(dsm or {})),
         "output": out}
    if bundle:
        c["bundle_adjust"] = True
    return c


def run_one(bin_dir, scene_dir, cfg, out):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "config.json")
    json.dump(cfg, open(path, "w"), indent=1)
    start = time.monotonic()
    rc = subprocess.run([f"{bin_dir}/diastereo", "run", path, "--quiet", "--force"]).returncode
    seconds = time.monotonic() - start
    dsm = os.path.join(cfg["output"], "dsm.tif")
    if os.path.exists(dsm):
        sh(f"{bin_dir}/eval-mae", "-q", "--pred", dsm, "--gt", os.path.join(scene_dir, "gt_dsm.tif"),
           "-o", os.path.join(out, "report.json"))
    json.dump({"rc": rc, "seconds": seconds}, open(os.path.join(out, "time.json"), "w"))


def run(bin_dir, scene_dir, variant, out):
    if os.path.exists(os.path.join(out, "time.json")):
        return
    if variant == "pairs":
        n = len([f for f in os.listdir(scene_dir) if f.startswith("view_") and f.endswith(".tif")])
        for i in range(n):
            for j in range(i + 1, n):
                sub = os.path.join(out, f"{i}{j}")
                run_one(bin_dir, scene_dir, config(scene_dir, sub + "/out", [[i, j]]), sub)
        json.dump({"rc": 0}, open(os.path.join(out, "time.json"), "w"))
        return
    dsm = {"register_heights": variant != "none"}
    run_one(bin_dir, scene_dir, config(scene_dir, out + "/out", "all", dsm, variant == "ba+register"),
            out)


def masked_mae(pred, mask, gt):
    """MAE of `pred` on the cells where `mask` has data (eval-mae on a masked copy)."""
    from osgeo import gdal
    import numpy as np
    a = gdal.Open(pred).ReadAsArray().astype("float32")
    a[~np.isfinite(gdal.Open(mask).ReadAsArray())] = np.nan
    src = gdal.Open(pred)
    tmp = pred + ".masked.tif"
    out = gdal.GetDriverByName("GTiff").CreateCopy(tmp, src)
    out.GetRasterBand(1).WriteArray(a)
    out = None
    bin_dir = os.environ["MULTI_PAIR_BIN"]
    subprocess.run([f"{bin_dir}/eval-mae", "-q", "--pred", tmp, "--gt", gt, "-o", tmp + ".json"],
                   check=True)
    return json.load(open(tmp + ".json"))["mae"]["raw"]


def table(work, seeds):
    print("| seed | variant | pairs agree: median \\|median Δh\\| (m) | largest (m) | "
          "fused MAE (m) | MAE on best pair's cells (m) | best pair MAE (m) | time (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in seeds:
        pairs_dir = os.path.join(work, f"{seed}_pairs")
        best, best_dsm = None, None
        for sub in sorted(os.listdir(pairs_dir)):
            rep = os.path.join(pairs_dir, sub, "report.json")
            if os.path.isdir(os.path.join(pairs_dir, sub)) and os.path.exists(rep):
                mae = json.load(open(rep))["mae"]["raw"]
                if best is None or mae < best:
                    best, best_dsm = mae, os.path.join(pairs_dir, sub, "out", "dsm.tif")
        scene_dir = [d for d in os.listdir(work) if d.startswith(f"scene_{seed}_") and
                     not d.endswith(("_plain", ".json"))][0]
        gt = os.path.join(work, scene_dir, "gt_dsm.tif")
        for variant in ["none", "register", "ba+register"]:
            d = os.path.join(work, f"{seed}_{variant}")
            runj = json.load(open(os.path.join(d, "out", "run.json")))
            agree = [abs(a["median_m"]) for a in runj["pair_agreement"]["agreement_before"]]
            mae = json.load(open(os.path.join(d, "report.json")))["mae"]["raw"]
            on_best = masked_mae(os.path.join(d, "out", "dsm.tif"), best_dsm, gt)
            secs = json.load(open(os.path.join(d, "time.json")))["seconds"]
            print(f"| {seed} | {variant} | {statistics.median(agree):.3f} | {max(agree):.3f} | "
                  f"{mae:.3f} | {on_best:.3f} | {best:.3f} | {secs:.1f} |")


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "scene":
        scene(*args)
    elif cmd == "run":
        run(*args)
    elif cmd == "table":
        table(args[0], args[1:])
