#!/usr/bin/env bash
# Installs the test-only independent LAS reader (copc.js, pinned by package-lock.json beside this
# script) into DEST/node_modules: `npm ci` from the npm registry, nothing committed. Idempotent:
# nothing is done when DEST already holds this lock file's packages. Exit 77 when node or npm is
# missing or the registry cannot be reached (the tests then skip, saying so).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
dest="${1:?usage: install_reader.sh DEST}"

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "install_reader: node and npm are needed (Debian: apt-get install nodejs npm)" >&2
  exit 77
fi
mkdir -p "$dest"
if [ -f "$dest/node_modules/copc/package.json" ] && cmp -s "$here/package-lock.json" "$dest/package-lock.json"; then
  exit 0
fi
cp "$here/package.json" "$here/package-lock.json" "$dest/"
if ! (cd "$dest" && npm ci --no-audit --no-fund --loglevel=error >"$dest/npm-ci.log" 2>&1); then
  tail -n 20 "$dest/npm-ci.log" >&2
  echo "install_reader: npm ci failed in $dest (no access to the npm registry?)" >&2
  rm -f "$dest/package-lock.json"  # so that the next call tries again
  exit 77
fi
