#!/usr/bin/env bash
# scripts/reproduce_table.py end to end on a synthetic dataset in the DFC2019 layout: 2 AOIs of
# synth-scene --layout dfc --preset multidate, per AOI the 2 pairs closest in season
# ("synchronic") and the 2 farthest ("diachronic"), methods sgm and a tiny TorchScript block
# matcher (a stand-in that outputs disparity 0: its tiles fail their checks, which the table
# must count). Checks: every pair has its report, the table's numbers are the medians / mean ± std of
# those reports, a rerun reuses every pair, a failed pair is counted, bad arguments exit 2.
#   tests/e2e/reproduce_test.sh BIN_DIR SOURCE_DIR
set -euo pipefail
bin="$(cd "${1:?usage: reproduce_test.sh BIN_DIR SOURCE_DIR}" && pwd)"
src="$(cd "${2:?usage: reproduce_test.sh BIN_DIR SOURCE_DIR}" && pwd)"
py=/usr/bin/python3
work="$(mktemp -d /tmp/diastereo-reproduce.XXXXXX)"
trap 'rm -rf "$work"' EXIT
for a in SYN_101:1 SYN_102:2; do
  "$bin/synth-scene" --preset multidate --views 4 --layout dfc --aoi "${a%%:*}" --seed "${a##*:}" \
    -o "$work/data/${a%%:*}" --quiet
done
# The pairs, labelled by their season distance (the test's own choice, written as a user would).
"$py" - "$work" <<'PY'
import csv, itertools, json, os, sys
work = sys.argv[1]
rows = []
for aoi in ("SYN_101", "SYN_102"):
    views = json.load(open(f"{work}/data/{aoi}/scene.json"))["params"]["views"]
    def day(v):
        import datetime
        d = datetime.date.fromisoformat(v["datetime_utc"][:10]).replace(year=2001)
        return d.timetuple().tm_yday
    pairs = sorted(itertools.combinations(range(len(views)), 2),
                   key=lambda p: min(abs(day(views[p[0]]) - day(views[p[1]])),
                                     365 - abs(day(views[p[0]]) - day(views[p[1]]))))
    for split, chosen in (("synchronic", pairs[:2]), ("diachronic", pairs[-2:])):
        rows += [(aoi, split, f"{i + 1:03d}", f"{j + 1:03d}") for i, j in chosen]
