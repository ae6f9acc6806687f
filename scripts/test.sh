#!/usr/bin/env bash
# Set up (unless --no-setup), configure, build with all cores and run every test.
#   scripts/test.sh [--no-setup] [--build-dir DIR] [extra ctest arguments...]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build"
setup=1
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-setup) setup=0 ;;
    --build-dir) build="$2"; shift ;;
    *) ctest_args+=("$1") ;;
  esac
  shift
done

if [ "$setup" -eq 1 ]; then
  DIASTEREO_BUILD_DIR="$build" "$root/scripts/setup.sh"
fi

jobs="$(nproc 2>/dev/null || echo 2)"
start=$(date +%s)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --parallel "$jobs"
built=$(date +%s)
echo "test.sh: build took $((built - start)) s"
(cd "$build" && ctest --output-on-failure --parallel "$jobs" "${ctest_args[@]}")
echo "test.sh: tests took $(( $(date +%s) - built )) s"
