#!/usr/bin/env bash
# Builds the ground station's web root: the page (web/*.html, *.js, *.css, images) and its vendor
# files from npm (three.js, uPlot), installed with `npm ci` from web/package-lock.json when
# node_modules is missing or older than the lock file. No network at run time: the page only
# loads files from this folder.
# Usage: scripts/build-web.sh SRC_DIR OUT_DIR
set -euo pipefail
src=$1
dst=$2
if [[ ! -f "$src/node_modules/.package-lock.json" || "$src/package-lock.json" -nt "$src/node_modules/.package-lock.json" ]]; then
  if ! command -v npm >/dev/null 2>&1; then
    echo "build-web: npm is missing (scripts/install-deps.sh installs it)" >&2
    exit 1
  fi
  (cd "$src" && npm ci --no-audit --no-fund --loglevel=error)
fi
mkdir -p "$dst/vendor"
shopt -s nullglob
for f in "$src"/*.html "$src"/*.js "$src"/*.css "$src"/*.svg "$src"/*.png "$src"/*.ico; do
  cp -p "$f" "$dst/"
done
cp -p "$src/node_modules/three/build/three.module.min.js" \
      "$src/node_modules/uplot/dist/uPlot.iife.min.js" \
      "$src/node_modules/uplot/dist/uPlot.min.css" "$dst/vendor/"
