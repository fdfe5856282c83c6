#!/usr/bin/env bash
# Tracker options study (issue 4): the default tracker against its measured options, over
# several sampling seeds (three by default), because single runs on the long flights are chaotic.
#
# Usage: bench/tracker_study.sh [OUT_DIR]   (default out/tracker_study)
#   AEROPTAM_BIN   the aeroptam binary (default build/release/bin/aeroptam; a Release build)
#   DATA_DIR       the shared real sequences (default ../shared/data; skipped when missing)
# Needs python3 (stdlib only). About 2.5 minutes per configuration on the 2 cores with the flights
# cached (about 13 min for all five).
#
# Sequences: every flight of every built-in scene in normal and dim light (rendered once into
# .cache/sim/<scene>_<light>_<flight>, shared with warning_study.sh) and the real clips
# tum_fr1_xyz_37, tum_fr2_desk_20, crazyflie_fpv_office_147, crazyflie_fpv_hallway_91.
# Configurations: default; no-gate (`tracker.max_zmssd_per_energy: 0` and
# `dim_max_zmssd_per_energy: 0`: PTAM's absolute ZMSSD maximum only); no-dim-gate
# (`tracker.dim_max_zmssd_per_energy: 0`: the gate in normal light only, session 8's default); no-new-map (`tracker.new_map_after_lost_s: 0`: wait for relocalisation forever,
# as PTAM); drop-diverged (`tracker.drop_diverged: true`: matches whose sub-pixel refinement ran
# away are left out of the pose unless the frame is not GOOD without them); rotation
# (`tracker.rotation_estimator: true`: PTAM's small-blurry-image rotation prediction);
# no-depth-uncertainty (`mapper.point_depth_sigma_px: 0`: every map point exact in the pose update and
# PTAM's parallax minimum for every keyframe's new points, session 13's default); no-coarse-compare
# (`tracker.coarse_compare_prediction: false`: a GOOD coarse pose is kept without trying the
# prediction, session 15's default).
# CONFIGS="..." runs a subset. SEEDS="1 2 3 4 5 6" runs more seeds (default "1 2 3"). Each with
# `tracker.seed` from SEEDS,
# `aeroptam run --deterministic`, then
# `aeroptam eval` (Sim(3) ATE against the sequence's groundtruth.txt); JOBS (default 2) at a time.
#
# Writes OUT_DIR/tracker_study.md (per sequence: median frames with a pose and median ATE in % of the
# path with the range over the seeds; per configuration: the normal-light flights that meet the
# issue's target, >= 98 % of the frames after initialisation tracked and ATE <= 0.5 % of the
# path, in at least two thirds of the seeds, and for each normal-light flight the number of seeds
# that meet it) and the run folders runs/<sequence>/<config>_s<seed>/.
set -euo pipefail
[[ -n "${1:-}" ]] && out=$(realpath -m "$1")
[[ -n "${AEROPTAM_BIN:-}" ]] && AEROPTAM_BIN=$(realpath -m "$AEROPTAM_BIN")
[[ -n "${DATA_DIR:-}" ]] && DATA_DIR=$(realpath -m "$DATA_DIR")
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
out=${out:-out/tracker_study}
data=${DATA_DIR:-../shared/data}
cache=.cache/sim
[[ -x "$bin" ]] || { echo "tracker_study: no aeroptam binary at $bin (set AEROPTAM_BIN)" >&2; exit 1; }
mkdir -p "$out" "$cache"

source bench/flights.sh
seqs=()
while read -r scene flight; do
  for light in normal dim; do
    seqs+=("$(simulated_flight "$bin" "$cache" "$scene" "$light" "$flight")")
  done