with open(f"{work}/pairs.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["aoi", "split", "left", "right"])
    w.writerows(rows)
PY
have_torch=0
if "$py" -c "import torch" 2> /dev/null; then
  have_torch=1
  # torch.jit.script reads the module's source: from a file, not from stdin.
  cat > "$work/make_block.py" <<'PY'
import sys, torch
class Flat(torch.nn.Module):  # a stand-in network: disparity 0 everywhere, instantly
    def forward(self, image1, image2):
        return torch.zeros_like(image1[:, 0:1])
meta = ('{"version": 1, "architecture": "monster", "output": "disparity", "iterations": 32, '
        '"max_disp": 1024, "channels": 3, "value_range": [0, 255], "device": "cpu"}')
torch.jit.save(torch.jit.script(Flat()), sys.argv[1], _extra_files={"diastereo.json": meta})
PY
  "$py" "$work/make_block.py" "$work/block.pt"
fi
methods=(--method sgm)
[ $have_torch = 1 ] && methods+=(--method "monster:$work/block.pt")
run() { "$py" "$src/scripts/reproduce_table.py" --dataset "$work/data" --pairs "$work/pairs.csv" \
          "${methods[@]}" --out "$work/out" --bin "$bin" -j 2 --threads 1 --device cpu \
          --dataset-name synthetic "$@"; }
rc=0; run --quiet || rc=$?
[ $rc = 0 ] || [ $rc = 5 ] || { echo "FAIL: reproduce_table.py exit $rc"; exit 1; }
# The table against the reports: per method/split/AOI the median, then mean ± std over AOIs.
"$py" - "$work/out" $have_torch <<'PY'
import csv, glob, json, statistics, sys
out, have_torch = sys.argv[1], sys.argv[2] == "1"
reports = [json.load(open(p)) for p in glob.glob(f"{out}/runs/**/report.json", recursive=True)]
failed = list(csv.DictReader(open(f"{out}/failures.csv")))
expected = 8 * (2 if have_torch else 1)
assert len(reports) + len(failed) == expected, (len(reports), len(failed), expected)
assert sum(r["labels"]["method"] == "sgm" for r in reports) == 8, "every sgm pair has a report"
cells = {}
for r in reports:
    l = r["labels"]
    cells.setdefault((l["method"], l["split"]), {}).setdefault(l["aoi"], []).append(
        r["variants"]["raw"]["mae"])
rows = {row["method"]: row for row in csv.DictReader(open(f"{out}/table.csv"))
        if row["variant"] == "raw"}
checked = 0
for (method, split), aois in cells.items():
    medians = [statistics.median(v) for v in aois.values()]
    row = rows[method]
    mean, std = float(row[f"synthetic {split} mean"]), float(row[f"synthetic {split} std"])
    assert abs(mean - statistics.fmean(medians)) < 1e-6, (method, split, mean, medians)
    assert abs(std - statistics.pstdev(medians)) < 1e-6, (method, split, std, medians)
    used = int(row[f"synthetic {split} pairs_used"])
    assert used == sum(len(v) for v in aois.values()), (method, split, used)
    checked += 1
for method in {f["method"] for f in failed}:
    excluded = sum(int(rows[method][f"synthetic {s} pairs_excluded"] or 0)
                   for s in ("synchronic", "diachronic") if f"synthetic {s} pairs_excluded" in rows[method])
    assert excluded == sum(f["method"] == method for f in failed), (method, excluded)
assert checked >= 2, checked
print(f"table: {checked} cells match the {len(reports)} reports ({len(failed)} failed pairs)")
PY
# A rerun reuses every pair; the table is written again.
run 2> "$work/rerun.log" || true
grep -q "reused" "$work/rerun.log" || { echo "FAIL: rerun did not reuse"; cat "$work/rerun.log"; exit 1; }
if grep -E ": (ok|failed)" "$work/rerun.log" | grep -v failed | grep -q ": ok"; then
  echo "FAIL: the rerun recomputed a pair"; exit 1
fi
# Usage errors: exit 2.
set +e
"$py" "$src/scripts/reproduce_table.py" --dataset "$work/data" --pairs "$work/pairs.csv" \
  --method banana --out "$work/x" 2> /dev/null; [ $? = 2 ] || { echo "FAIL: bad method"; exit 1; }
"$py" "$src/scripts/reproduce_table.py" --dataset "$work/nowhere" --pairs "$work/pairs.csv" \
  --method sgm --out "$work/x" --bin "$bin" 2> "$work/err.txt"; [ $? = 3 ] || { echo "FAIL: no dataset"; exit 1; }
grep -q "no such dataset folder" "$work/err.txt" || { echo "FAIL: message"; cat "$work/err.txt"; exit 1; }
# scripts/make_dataset.py on the same dataset: the MonSter training layout and its manifest.
"$py" "$src/scripts/make_dataset.py" --dataset "$work/data" --out "$work/train" --diachronic 2 \
  --synchronic 1 --bin "$bin" -j 2 --quiet || { echo "FAIL: make_dataset.py exit $?"; exit 1; }
"$py" - "$work/train" <<'PY'
import csv, os, sys, zipfile
root = sys.argv[1]
rows = list(csv.DictReader(open(f"{root}/manifest.csv")))
ok = [r for r in rows if r["status"] == "ok"]
assert len(ok) >= 4, rows  # 2 diachronic per AOI at least (synchronic ones need 40 matches)
def npy_shape(path):
    header = open(path, "rb").read(256).decode("latin1")
    return tuple(int(v) for v in header.split("'shape': (")[1].split(")")[0].split(",") if v.strip())
for r in ok:
    assert r["split"] in ("synchronic", "diachronic") and r["left_date"] and r["days"], r
    assert r["split"] == "diachronic" or int(r["sift_matches"]) >= 40, r
    name = os.path.splitext(r["left"])[0] + "-" + os.path.splitext(r["right"])[0]
    left, disp = npy_shape(f"{root}/L/{name}.iio"), npy_shape(f"{root}/disparity/{name}.iio")
    assert npy_shape(f"{root}/R/{name}.iio") == left and left[2] == 3, (name, left)
    assert disp[:2] == left[:2] and disp[2] == 1, (name, disp, left)
    assert sorted(zipfile.ZipFile(f"{root}/homography/{name}.npz").namelist()) == \
        ["Hleft.npy", "Hright.npy"], name
listed = sum(1 for _ in open(f"{root}/diachronic_pairs.csv")) - 1
assert listed == sum(r["split"] == "diachronic" for r in ok), listed
print(f"dataset: {len(ok)} pairs in the training layout")
PY
echo "the table reproduce_table.py wrote ($work/out/table.md):"
cat "$work/out/table.md"
echo "reproduce_table, make_dataset: ok"
