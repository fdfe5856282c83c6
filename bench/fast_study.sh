#!/usr/bin/env bash
# FAST threshold policy study (issue 5; 000_c343fcac66caaa4b.txt section III.A, Table 1, Fig. 4).
#
# Usage: bench/fast_study.sh [OUT_DIR]   (default out/fast_study)
#   AEROPTAM_BIN   the aeroptam binary (default build/release/bin/aeroptam; a Release build)
#   AEROPTAM_DATA_DIR  the real sequences (default ../shared/data)
#   FAST_STUDY_STARTS  initialisation starts per flight and policy (default 10)
#   FAST_STUDY_TIMING_REPEATS  extra whole-flight runs per flight and policy for the timing (default 5)
# Needs python3 (stdlib only); /usr/bin/chromium (headless) turns the SVG charts into PNG.
#
# Flights: the simulated meeting room (approach-chairs) in dim and normal light, the dim hallway
# (corridor-corner), and the real clips tum_fr1_xyz_37, tum_fr2_desk_20 and
# crazyflie_fpv_hallway_91 made darker by `aeroptam darken` with its defaults:
#   out = clamp(round(255 * (0.25 * in/255)^1.6 + N(0, 4^2)), 0, 255), seed 1
# (two stops less light, gamma 1.6 on the shadows, sensor noise of 4 grey levels). A real clip
# whose folder is absent is skipped with a note in the table.
#
# For each flight and policy (fixed, adaptive, ethz, orb-grid), all runs with --deterministic and
# perception off:
#   - STARTS runs at different start frames (aeroptam run --start S --max-frames M): S spread over
#     the first half of the flight (every 15 frames on the simulated flights; closer on the short
#     real clips), M = min(90, frames - last S), the same M for every start of the flight. Success
#     = the run has a pose within its M frames; time to init = t(first pose) - t(start frame),
#     mean over the successful starts.
#   - The start-0 run goes on to the end of the flight (no --max-frames; its success is still
#     judged within the first M frames). Its frames give the rest of the row: mean tracked/extracted
#     FAST corners per level over all its frames (Table 1 layout: points found by the patch search /
#     corners the policy gave the tracker, level 0..3), the fraction of frames good / dodgy / lost
#     from its first pose on, tracked frames, ATE (Sim(3)-aligned RMSE, aeroptam eval) where ground
#     truth exists.
#   - Tracking time: TIMING_REPEATS more whole-flight runs per policy, the policies interleaved
#     (fixed, adaptive, ethz, orb-grid, fixed, ...) so that load from other processes falls on all
#     of them alike; "median ms" is the median time per frame (System::process, mapping inline) over
#     the frames with a pose (good or dodgy: lost frames cost less and their share differs between
#     policies), from the fastest of these runs (other processes only ever add time); "extra ms" is
#     its difference to fixed on the same flight.
#
# Writes OUT_DIR/fast_study.md (the table), fast_study.json (every number, per start too),
# fig4_<flight>.svg and .png (the Fig. 4 bar chart: FAST corners extracted (top) and points tracked
# (bottom) per level, one bar per policy in each level's group), and the run folders
# runs/<flight>/<policy>/{s<start>,timing<k>}/.
set -euo pipefail
# Paths given by the caller are taken relative to the caller's folder; defaults to the repository.
[[ -n "${1:-}" ]] && out=$(realpath -m "$1")
[[ -n "${AEROPTAM_BIN:-}" ]] && AEROPTAM_BIN=$(realpath -m "$AEROPTAM_BIN")
[[ -n "${AEROPTAM_DATA_DIR:-}" ]] && AEROPTAM_DATA_DIR=$(realpath -m "$AEROPTAM_DATA_DIR")
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
out=${out:-out/fast_study}
data=${AEROPTAM_DATA_DIR:-../shared/data}
# The darkening of the real clips (aeroptam darken's defaults, written out here as the record).
dark_exposure=0.25 dark_gamma=1.6 dark_noise=4 dark_seed=1
starts=${FAST_STUDY_STARTS:-10}
timing_repeats=${FAST_STUDY_TIMING_REPEATS:-5}
cache=.cache/sim
dark_cache=.cache/dark
[[ -x "$bin" ]] || { echo "fast_study: no aeroptam binary at $bin (set AEROPTAM_BIN)" >&2; exit 1; }
mkdir -p "$out" "$cache" "$dark_cache"
policies=(fixed adaptive ethz orb-grid)
sim_flights=("meeting-room dim approach-chairs" "meeting-room normal approach-chairs" "hallway dim corridor-corner")
real_clips=(tum_fr1_xyz_37 tum_fr2_desk_20 crazyflie_fpv_hallway_91)
manifest="$out/manifest.tsv"
: > "$manifest"
t_begin=$(date +%s)