done < <(builtin_flights "$bin")
(( ${#seqs[@]} > 0 )) || { echo "tracker_study: aeroptam simulate --list gave no flights" >&2; exit 1; }
for clip in tum_fr1_xyz_37 tum_fr2_desk_20 crazyflie_fpv_office_147 crazyflie_fpv_hallway_91; do
  if [[ -f "$data/$clip/groundtruth.txt" ]]; then seqs+=("$data/$clip"); else echo "tracker_study: $data/$clip missing, skipped" >&2; fi
done

# CONFIGS (space-separated) runs a subset, e.g. CONFIGS="default no-gate".
read -r -a configs <<< "${CONFIGS:-default no-gate no-new-map drop-diverged rotation}"
(( ${#configs[@]} > 0 )) || { echo "tracker_study: CONFIGS is empty, expected configurations such as \"default\"" >&2; exit 1; }
known="default no-gate no-dim-gate no-new-map drop-diverged rotation no-coarse-compare no-depth-uncertainty"
for c in "${configs[@]}"; do
  [[ " $known " == *" $c "* ]] || { echo "tracker_study: CONFIGS: unknown configuration '$c', expected some of: $known" >&2; exit 1; }
done
read -r -a seeds <<< "${SEEDS:-1 2 3}"
(( ${#seeds[@]} > 0 )) || { echo "tracker_study: SEEDS is empty, expected seeds such as \"1 2 3\"" >&2; exit 1; }
for seed in "${seeds[@]}"; do
  [[ $seed =~ ^[0-9]+$ ]] || { echo "tracker_study: SEEDS: expected whole numbers, got '$seed'" >&2; exit 1; }
done
manifest="$out/manifest.tsv"
jobs="$out/jobs.tsv"
: > "$manifest"
: > "$jobs"
for c in "${configs[@]}"; do
  for seed in "${seeds[@]}"; do
    {
      echo "tracker:"
      echo "  seed: $seed"
      [[ $c == no-gate ]] && printf "  max_zmssd_per_energy: 0\n  dim_max_zmssd_per_energy: 0\n"
      [[ $c == no-dim-gate ]] && echo "  dim_max_zmssd_per_energy: 0"
      [[ $c == no-new-map ]] && echo "  new_map_after_lost_s: 0"
      [[ $c == drop-diverged ]] && echo "  drop_diverged: true"
      [[ $c == rotation ]] && echo "  rotation_estimator: true"
      [[ $c == no-coarse-compare ]] && echo "  coarse_compare_prediction: false"
      [[ $c == no-depth-uncertainty ]] && printf "mapper:\n  point_depth_sigma_px: 0\n"
    } > "$out/${c}_s$seed.yaml"
  done
done
for seq in "${seqs[@]}"; do
  name=$(basename "$seq")
  for c in "${configs[@]}"; do
    for seed in "${seeds[@]}"; do
      run="$out/runs/$name/${c}_s$seed"
      printf '%s\t%s\t%s\t%s\n' "$name" "$c" "$seed" "$run" >> "$manifest"
      printf '%s\t%s\t%s\n' "$seq" "$out/${c}_s$seed.yaml" "$run" >> "$jobs"
    done
  done
done
# One run: aeroptam run, then aeroptam eval; JOBS runs at a time (default 2, the machine's cores).
export bin
one_run() {
  local seq=$1 cfg=$2 run=$3
  rm -rf "$run"
  mkdir -p "$run"
  "$bin" run "$seq" --out "$run" --deterministic --config "$cfg" --quiet 2> "$run.stderr" || true
  "$bin" eval "$run/trajectory.txt" "$seq/groundtruth.txt" --json > "$run/eval.json" 2>> "$run.stderr" || rm -f "$run/eval.json"
}
export -f one_run
echo "tracker_study: $(wc -l < "$jobs") runs, ${JOBS:-2} at a time" >&2
tr '\t' '\n' < "$jobs" | xargs -d '\n' -n 3 -P "${JOBS:-2}" bash -c 'one_run "$@"' _

python3 - "$manifest" "$out" "${#seeds[@]}" "${configs[@]}" <<'PY'
import json, os, statistics, sys
manifest, out, n_seeds = sys.argv[1], sys.argv[2], int(sys.argv[3])
configs = sys.argv[4:]
need = -(-2 * n_seeds // 3)  # at least two thirds of the seeds (2 of 3)
runs = {}
order = []
for line in open(manifest):
    name, c, seed, run = line.rstrip("\n").split("\t")
    if name not in order:
        order.append(name)
    r = {"tracked": 0, "posed": 0, "frames": 0, "init": -1, "ate_pct": None, "ate_m": None}
    try:
        j = json.load(open(os.path.join(run, "run.json")))
        r.update(tracked=j["tracked_frames"], posed=j.get("posed_frames", j["tracked_frames"]), frames=j["frames"],
                 init=j.get("init_frame", -1))
    except (OSError, ValueError, KeyError):
        pass
    try:
        e = json.load(open(os.path.join(run, "eval.json")))
        r["ate_m"] = e["ate_rmse_m"]
        r["ate_pct"] = 100.0 * e["ate_rmse_m"] / max(1e-9, e["gt_path_length_m"])
    except (OSError, ValueError, KeyError):
        pass
    runs.setdefault((name, c), []).append(r)

def meets(r):
    if r["ate_pct"] is None or r["init"] is None or r["init"] < 0:
        return False
    after = r["frames"] - r["init"]
    return after > 0 and r["tracked"] >= 0.98 * after and r["ate_pct"] <= 0.5

def cell(rs):
    tracked = statistics.median(r["posed"] for r in rs)
    ates = [r["ate_pct"] for r in rs if r["ate_pct"] is not None]
    if not ates:
        return f"{tracked:.0f} / -"
    return f"{tracked:.0f} / {statistics.median(ates):.2f} ({min(ates):.2f}-{max(ates):.2f})"

lines = ["| sequence | frames | " + " | ".join(configs) + " |", "|---|---|" + "---|" * len(configs)]
for name in order:
    frames = runs[(name, configs[0])][0]["frames"]
    lines.append(f"| {name} | {frames} | " + " | ".join(cell(runs[(name, c)]) for c in configs) + " |")
lines.append("")
lines.append(f"Cells: median frames with a pose (tracked, or posed from the initialisation's trails) / median ATE in % of the path (min-max over the {n_seeds} seeds); in the sum below a run without an ATE counts 100 %.")
lines.append("")
lines.append(f"| configuration | normal-light flights meeting the target (>= {need} of {n_seeds} seeds) | seeds meeting it, per normal-light flight | sum of median ATE %, simulated flights |")
lines.append("|---|---|---|---|")
for c in configs:
    normal = [n for n in order if "_normal_" in n]
    met = {n: sum(meets(r) for r in runs[(n, c)]) for n in normal}
    ok = [n for n in normal if met[n] >= need]
    per = ", ".join(f"{n.split('_normal_')[-1]} {met[n]}" for n in normal)
    sim = [n for n in order if "_normal_" in n or "_dim_" in n]
    total = sum(statistics.median([r["ate_pct"] if r["ate_pct"] is not None else 100.0 for r in runs[(n, c)]]) for n in sim)
    lines.append(f"| {c} | {len(ok)} of {len(normal)}" + (f" ({', '.join(ok)})" if ok else "") + f" | {per} | {total:.1f} |")
open(os.path.join(out, "tracker_study.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
