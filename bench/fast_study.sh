#!/usr/bin/env bash
# FAST threshold policy study (000_c343fcac66caaa4b.txt Table 1 / Fig. 4 layout): for each
# simulated flight and each policy, mean FAST corners extracted and points tracked per level,
# the fraction of frames good / dodgy / lost, the initialisation frame, ATE and tracking time.
# Usage: bench/fast_study.sh [OUT_DIR]   (needs a Release build: make build; python3 for the table)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
out=${1:-out/fast_study}
cache=.cache/sim
mkdir -p "$out" "$cache"
flights=("meeting-room dim approach-chairs" "meeting-room normal approach-chairs" "hallway dim corridor-corner")
policies=(fixed adaptive ethz orb-grid)
table="$out/fast_study.md"
printf '| flight | policy | init frame | tracked | good | dodgy | lost | tracked/extracted L0 | L1 | L2 | L3 | ATE (m) | path (m) | median ms |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n' > "$table"
for f in "${flights[@]}"; do
  read -r scene light flight <<<"$f"
  seq="$cache/${scene}_${light}_${flight}"
  if [[ ! -f "$seq/frames.txt" ]]; then
    "$bin" simulate --scene "$scene" --light "$light" --flight "$flight" --out "$seq.tmp" --quiet >/dev/null
    mv "$seq.tmp" "$seq"
  fi
  for p in "${policies[@]}"; do
    run="$out/${scene}_${light}_${flight}_$p"
    printf 'tracker:\n  corner_policy:\n    policy: %s\nperception_enabled: false\n' "$p" > "$out/$p.yaml"
    "$bin" run "$seq" --out "$run" --deterministic --config "$out/$p.yaml" --quiet 2>/dev/null || true
    ate=$("$bin" eval "$run/trajectory.txt" "$seq/groundtruth.txt" --json 2>/dev/null || echo '{}')
    python3 - "$run" "$scene $light $flight" "$p" "$ate" >> "$table" <<'PY'
import csv, json, sys
run, flight, policy, ate = sys.argv[1], sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
j = json.load(open(run + "/run.json"))
rows = list(csv.DictReader(open(run + "/frames.csv")))
n = max(1, len(rows))
st = [r["status"] for r in rows]
lv = []
for l in range(4):
    c = sum(int(r[f"corners_{l}"]) for r in rows) / n
    f = sum(int(r[f"found_{l}"]) for r in rows) / n
    lv.append(f"{f:.0f}/{c:.0f}")
print(f"| {flight} | {policy} | {j['init_frame']} | {j['tracked_frames']}/{len(rows)} | {st.count('good')/n:.2f} | "
      f"{st.count('dodgy')/n:.2f} | {st.count('lost')/n:.2f} | {' | '.join(lv)} | "
      f"{ate.get('ate_rmse_m', float('nan')):.3f} | {ate.get('gt_path_length_m', float('nan')):.2f} | "
      f"{j['tracking_ms']['median']:.2f} |")
PY
  done
done
cat "$table"
