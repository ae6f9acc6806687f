#!/usr/bin/env bash
# report.html in a real browser (docs/report.md): the demo's diachronic case (snowy winter
# against hazy summer, the classical matcher), small, with the default filters that refuse some
# of its tiles, so the run exits 5 with a failed tile. Debian's chromium renders the page
# headless; the test reads its DOM and its screenshot:
#   - the DOM text holds every failed unit's dir and its failure reason as run.json has them;
#   - the tile map is there, one tile shape per unit of the plan;
#   - report.html references nothing outside itself (no http:// or https:// anywhere, no script);
#   - the screenshot is not blank (its pixels vary) and shows the failed status colour;
#   - `diastereo report OUT` makes the same bytes again, and refuses a folder with no run (3).
#   tests/e2e/report_test.sh BIN_DIR
# Exit 77 (CTest skip) only when chromium is not installed (scripts/setup.sh installs it).
set -uo pipefail
bin="$(cd "${1:?usage: report_test.sh BIN_DIR}" && pwd)"
chromium="$(command -v chromium || command -v chromium-browser || true)"
[ -n "$chromium" ] || { echo "SKIP: chromium is not installed (scripts/setup.sh installs it)"; exit 77; }
work="$(mktemp -d /tmp/diastereo-report.XXXXXX)"
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

# A quarter of the preset's area (128 m: 256 px views) in 128-px tiles: 4 units, seconds each.
"$bin/synth-scene" --preset diachronic --size 128 -o scene -q || fail "synth-scene"
cat > config.json << 'JSON'
{"images": ["scene/winter.tif", "scene/summer.tif"], "matcher": {"method": "sgm"},
 "tiles": {"size": 128}, "dsm": {"like": "scene/gt_dsm.tif"}, "output": "out"}
JSON
"$bin/diastereo" run config.json -q 2> run.err
status=$?
[ "$status" -eq 5 ] || { cat run.err >&2; fail "diastereo run exited $status, expected 5 (a failed tile)"; }
[ -f out/report.html ] || fail "no out/report.html"

browse() {  # OPTION...: chromium headless on the report, its own profile, quiet
  "$chromium" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
    --user-data-dir="$work/profile" --window-size=1200,2000 "$@" "file://$work/out/report.html" \
    2>> chromium.err
}
browse --screenshot="$work/shot.png" > /dev/null || { tail chromium.err >&2; fail "chromium --screenshot"; }
browse --dump-dom > dom.html || { tail chromium.err >&2; fail "chromium --dump-dom"; }

/usr/bin/python3 - out dom.html shot.png << 'PY' || exit 1
import html.parser, json, sys
from osgeo import gdal
import numpy
gdal.UseExceptions()
out, dom_path, shot = sys.argv[1:]
run = json.load(open(f"{out}/run.json"))
plan = json.load(open(f"{out}/plan.json"))
dom = open(dom_path, encoding="utf-8").read()
page = open(f"{out}/report.html", encoding="utf-8").read()
problems = []

class Text(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.parts = []
    def handle_data(self, data):
        self.parts.append(data)
parser = Text()
parser.feed(dom)
text = " ".join(parser.parts)

failed = [u for u in run["units"] if u["status"] == "failed"]
if not failed:
    problems.append("run.json has no failed unit: the case does not show a failure")
for u in failed:
    for what in (u["dir"], u["error"]):
        if what not in text:
            problems.append(f"the DOM text lacks {what!r}")
if dom.count('<svg class="tilemap"') != len(plan["pairs"]):
    problems.append("not one tile map per pair")
shapes = dom.count('<g class="tile ')
if shapes != len(plan["units"]):
    problems.append(f"{shapes} tile shapes for {len(plan['units'])} units")
for bad in ("http://", "https://", "<script", "@import"):
    if bad in page:
        problems.append(f"report.html holds {bad!r}")
if page.replace("url(#", "").count("url(") != 0:
    problems.append("report.html has a CSS url() other than a fragment")

pixels = gdal.Open(shot).ReadAsArray()[:3].astype(float)  # bands, rows, columns
if pixels.std() < 20:
    problems.append(f"the screenshot is blank (stddev {pixels.std():.1f})")
def seen(rgb):  # pixels within 6 of the colour on every band
    close = numpy.all(numpy.abs(pixels - numpy.array(rgb, float)[:, None, None]) <= 6, axis=0)
    return int(close.sum())
failed_colour = seen((0xd5, 0x5e, 0x00))
if failed_colour < 100:
    problems.append(f"the failed status colour covers {failed_colour} px of the screenshot")
if any(u["status"] == "ok" for u in run["units"]) and seen((0x00, 0x72, 0xb2)) < 100:
    problems.append("the ok status colour is not in the screenshot")

if run["dsm"] is not None:
    item = json.load(open(f"{out}/dsm.stac.json"))
    if item.get("type") != "Feature" or item.get("stac_version") != "1.0.0":
        problems.append("dsm.stac.json is not a STAC 1.0.0 Item")
    for name, asset in item["assets"].items():
        if not asset["href"].startswith("./") or not __import__("os").path.exists(f"{out}/{asset['href']}"):
            problems.append(f"asset {name}: {asset['href']} is not a file of the folder")
for p in problems:
    print("FAIL:", p, file=sys.stderr)
print(f"{len(failed)} failed of {len(plan['units'])} units; {failed_colour} px of the failed colour")
sys.exit(1 if problems else 0)
PY

cp out/report.html first.html
"$bin/diastereo" report out -q || fail "diastereo report out"
cmp -s first.html out/report.html || fail "diastereo report does not remake the same bytes"
mkdir empty
"$bin/diastereo" report empty > report.out 2> report.err
status=$?
[ "$status" -eq 3 ] || fail "diastereo report on an empty folder exited $status, expected 3"
[ "$(grep -c '^error:' report.err)" -eq 1 ] || { cat report.err >&2; fail "not one error: line"; }
echo "report_test: ok"