for p in "${policies[@]}"; do
  printf 'tracker:\n  corner_policy:\n    policy: %s\nperception_enabled: false\n' "$p" > "$out/$p.yaml"
done

source bench/flights.sh
# flight label, sequence folder, kind ("sim" or "darkened"), note
flights=()
for f in "${sim_flights[@]}"; do
  read -r scene light flight <<<"$f"
  seq=$(simulated_flight "$bin" "$cache" "$scene" "$light" "$flight")
  flights+=("${scene}_${light}_${flight}|$seq|sim|simulated, $light light")
done
for c in "${real_clips[@]}"; do
  if [[ ! -f "$data/$c/frames.txt" ]]; then
    flights+=("${c}_dark||absent|$data/$c not found: skipped")
    continue
  fi
  seq="$dark_cache/${c}_e${dark_exposure}_g${dark_gamma}_n${dark_noise}_s${dark_seed}"
  if [[ ! -f "$seq/darken.yaml" ]]; then
    echo "fast_study: darkening $c" >&2
    rm -rf "$seq.tmp"
    "$bin" darken "$data/$c" --out "$seq.tmp" --exposure "$dark_exposure" --gamma "$dark_gamma" --noise "$dark_noise" \
      --seed "$dark_seed" --quiet
    mv "$seq.tmp" "$seq"
  fi
  flights+=("${c}_dark|$seq|darkened|real clip darkened: exposure $dark_exposure, gamma $dark_gamma, noise $dark_noise")
done

for entry in "${flights[@]}"; do
  IFS='|' read -r label seq kind note <<<"$entry"
  if [[ "$kind" == absent ]]; then
    printf '%s\t\t%s\t%s\t\t\t\t\n' "$label" "$kind" "$note" >> "$manifest"
    continue
  fi
  n=$(grep -cv '^#' "$seq/frames.txt")
  # Starts spread over the first half: every 15 frames where the flight is long enough.
  step=$(( n / 2 / starts )); (( step > 15 )) && step=15; (( step < 1 )) && step=1
  last=$(( (starts - 1) * step ))
  max=$(( n - last )); (( max > 90 )) && max=90
  echo "fast_study: $label: $n frames, starts 0..$last step $step, $max frames each" >&2
  for p in "${policies[@]}"; do
    for (( k = 0; k < starts; ++k )); do
      s=$(( k * step ))
      run="$out/runs/$label/$p/s$s"
      rm -rf "$run"
      mkdir -p "$(dirname "$run")"
      limit=(--max-frames "$max")
      (( s == 0 )) && limit=()
      "$bin" run "$seq" --out "$run" --deterministic --config "$out/$p.yaml" --quiet --start "$s" "${limit[@]}" \
        2> "$run.stderr" || true
      if (( s == 0 )) && [[ -f "$seq/groundtruth.txt" && -s "$run/trajectory.txt" ]]; then
        "$bin" eval "$run/trajectory.txt" "$seq/groundtruth.txt" --json > "$run/ate.json" 2>> "$run.stderr" || rm -f "$run/ate.json"
      fi
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$seq" "$kind" "$note" "$p" "$s" "$max" "$run" >> "$manifest"
    done
  done
  # Accuracy on equal terms: every policy's start-0 poses at the timestamps fixed has a pose for
  # (a policy that tracks more frames would otherwise be judged on a longer, harder flight).
  fixed_traj="$out/runs/$label/fixed/s0/trajectory.txt"
  if [[ -f "$seq/groundtruth.txt" && -s "$fixed_traj" ]]; then
    for p in "${policies[@]}"; do
      run="$out/runs/$label/$p/s0"
      [[ -s "$run/trajectory.txt" ]] || continue
      awk 'NR == FNR { if ($1 !~ /^#/) keep[$1] = 1; next } $1 ~ /^#/ || ($1 in keep)' \
        "$fixed_traj" "$run/trajectory.txt" > "$run/trajectory_on_fixed_frames.txt"
      "$bin" eval "$run/trajectory_on_fixed_frames.txt" "$seq/groundtruth.txt" --json > "$run/ate_on_fixed_frames.json" \
        2>> "$run.stderr" || rm -f "$run/ate_on_fixed_frames.json"
    done
  fi
  for (( k = 1; k <= timing_repeats; ++k )); do
    for p in "${policies[@]}"; do
      run="$out/runs/$label/$p/timing$k"
      rm -rf "$run"
      "$bin" run "$seq" --out "$run" --deterministic --config "$out/$p.yaml" --quiet 2> "$run.stderr" || true
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$seq" "$kind" "$note" "$p" "timing" "0" "$run" >> "$manifest"
    done
  done
