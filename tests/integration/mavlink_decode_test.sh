#!/bin/sh
# ctest wrapper: decode our MAVLink frames with npm node-mavlink and compare every field.
#   mavlink_decode_test.sh <aeroptam_mavlink_write_frames> <work dir>
# Copies tests/integration/mavlink/{package.json,package-lock.json,decode_check.mjs} into
# <work dir>/node and installs the locked packages there with `npm ci` (once), so the source tree
# never gets a node_modules folder. Exit 77 (ctest: skipped) when node/npm are missing or the
# install fails, with a line saying why.
set -u
here=$(cd "$(dirname "$0")" && pwd)
src="$here/mavlink"
writer=$1
work=$2
node_dir="$work/node"
if ! command -v node >/dev/null 2>&1; then
  echo "SKIPPED: node is not installed (apt-get install nodejs npm)"
  exit 77
fi
mkdir -p "$node_dir" || exit 1
if ! cmp -s "$src/package-lock.json" "$node_dir/package-lock.json" || [ ! -d "$node_dir/node_modules/node-mavlink" ]; then
  if ! command -v npm >/dev/null 2>&1; then
    echo "SKIPPED: npm is not installed"
    exit 77
  fi
  cp "$src/package.json" "$src/package-lock.json" "$node_dir/" || exit 1
  echo "installing node-mavlink into $node_dir (npm ci)"
  if ! (cd "$node_dir" && timeout 300 npm ci --no-audit --no-fund --loglevel=error); then
    echo "SKIPPED: npm ci failed in $node_dir"
    exit 77
  fi
fi
cp "$src/decode_check.mjs" "$node_dir/" || exit 1
exec node "$node_dir/decode_check.mjs" "$writer" "$work"
