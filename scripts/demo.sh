#!/usr/bin/env bash
# The main job on the embedded default: render the simulated dim meeting-room flight that
# approaches the chairs (once, into a cache folder), then run the system on it and report.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
cache=.cache/sim/meeting-room_dim_approach-chairs
out=out/demo

if [[ ! -f "$cache/frames.txt" ]]; then
  echo "demo: rendering the default simulated flight into $cache"
  rm -rf "$cache.tmp"
  "$bin" simulate --out "$cache.tmp"
  mv "$cache.tmp" "$cache"
fi
mkdir -p "$out"
# Threaded mapping, each frame waiting for the mapper (--pace): the map a machine that keeps up
# with the camera's 30 Hz builds, without waiting 19 s of real time.
"$bin" run "$cache" --out "$out" --pace
"$bin" eval "$out/trajectory.txt" "$cache/groundtruth.txt" --plot "$out/trajectory_top.svg"
echo "demo: outputs in $out (trajectory.txt, frames.csv, map.ply, obstacles.jsonl, warnings.jsonl, run.json)"
echo "demo: top view of estimate vs ground truth: $out/trajectory_top.svg"
echo "demo: report (open in a browser): $(realpath "$out/report.html")"
echo "demo: live ground station: $bin run $cache --out $out --serve   (then open http://127.0.0.1:8080/)"
