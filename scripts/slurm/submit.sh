#!/usr/bin/env bash
# Submits a diastereo config to Slurm: `diastereo plan`, a survey job, one job array over the
# units after it (`diastereo run-unit PLAN`, the unit from SLURM_ARRAY_TASK_ID) and a merge job
# that starts when the whole array succeeded (--dependency=afterok). Prints the job ids.
#
#   scripts/slurm/submit.sh CONFIG [--out DIR] [--partition P] [--account A] [--time T]
#                           [--cpus-per-task N] [--mem MEM] [--gpus N] [--max-parallel K]
#                           [--partial] [--force] [--dry-run] [-- EXTRA SBATCH ARGS...]
#
# The executables come from DIASTEREO_BIN (a folder) or PATH. See docs/slurm.md.
set -euo pipefail

usage() {
  sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
die() {  # die CODE MESSAGE: the project's exit codes (2 usage, 3 bad input, 1 other)
  echo "error: $2" >&2
  exit "$1"
}

config="" out="" gpus="" max_parallel="" partial=0 force=0 dry_run=0
cpus=1 common=() extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="${2:?--out needs a folder}"; shift ;;
    --partition|--account|--time|--mem) common+=("$1=${2:?$1 needs a value}"); shift ;;
    --cpus-per-task) cpus="${2:?--cpus-per-task needs a number}"; shift ;;
    --gpus) gpus="${2:?--gpus needs a number}"; shift ;;
    --max-parallel) max_parallel="${2:?--max-parallel needs a number}"; shift ;;
    --partial) partial=1 ;;
    --force) force=1 ;;
    --dry-run) dry_run=1 ;;
    -h|--help) usage ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "error: unknown option $1" >&2; usage ;;
    *) [ -z "$config" ] || die 2 "only one CONFIG (got '$config' and '$1')"; config="$1" ;;
  esac
  shift
done
[ -n "$config" ] || usage
[ -f "$config" ] || die 3 "$config: no such config file"
for n in "$cpus" ${gpus:+"$gpus"} ${max_parallel:+"$max_parallel"}; do
  [[ "$n" =~ ^[0-9]+$ ]] || die 2 "'$n' is not a non-negative integer"
done

if [ -n "${DIASTEREO_BIN:-}" ]; then
  diastereo="$DIASTEREO_BIN/diastereo"
  [ -x "$diastereo" ] || die 3 "DIASTEREO_BIN=$DIASTEREO_BIN has no executable diastereo"
else
  diastereo="$(command -v diastereo)" || die 3 "diastereo is not on PATH (set DIASTEREO_BIN)"
fi
diastereo="$(cd "$(dirname "$diastereo")" && pwd)/$(basename "$diastereo")"
command -v python3 >/dev/null || die 1 "python3 is needed to read plan.json"
[ "$dry_run" -eq 1 ] || command -v sbatch >/dev/null || die 1 "sbatch not found (is Slurm installed?)"

# plan_field PLAN EXPR: one field of the plan (its resolved config holds every default).
plan_field() {
  python3 -c 'import json, sys; p = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}

# Without --out the config decides where the outputs go: plan once to learn it, then again
# into <output>/plan.json, where `diastereo run` also puts it.
if [ -z "$out" ]; then
  probe="$(mktemp)"
  trap 'rm -f "$probe"' EXIT
  "$diastereo" --quiet plan "$config" -o "$probe" >/dev/null
  out="$(plan_field "$probe" 'p["config"]["output"]')"
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
plan="$out/plan.json"
units="$("$diastereo" --quiet plan "$config" --out-dir "$out" -o "$plan")"
[[ "$units" =~ ^[0-9]+$ ]] || die 1 "diastereo plan printed '$units' instead of a unit count"
[ "$units" -gt 0 ] || die 3 "$config: the plan has no unit (ROI outside the images?)"
method="$(plan_field "$plan" 'p["config"]["matcher"]["method"]')"
if [ -z "$gpus" ]; then
  gpus=0
  [ "$method" != monster ] || gpus=1  # the learned matcher wants a GPU; SGM runs on CPUs
fi

logs="$out/slurm"
mkdir -p "$logs"
gres=()
[ "$gpus" -eq 0 ] || gres=(--gres="gpu:$gpus")
array="0-$((units - 1))${max_parallel:+%$max_parallel}"
unit_flags=""
[ "$force" -eq 0 ] || unit_flags=" --force"
merge_flags=""
dependency=afterok
if [ "$partial" -eq 1 ]; then
  merge_flags=" --partial"   # merge what succeeded, even when some units failed
  dependency=afterany
fi
# --threads before the subcommand: it is the tool's common option. Slurm says how many CPUs
# the task owns; without it every task would use all the node's cores.
# shellcheck disable=SC2016  # expanded by the job's shell, not here
threads='--threads "${SLURM_CPUS_PER_TASK:-1}"'
q_diastereo="$(printf %q "$diastereo")"
q_plan="$(printf %q "$plan")"

submit() {  # submit ROLE SBATCH-ARGS...: prints the job id
  local role="$1" id
  shift
  if [ "$dry_run" -eq 1 ]; then
    printf 'sbatch' >&2
    printf ' %q' "$@" >&2
    echo >&2
    echo "dry-run-$role"
    return
  fi
  id="$(sbatch --parsable "$@")" || die 1 "sbatch refused the job (arguments: $*)"
  echo "${id%%;*}"  # --parsable prints id[;cluster]
}

# The pairs' surveys first, once each: the array's units of a pair then share one instead of
# each making its own (docs/design/pair-survey.md).
survey_id="$(submit survey --job-name=diastereo-survey --cpus-per-task="$cpus" \
  ${common[@]+"${common[@]}"} --output="$logs/survey-%j.log" ${extra[@]+"${extra[@]}"} \
  --wrap="$q_diastereo $threads survey $q_plan")"
array_id="$(submit array --job-name=diastereo-units --array="$array" --cpus-per-task="$cpus" \
  "${gres[@]}" ${common[@]+"${common[@]}"} --output="$logs/unit-%A_%a.log" \
  ${extra[@]+"${extra[@]}"} --dependency="afterok:$survey_id" \
  --wrap="$q_diastereo $threads run-unit $q_plan$unit_flags")"
merge_id="$(submit merge --job-name=diastereo-merge --dependency="$dependency:$array_id" \
  --cpus-per-task="$cpus" ${common[@]+"${common[@]}"} --output="$logs/merge-%j.log" \
  ${extra[@]+"${extra[@]}"} \
  --wrap="$q_diastereo $threads merge $q_plan$merge_flags")"

echo "plan $plan ($units units, matcher $method, ${gpus} GPU(s) per unit)" >&2
echo "logs $logs" >&2
echo "survey $survey_id"
echo "array $array_id"
echo "merge $merge_id"
