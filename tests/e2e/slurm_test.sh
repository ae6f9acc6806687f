#!/usr/bin/env bash
# End-to-end test on a real Slurm (issue 8, "Batch and HPC"): starts munged, slurmctld and
# slurmd on this machine with a generated key and slurm.conf in a temporary folder, submits a
# 4-unit plan through scripts/slurm/submit.sh, and checks that
#   1. the merged DSM is bit-identical to the one of `diastereo run` on the same config;
#   2. after one unit's cloud.ply is removed, a resubmission recomputes that unit only.
# Exit 77 (CTest skip) only when Slurm cannot run here: not root, packages missing, or the
# daemons do not come up (their logs are printed). KEEP_SLURM_TEST=1 keeps the folder.
#   tests/e2e/slurm_test.sh BIN_DIR
set -euo pipefail

bin="$(cd "${1:?usage: slurm_test.sh BIN_DIR}" && pwd)"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
submit="$root/scripts/slurm/submit.sh"
wait_timeout_s=180

skip() {
  echo "SKIP: $*"
  exit 77
}
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
step() { echo "== [${SECONDS} s] $*"; }

for tool in diastereo synth-scene; do
  [ -x "$bin/$tool" ] || fail "$bin/$tool is not built"
done
work="$(mktemp -d /tmp/diastereo-slurm-test.XXXXXX)"
pids=()
cleanup() {
  local pid
  for pid in ${pids[@]+"${pids[@]}"}; do kill "$pid" 2>/dev/null || true; done
  for pid in ${pids[@]+"${pids[@]}"}; do wait "$pid" 2>/dev/null || true; done
  if [ "${KEEP_SLURM_TEST:-0}" = 1 ]; then echo "kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

# --- a scene, its reference DSM, and submit.sh's GPU request (no Slurm needed) ------------
step "scene and reference run"
"$bin/synth-scene" --quiet --preset synchronic --size 128 -o "$work/scene"
# A 256 px ROI in 128 px tiles: 4 units, a few seconds each.
cat >"$work/config.json" <<EOF
{"images": ["scene/left.tif", "scene/right.tif"],
 "roi": {"x": 128, "y": 128, "w": 256, "h": 256},
 "tiles": {"size": 128}, "output": "out"}
EOF
"$bin/diastereo" --quiet run "$work/config.json" -o "$work/ref"

touch "$work/model.pt"  # planning does not open the model; only the method matters here
sed 's/"output"/"matcher": {"method": "monster", "model": "model.pt"}, "output"/' \
  "$work/config.json" >"$work/monster.json"
DIASTEREO_BIN="$bin" "$submit" "$work/monster.json" --out "$work/monster" --dry-run \
  2>"$work/dry.txt" >/dev/null || fail "submit.sh --dry-run failed: $(cat "$work/dry.txt")"
grep -q -- '--array=0-3 .*--gres=gpu:1' "$work/dry.txt" || fail "no GPU request for monster"
grep -- '--dependency=afterok:' "$work/dry.txt" | grep -q -v -- '--gres' ||
  fail "the merge job should depend on the array and ask for no GPU"

# --- the cluster ------------------------------------------------------------------------
[ "$(id -u)" -eq 0 ] || skip "starting slurmctld/slurmd/munged as this test does needs root"
for daemon in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
  command -v "$daemon" >/dev/null ||
    skip "$daemon not found: install slurm-wlm and munge (scripts/setup.sh does)"
done

port_is_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
free_port() {  # a free TCP port in 20000-59999 (other sessions may run this test too)
  local p
  for _ in $(seq 50); do
    p=$((20000 + RANDOM % 40000))
    port_is_free "$p" && port_is_free "$((p + 1))" && { echo "$p"; return; }
  done
  skip "no free TCP port found"
}

# print_logs_and_skip WHY: Slurm could not start here; show why.
print_logs_and_skip() {
  local f
  for f in "$work"/log/*.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }
  done
  skip "$1"
}

# wait_until SECONDS COMMAND...: polls COMMAND every 0.5 s; false when it never succeeded.
wait_until() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.5
  done
}

start_cluster() {
  step "starting munged, slurmctld, slurmd in $work"
  mkdir -p "$work/munge" "$work/state" "$work/spool" "$work/log"
  chmod 700 "$work/munge"
  head -c 1024 /dev/urandom >"$work/munge/munge.key"
  chmod 400 "$work/munge/munge.key"
  local socket="$work/munge/munge.socket"
  munged --foreground --force --key-file="$work/munge/munge.key" --socket="$socket" \
    --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/seed" \
    --log-file="$work/log/munged.log" 2>>"$work/log/munged.log" &
  pids+=($!)
  wait_until 10 test -S "$socket" || print_logs_and_skip "munged did not start"

  local port node memory
  port="$(free_port)"
  # Slurm's own view of this node, with some memory left over so it is never drained for
  # "low RealMemory".
  node="$(slurmd -C | head -n 1)"
  memory="$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node")"
  node="${node/RealMemory=$memory/RealMemory=$((memory * 9 / 10))}"
  cat >"$work/slurm.conf" <<EOF
ClusterName=diastereo-ci
SlurmctldHost=$(hostname -s)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
DependencyParameters=kill_invalid_depend
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
$node
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$work/slurm.conf"
  slurmctld -D -f "$SLURM_CONF" 2>>"$work/log/slurmctld.log" &
  pids+=($!)
  slurmd -D -f "$SLURM_CONF" 2>>"$work/log/slurmd.log" &
  pids+=($!)
  node_idle() { sinfo -h -o '%t' | grep -q '^idle'; }
  wait_until 30 node_idle || print_logs_and_skip "slurmctld/slurmd did not bring the node up"
  sinfo
}

job_state() { scontrol show job "$1" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u; }
job_done() { [ -z "$(squeue -h -j "$1" 2>/dev/null)" ]; }

# submit_and_wait NAME: submits the config into $work/NAME; leaves the job ids in
# $array_id and $merge_id once both finished successfully.
submit_and_wait() {
  local ids
  ids="$(DIASTEREO_BIN="$bin" "$submit" "$work/config.json" --out "$work/$1")" ||
    fail "submit.sh failed"
  echo "$ids"
  survey_id="$(sed -n 's/^survey //p' <<<"$ids")"
  array_id="$(sed -n 's/^array //p' <<<"$ids")"
  merge_id="$(sed -n 's/^merge //p' <<<"$ids")"
  [ -n "$survey_id" ] || fail "submit.sh printed no survey job id"
  [ -n "$array_id" ] || fail "submit.sh printed no array job id"
  [ -n "$merge_id" ] || fail "submit.sh printed no merge job id"
  wait_until "$wait_timeout_s" job_done "$merge_id" || {
    squeue
    fail "jobs still queued or running after ${wait_timeout_s} s"
  }
  local s
  s="$(job_state "$survey_id")"
  [ "$s" = COMPLETED ] || fail "survey $survey_id ended $s: $(cat "$work/$1"/slurm/survey-*)"
  s="$(job_state "$array_id")"
  [ "$s" = COMPLETED ] || fail "array $array_id ended $s: $(tail -n 5 "$work/$1"/slurm/unit-*)"
  s="$(job_state "$merge_id")"
  [ "$s" = COMPLETED ] || fail "merge $merge_id ended $s: $(cat "$work/$1"/slurm/merge-*)"
}

# same_dsm A B: same grid and bit-identical values (through a raw ENVI export).
same_dsm() {
  local f
  for f in "$1" "$2"; do
    gdalinfo "$f" | grep -E '^(Size is|Origin|Pixel Size)' >"$f.grid"
    gdal_translate -q -of ENVI "$f" "$f.raw"
  done
  cmp -s "$1.grid" "$2.grid" || fail "grids differ: $(diff "$1.grid" "$2.grid")"
  cmp "$1.raw" "$2.raw" || fail "$1 and $2 differ"
}

unit_dirs() { find "$work/$1/pairs" -name unit.json -printf '%h\n' | sort; }

start_cluster

step "submitting the plan"
submit_and_wait slurm
[ "$(find "$work/slurm/slurm" -name "unit-${array_id}_*.log" | wc -l)" -eq 4 ] ||
  fail "expected 4 array task logs"
same_dsm "$work/ref/dsm.tif" "$work/slurm/dsm.tif"
echo "merged DSM bit-identical to diastereo run's"

step "removing one unit's cloud.ply and resubmitting"
mapfile -t dirs < <(unit_dirs slurm)
[ "${#dirs[@]}" -eq 4 ] || fail "expected 4 unit folders, found ${#dirs[@]}"
broken="${dirs[2]}"
rm "$broken/cloud.ply"
for d in "${dirs[@]}"; do
  [ "$d" = "$broken" ] || sha256sum "$d/unit.json"
done >"$work/complete.sha"
touch "$work/marker"
sleep 1  # so that a rewritten unit.json is newer than the marker whatever the clock
submit_and_wait slurm
[ "$broken/unit.json" -nt "$work/marker" ] || fail "$broken was not recomputed"
[ -f "$broken/cloud.ply" ] || fail "$broken/cloud.ply was not rewritten"
for d in "${dirs[@]}"; do
  if [ "$d" != "$broken" ] && [ "$d/unit.json" -nt "$work/marker" ]; then
    fail "$d was recomputed although complete"
  fi
done
sha256sum -c --quiet "$work/complete.sha" || fail "complete units' unit.json changed"
[ "$(grep -l ': skipped' "$work/slurm/slurm/unit-${array_id}"_*.log | wc -l)" -eq 3 ] ||
  fail "expected 3 units reported skipped in the second array's logs"
same_dsm "$work/ref/dsm.tif" "$work/slurm/dsm.tif"
echo "only ${broken#"$work/slurm/"} was recomputed; DSM unchanged"

step "the training set through Slurm (scripts/make_dataset.py --slurm)"
"$bin/synth-scene" --quiet --preset multidate --views 3 --size 128 --layout dfc --aoi SYN_001 \
  -o "$work/dfc/SYN_001"
make_dataset=("/usr/bin/python3" "$root/scripts/make_dataset.py" --dataset "$work/dfc"
  --diachronic 3 --synchronic 3 --bin "$bin" --quiet)
"${make_dataset[@]}" --out "$work/ds_local" || fail "make_dataset.py (local) failed"
ids="$("${make_dataset[@]}" --out "$work/ds_slurm" --slurm)" || fail "make_dataset.py --slurm failed"
echo "$ids"
manifest_id="$(sed -n 's/^manifest //p' <<<"$ids")"
[ -n "$manifest_id" ] || fail "make_dataset.py --slurm printed no manifest job id"
wait_until "$wait_timeout_s" job_done "$manifest_id" || { squeue; fail "dataset jobs still running"; }
[ "$(job_state "$manifest_id")" = COMPLETED ] ||
  fail "the manifest job ended $(job_state "$manifest_id"): $(cat "$work"/ds_slurm/work/slurm/*)"
cut -d, -f1-4 "$work/ds_local/manifest.csv" >"$work/local.pairs"
cut -d, -f1-4 "$work/ds_slurm/manifest.csv" >"$work/slurm.pairs"
cmp -s "$work/local.pairs" "$work/slurm.pairs" || fail "the Slurm manifest lists other pairs"
tr -d '\r' <"$work/ds_slurm/manifest.csv" >"$work/slurm.manifest"  # csv's CRLF lines
[ "$(grep -c -E ',(ok|reused)$' "$work/slurm.manifest")" -eq "$(($(wc -l <"$work/slurm.manifest") - 1))" ] ||
  fail "some Slurm pairs failed: $(cat "$work/slurm.manifest")"
for f in "$work"/ds_local/disparity/*.iio; do
  cmp -s "$f" "$work/ds_slurm/disparity/$(basename "$f")" || fail "$(basename "$f") differs"
done
for f in "$work"/ds_local/*_pairs.csv; do
  cmp -s <(sort "$f") <(sort "$work/ds_slurm/$(basename "$f")") || fail "$(basename "$f") differs"
done
echo "the Slurm training set equals the local one: $(ls "$work"/ds_slurm/disparity | wc -l) pairs"
echo "PASS in ${SECONDS} s"
