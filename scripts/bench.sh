#!/usr/bin/env bash
# make bench: every Google Benchmark executable of the Release build (build/release/bench/
# aeroptam_*_bench: tracking per frame, image kernels, FAST, geometry, perception, Lee, simulator),
# one after the other, each writing its table to the terminal and its JSON to out/bench/<name>.json
# (kept from the last run for an executable that ran no benchmark).
# The benchmarks on ../shared/data's sequences skip themselves where the folder is missing.
# Extra arguments go to every executable (make bench BENCH_ARGS=--benchmark_filter=tum_fr1).
# The longer studies over simulated flights and seeds are separate scripts: bench/*_study.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${AEROPTAM_BENCH_DIR:-build/release/bench}  # another build: AEROPTAM_BENCH_DIR=DIR/bench
out=out/bench
shopt -s nullglob
benches=("$dir"/aeroptam_*_bench)
if (( ${#benches[@]} == 0 )); then
  echo "bench: no benchmark executables in $dir (build with: make build)" >&2
  exit 1
fi
mkdir -p "$out"
status=0
for b in "${benches[@]}"; do
  name=$(basename "$b")
  echo "== $name"
  # Into a temporary file first: an executable whose benchmarks a filter left out writes an empty
  # result, which must not replace the last real one.
  tmp="$out/$name.json.tmp"
  if ! "$b" --benchmark_out="$tmp" --benchmark_out_format=json "$@"; then
    echo "bench: $name failed (exit status above)" >&2
    status=1
  fi
  if grep -q '"run_name"' "$tmp" 2>/dev/null; then mv "$tmp" "$out/$name.json"; else rm -f "$tmp"; fi
done
echo "bench: JSON results in $out/"
exit $status
