#!/usr/bin/env bash
# Start-up of the tools and of a whole small run, now and (with BEFORE_BIN) for another build's
# executables in the same session: median wall time over N runs and peak resident memory of
#   <tool> --help          for rpc-rectify, sgm-match, triangulate, rpc-info, monster-infer
#   diastereo run          on the Pléiades pair over s2p's test ROI (configs/pleiades_pair.json's
#                          inputs, the classical path at its defaults, --force each time)
# and whether each process mapped LibTorch (LD_DEBUG=files; docs/architecture.md §5, "LibTorch
# on demand"). A build whose tools link LibTorch (before that change) shows ~0.6 s and ~125 MB
# more per process.
#   bench/startup.sh [BUILD_DIR] [RUNS]          (defaults: build 5)
#   BEFORE_BIN=/path/to/old/bin bench/startup.sh  adds the old executables' columns
set -euo pipefail
build="${1:-build}"
runs="${2:-5}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="${DIASTEREO_TEST_DATA:-$root/../shared/data}/pleiades_pair"
[ -x "$build/bin/diastereo" ] || { echo "no $build/bin/diastereo: build first" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cat >"$out/roi.json" <<JSON
{"images": ["$data/img_01.tif", "$data/img_02.tif"],
 "roi": {"x": 150, "y": 150, "w": 700, "h": 700},
 "dsm": {"like": "$data/s2p_dsm.tif"}, "output": "$out/run"}
JSON

# measure LABEL BIN ARGS...: prints "LABEL median_s peak_MB libtorch(yes|no)"
measure() {
  local label="$1" bin="$2"
  shift 2
  local times=() peak=0 torch=no
  for ((i = 0; i < runs; i++)); do
    /usr/bin/time -f "%e %M" -o "$out/time" "$bin" "$@" >/dev/null 2>"$out/err" ||
      { cat "$out/err" >&2; exit 1; }
    read -r wall kb <"$out/time"
    times+=("$wall")
    ((kb > peak)) && peak=$kb
  done
  LD_DEBUG=files "$bin" "$@" >/dev/null 2>"$out/ld" || true
  grep -q libtorch "$out/ld" && torch=yes
  local median
  median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  printf '%s %s %d %s\n' "$label" "$median" "$((peak / 1024))" "$torch"
}

bins=("now=$build/bin")
[ -n "${BEFORE_BIN:-}" ] && bins=("before=$BEFORE_BIN" "${bins[@]}")
{
  for entry in "${bins[@]}"; do
    name="${entry%%=*}" bin="${entry#*=}"
    for tool in rpc-rectify sgm-match triangulate rpc-info monster-infer; do
      measure "$name|$tool --help" "$bin/$tool" --help
    done
    if [ -f "$data/img_01.tif" ]; then
      measure "$name|diastereo run (Pléiades ROI)" "$bin/diastereo" --quiet run "$out/roi.json" --force
    fi
  done
} >"$out/rows"

python3 - "$out/rows" <<'PY'
import sys
rows = [line.rsplit(" ", 3) for line in open(sys.argv[1]).read().splitlines()]
table = {}
for label, wall, mb, torch in rows:
    build, what = label.split("|", 1)
    table.setdefault(what, {})[build] = (float(wall), int(mb), torch)
builds = [b for b in ("before", "now") if any(b in v for v in table.values())]
head = "| process | " + " | ".join(f"{b}: s (median) | {b}: peak MB | {b}: LibTorch" for b in builds)
if len(builds) == 2:
    head += " | time now/before"
print(head + " |")
print("|---" * (1 + 3 * len(builds) + (len(builds) == 2)) + "|")
for what, by in table.items():
    cells = [what]
    for b in builds:
        w, mb, t = by[b]
        cells += [f"{w:.2f}", str(mb), t]
    if len(builds) == 2:
        cells.append(f"{by['now'][0] / by['before'][0]:.2f}")
    print("| " + " | ".join(cells) + " |")
PY