done
t_runs=$(( $(date +%s) - t_begin ))

python3 - "$manifest" "$out" "$t_runs" <<'PY'
import csv, json, math, os, sys
from collections import OrderedDict

manifest, out, t_runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
POLICIES = ["fixed", "adaptive", "ethz", "orb-grid"]
flights = OrderedDict()
for line in open(manifest):
    label, seq, kind, note, policy, start, max_frames, run = line.rstrip("\n").split("\t")
    f = flights.setdefault(label, {"label": label, "sequence": seq, "kind": kind, "note": note, "policies": OrderedDict()})
    if kind == "absent":
        continue
    if start == "timing":
        f.setdefault("timing", {}).setdefault(policy, []).append(run)
        continue
    f["policies"].setdefault(policy, []).append({"start": int(start), "max_frames": int(max_frames), "run": run})

def load_rows(run):
    try:
        return list(csv.DictReader(open(os.path.join(run, "frames.csv"))))
    except OSError:
        return []

def summarise(policy_runs):
    starts = []
    full = None
    for r in policy_runs:
        rows = load_rows(r["run"])
        # The first frame with a pose (run.json init_frame; frame indices are the input's).
        try:
            init_frame = json.load(open(os.path.join(r["run"], "run.json")))["init_frame"]
        except (OSError, KeyError, ValueError):
            init_frame = -1
        first_pose = next((i for i, row in enumerate(rows) if int(row["frame"]) == init_frame), None)
        ok = first_pose is not None and first_pose < r["max_frames"]
        t_init = float(rows[first_pose]["t"]) - float(rows[0]["t"]) if ok else None
        starts.append({"start": r["start"], "frames": len(rows), "initialised": ok,
                       "init_frame": int(rows[first_pose]["frame"]) if first_pose is not None else None,
                       "time_to_init_s": t_init})
        if r["start"] == 0:
            full = (r, rows, first_pose)
    res = {"starts": starts, "init_success": sum(s["initialised"] for s in starts), "init_runs": len(starts)}
    times = [s["time_to_init_s"] for s in starts if s["initialised"]]
    res["mean_time_to_init_s"] = sum(times) / len(times) if times else None
    r, rows, first_pose = full
    n = max(1, len(rows))
    res["frames"] = len(rows)
    res["levels"] = [{"extracted": sum(int(x[f"corners_{l}"]) for x in rows) / n,
                      "tracked": sum(int(x[f"found_{l}"]) for x in rows) / n} for l in range(4)]
    after = [x["status"] for x in rows[first_pose:]] if first_pose is not None else []
    m = len(after)
    res["after_init_frames"] = m
    for st in ("good", "dodgy", "lost"):
        res[st] = after.count(st) / m if m else None
    try:
        j = json.load(open(os.path.join(r["run"], "run.json")))
        res["tracked_frames"] = j["tracked_frames"]
        res["median_ms"] = j["tracking_ms"]["median"]
        res["p95_ms"] = j["tracking_ms"]["p95"]
    except (OSError, KeyError, ValueError):
        res["tracked_frames"], res["median_ms"], res["p95_ms"] = 0, None, None
    try:
        a = json.load(open(os.path.join(r["run"], "ate.json")))
        res["ate_rmse_m"], res["gt_path_length_m"], res["ate_matched"] = a["ate_rmse_m"], a["gt_path_length_m"], a["matched"]
    except (OSError, KeyError, ValueError):
        res["ate_rmse_m"] = res["gt_path_length_m"] = res["ate_matched"] = None
    try:
        a = json.load(open(os.path.join(r["run"], "ate_on_fixed_frames.json")))
        res["ate_on_fixed_frames_m"], res["ate_on_fixed_frames_matched"] = a["ate_rmse_m"], a["matched"]
    except (OSError, KeyError, ValueError):
        res["ate_on_fixed_frames_m"] = res["ate_on_fixed_frames_matched"] = None
    return res

def median(v):
    v = sorted(v)
    return None if not v else (v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2]))

