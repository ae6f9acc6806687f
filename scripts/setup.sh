#!/usr/bin/env bash
# Installs every Debian 12 package diastereo's build and tests need, and the tests' one npm
# tool (the independent LAS reader, tests/las/package-lock.json) into the build folder
# ($DIASTEREO_BUILD_DIR, default build/). Idempotent (installs only what is missing),
# non-interactive and quiet; fails loudly.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

PACKAGES=(
  build-essential cmake git pkg-config
  libgdal-dev gdal-bin libproj-dev proj-bin
  proj-data                           # the EGM96 geoid grid (egm96_15.gtx) of a reference DEM
  libeigen3-dev libopencv-dev
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev
  slurm-wlm munge                     # tests/e2e/slurm_test.sh starts a real Slurm
  libtorch-dev libopenblas0-pthread   # LibTorch is 10x slower on Debian's reference BLAS
  # The export scripts and their parity tests (tests/stereo_net/monster_parity.py, ...): the
  # real MonSter / DISK / LightGlue Python code imports these.
  python3-torch python3-torchvision python3-matplotlib python3-numpy
  # GDAL's Python bindings: the tests' raster checks and GDAL's own COG validator
  # (tests/e2e/raster_formats_test.sh).
  python3-gdal
  # tests/e2e/report_test.sh renders report.html headless (--screenshot, --dump-dom).
  chromium
  # scripts/sanitize.sh and scripts/fuzz.sh: clang with libFuzzer and the sanitizer runtimes,
  # and LLVM's OpenMP runtime for clang's -fopenmp.
  clang-14 libclang-rt-14-dev libomp-14-dev
)
# The LAS tests read our LAS files back with copc.js (npm; tests/e2e/las_test.cpp): Debian's
# node and npm, unless a node with its npm is installed already (NodeSource's, which conflicts
# with Debian's npm package).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  PACKAGES+=(nodejs npm)
fi

# copc.js at the version the lock file pins, into the build folder (nothing committed).
install_las_reader() {
  local dest="${DIASTEREO_BUILD_DIR:-$root/build}/tests/las_reader"
  # A registry that cannot be reached leaves the LAS tests to skip, saying so (exit 77), rather
  # than stopping every other test.
  if ! bash "$root/tests/las/install_reader.sh" "$dest"; then
    echo "setup: warning: could not install the LAS reader (npm copc) into $dest;" \
         "the LAS read-back tests will skip" >&2
  fi
}

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  install_las_reader
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get update -qq; then
  echo "setup: apt-get update failed" >&2
  exit 1
fi
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/diastereo-setup.log 2>&1; then
  tail -n 40 /tmp/diastereo-setup.log >&2
  echo "setup: apt-get install failed (full log: /tmp/diastereo-setup.log)" >&2
  exit 1
fi
install_las_reader
echo "setup: done"
