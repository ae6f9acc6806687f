#!/usr/bin/env bash
# Builds diastereo with AddressSanitizer + UndefinedBehaviorSanitizer + _GLIBCXX_ASSERTIONS
# (clang, which also instruments for libFuzzer: the fuzz targets come out of the same build)
# and runs the unit and end-to-end tests under them. A sanitizer report fails its test.
#   scripts/sanitize.sh [--build-dir DIR] [--unit-only] [--instrument-renderer] [--fuzz SECONDS]
#                       [extra ctest args...]
# --fuzz S then runs every fuzz target for S seconds (scripts/fuzz.sh); --fuzz-runs N for N
# inputs each, with the fixed seed (what CI runs: the same inputs every time). --unit-only runs the
# unit tests and the bad-input matrix only (what CI runs, to stay within its time; the other e2e
# tests under the sanitizers are run by hand, without it). Excluded here: the
# LibTorch runners (not built: DIASTEREO_WITH_TORCH=OFF; the uninstrumented LibTorch is 10x
# slower under ASan and is not our code) and the real-Slurm test (it starts daemons). The
# synthetic scenes' ray marcher (src/synth/heightfield.cpp, test-data generation) is built plain
# and -O2 unless --instrument-renderer: instrumented it is ~10x slower and the end-to-end tests
# that render scenes would take hours.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build-san"; fuzz_seconds=0; fuzz_runs=0; ctest_args=(); unit_only=0; renderer=OFF
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) build="$2"; shift ;;
    --fuzz) fuzz_seconds="$2"; shift ;;
    --fuzz-runs) fuzz_runs="$2"; shift ;;
    --unit-only) unit_only=1 ;;
    --instrument-renderer) renderer=ON ;;
    *) ctest_args+=("$1") ;;
  esac
  shift
done
jobs="$(nproc 2>/dev/null || echo 2)"
# --unit-only runs no case of the e2e gtest executable: it is not built (minutes of CI).
e2e_tests=ON; [ $unit_only = 1 ] && e2e_tests=OFF
start=$(date +%s)
# -O1 and line tables only: the stack traces sanitizers print, at half the build time of -O2 -g.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only" \
  -DCMAKE_C_FLAGS="-O1 -gline-tables-only" \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DDIASTEREO_FUZZ=ON -DDIASTEREO_WITH_TORCH=OFF -DDIASTEREO_BUILD_BENCH=OFF \
  -DDIASTEREO_SANITIZE_RENDERER="$renderer" -DDIASTEREO_BUILD_E2E_TESTS="$e2e_tests" > /dev/null
cmake --build "$build" --parallel "$jobs"
built=$(date +%s)
echo "sanitize.sh: build took $((built - start)) s"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
# --unit-only runs every unit test, those that render synthetic scenes included (about two
# minutes of the stage with the ray marcher plain; instrumented it would be ten times that).
# The Python tests (label python: fine-tuning, export, parity) run no instrumented code of ours:
# the sanitizer build skips them (3 minutes of CI).
if [ $unit_only = 1 ]; then ctest_args+=(-LE "e2e|python"); else ctest_args+=(-E "e2e\.slurm" -LE python); fi
(cd "$build" && ctest --output-on-failure --parallel "$jobs" "${ctest_args[@]}")
# The bad-input matrix is where crashes hide, and it renders nothing: --unit-only keeps it (about
# a minute; its LibTorch case and pixel-type DSM comparison are skipped in this build).
if [ $unit_only = 1 ]; then (cd "$build" && ctest --output-on-failure -R '^e2e\.bad_input$'); fi
echo "sanitize.sh: tests took $(( $(date +%s) - built )) s"
if [ "$fuzz_runs" -gt 0 ]; then
  "$root/scripts/fuzz.sh" --build-dir "$build" --runs "$fuzz_runs" 120
elif [ "$fuzz_seconds" -gt 0 ]; then
  "$root/scripts/fuzz.sh" --build-dir "$build" "$fuzz_seconds"
fi