for f in flights.values():
    for p, runs in f["policies"].items():
        f["policies"][p] = summarise(runs)
    # Tracking time from the interleaved whole-flight runs (the start-0 run's own median is kept
    # as start0_median_ms).
    for p, runs in f.pop("timing", {}).items():
        per_run = []
        for run in runs:
            ms = [float(x["tracking_ms"]) for x in load_rows(run) if x["status"] in ("good", "dodgy")]
            if ms:
                per_run.append(median(ms))
        r = f["policies"][p]
        r["start0_median_ms_all_frames"] = r.pop("median_ms")
        r["timing_run_medians_ms"] = per_run
        r["median_ms"] = min(per_run) if per_run else None
    base = f["policies"].get("fixed", {}).get("median_ms")
    for r in f["policies"].values():
        r["extra_ms_vs_fixed"] = r["median_ms"] - base if base is not None and r.get("median_ms") is not None else None

def fmt(v, spec, none="–"):
    return none if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)

lines = ["| flight | policy | init | mean time to init (s) | tracked/extracted L0 | L1 | L2 | L3 | good | dodgy | lost | "
         "tracked frames | ATE / path (m) | ATE on fixed's frames (m) | median ms | extra ms |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for f in flights.values():
    if f["kind"] == "absent":
        lines.append(f"| {f['label']} | – | {f['note']} |" + " |" * 13)
        continue
    for p in POLICIES:
        r = f["policies"].get(p)
        if r is None:
            continue
        lv = [f"{x['tracked']:.0f}/{x['extracted']:.0f}" for x in r["levels"]]
        ate = "–" if r["ate_rmse_m"] is None else f"{r['ate_rmse_m']:.3f} / {r['gt_path_length_m']:.2f}"
        lines.append(f"| {f['label']} | {p} | {r['init_success']}/{r['init_runs']} | {fmt(r['mean_time_to_init_s'], '.2f')} | "
                     f"{' | '.join(lv)} | {fmt(r['good'], '.2f')} | {fmt(r['dodgy'], '.2f')} | {fmt(r['lost'], '.2f')} | "
                     f"{r['tracked_frames']}/{r['frames']} | {ate} | {fmt(r['ate_on_fixed_frames_m'], '.3f')} | {fmt(r['median_ms'], '.2f')} | "
                     f"{fmt(r['extra_ms_vs_fixed'], '+.2f')} |")
notes = [
    "",
    "init: starts (of " + str(next((r['init_runs'] for f in flights.values() for r in f['policies'].values()), 0)) +
    ") with a pose within the run's frames; mean time to init over the successful starts (t of the first pose - t of the start frame).",
    "tracked/extracted: mean per frame of the start-0 run over all its frames (found by the patch search / FAST corners given to the tracker).",
    "good/dodgy/lost: fractions of the start-0 run's frames from its first pose on. ATE / path: Sim(3)-aligned RMSE of the start-0 run "
    "over its poses / length of the ground-truth path they cover (crazyflie ground truth is the drone's own drifting EKF). "
    "ATE on fixed's frames: the same, over only the frames the fixed policy has a pose for (accuracy on equal terms).",
    "median ms: median System::process time of the frames with a pose (good or dodgy; mapping inline, --deterministic), the "
    "fastest of the interleaved timing runs (load from other processes only adds time); extra ms: minus fixed's on the same flight.",
    f"Flights: " + "; ".join(f"{f['label']} ({f['note']})" for f in flights.values()) + ".",
    f"Run time of the study: {t_runs} s.",
]
# Say so when the start frames' initialisation does not depend on the policy at all.
same = [f["label"] for f in flights.values() if f["kind"] != "absent" and len(f["policies"]) > 1 and
        len({tuple(s["init_frame"] for s in r["starts"]) for r in f["policies"].values()}) == 1]
if same:
    notes.insert(1, "Initialisation frames are identical for every policy on " + ", ".join(same) +
                 ": the initialiser's corners are not FAST's (tracking/initialiser.hpp: goodFeaturesToTrack + KLT trails).")
table = "\n".join(lines + notes) + "\n"
open(os.path.join(out, "fast_study.md"), "w").write(table)
json.dump({"flights": list(flights.values()), "run_time_s": t_runs}, open(os.path.join(out, "fast_study.json"), "w"), indent=2)
print(table)

# Fig. 4 per flight, as two panels with their own linear axes (the counts differ ~100x between
# extracted and tracked): FAST corners extracted (top) and points tracked (bottom), one group per
# pyramid level, one bar per policy in each group, the value on each bar.
COLOURS = {"fixed": "#2b4c8c", "adaptive": "#c0392b", "ethz": "#2e8b57", "orb-grid": "#b8860b"}
def esc(s):
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
def nice_max(v):
    if v <= 0:
        return 1
    e = 10 ** math.floor(math.log10(v))
    for m in (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10):
        if m * e >= v * 1.08:
            return m * e
    return 10 * e
W, H = 960, 700
ml, mr = 80, 20
panels = [("extracted", "FAST corners extracted per frame", 70), ("tracked", "map points tracked per frame", 370)]
PH = 230
for f in flights.values():
    if f["kind"] == "absent":
        continue
    pol = [p for p in POLICIES if p in f["policies"]]
    pw = W - ml - mr
    gw = pw / 4
    bw = gw * 0.8 / len(pol)
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="DejaVu Sans, sans-serif">',
         f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="{W/2}" y="24" text-anchor="middle" font-size="17" font-weight="bold">FAST corners per pyramid level: {esc(f["label"])}</text>',
         f'<text x="{W/2}" y="44" text-anchor="middle" font-size="12" fill="#444">{esc(f["note"])}; mean per frame over the whole flight (start-0 run)</text>']
    for key, title, top in panels:
        vmax = nice_max(max(f["policies"][p]["levels"][l][key] for p in pol for l in range(4)))
        y = lambda v: top + PH - PH * v / vmax
        s.append(f'<text x="{ml}" y="{top-8}" font-size="13" font-weight="bold">{title}</text>')
        for i in range(6):
            v = vmax * i / 5
            s.append(f'<line x1="{ml}" x2="{W-mr}" y1="{y(v):.1f}" y2="{y(v):.1f}" stroke="#e2e2e2"/>')
            s.append(f'<text x="{ml-6}" y="{y(v)+4:.1f}" text-anchor="end" font-size="11">{v:g}</text>')
        for l in range(4):
            gx = ml + l * gw + gw * 0.1
            for k, p in enumerate(pol):
                v = f["policies"][p]["levels"][l][key]
                x = gx + k * bw
                s.append(f'<rect x="{x:.1f}" y="{y(v):.1f}" width="{bw-2:.1f}" height="{top+PH-y(v):.1f}" fill="{COLOURS[p]}"/>')
                s.append(f'<text x="{x+(bw-2)/2:.1f}" y="{y(v)-4:.1f}" font-size="10" text-anchor="middle">{v:.0f}</text>')
            s.append(f'<text x="{ml + l*gw + gw/2:.1f}" y="{top+PH+17}" text-anchor="middle" font-size="13">Level {l}</text>')
        s.append(f'<line x1="{ml}" x2="{W-mr}" y1="{top+PH}" y2="{top+PH}" stroke="black"/>')
    lx = ml
    for p in pol:
        r = f["policies"][p]
        s.append(f'<rect x="{lx}" y="{H-32}" width="16" height="16" fill="{COLOURS[p]}"/>')
        s.append(f'<text x="{lx+22}" y="{H-19}" font-size="12">{p} (init {r["init_success"]}/{r["init_runs"]}, good {fmt(r["good"], ".2f")})</text>')
        lx += 215
    s.append("</svg>")
    name = "fig4_" + f["label"]
    svg_path = os.path.join(out, name + ".svg")
    open(svg_path, "w").write("\n".join(s) + "\n")
    open(os.path.join(out, name + ".html"), "w").write(
        f'<!doctype html><html><body style="margin:0;overflow:hidden"><img src="{name}.svg" width="{W}" height="{H}"></body></html>\n')
open(os.path.join(out, "fig_size.txt"), "w").write(f"{W},{H}\n")
PY

# SVG -> PNG with headless chromium (the SVG stays).
size=$(cat "$out/fig_size.txt")
chromium_bin=$(command -v chromium || true)
for html in "$out"/fig4_*.html; do
  [[ -f "$html" ]] || continue
  png="${html%.html}.png"
  if [[ -n "$chromium_bin" ]]; then
    "$chromium_bin" --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update \
      --disable-sync --no-first-run --hide-scrollbars --screenshot="$(realpath -m "$png")" --window-size="$size" \
      "file://$(realpath "$html")" >/dev/null 2>&1 || echo "fast_study: chromium failed on $html; kept the SVG" >&2
  fi
  rm -f "$html"
done
[[ -n "$chromium_bin" ]] || echo "fast_study: chromium not found: charts left as SVG only ($out/fig4_*.svg)" >&2
echo "fast_study: $out/fast_study.md, $out/fast_study.json, $out/fig4_*.{svg,png} ($(( $(date +%s) - t_begin )) s)" >&2
