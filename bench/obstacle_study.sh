#!/usr/bin/env bash
# Obstacle-method comparison (issue 8; seed paper 001_8a1f03e4b69e2bad.txt, which finds Lee et
# al. 2011 "both ineffective and computationally intensive" next to PTAM): Lee et al. with MOPS
# outlines, its contour variant, and the PTAM-based detector of this project, on the same frames.
#
# Usage: bench/obstacle_study.sh OUT_DIR
# Writes OUT_DIR/obstacle_study.md (the tables), OUT_DIR/obstacle_study.json (every number),
# OUT_DIR/obstacle_study.svg (time and error per method), and OUT_DIR/runs/<sequence>/<method>/
# (the raw outputs, each with *.json evaluations and a log).
#
# Environment:
#   AEROPTAM_BIN        the aeroptam binary (default build/release/bin/aeroptam)
#   AEROPTAM_SIM_CACHE  where simulated flights are rendered once and reused (default .cache/sim,
#                       shared with bench/fast_study.sh; delete a folder to re-render it)
#   AEROPTAM_DATA_DIR   the real clips (default ../shared/data)
#   LEE_MAX_PAIRS       pairs per Lee run, 0 = the whole sequence (default 0)
#   PTAM_MAX_FRAMES     frames per PTAM run, 0 = all (default 0)
# Needs python3 (standard library only) for the tables and the figure.
#
# What runs (about 5-6 minutes on the 2-core dev machine, rendering included; see the md):
#   simulated, 640x360 @ 30 Hz: meeting-room approach-chairs (normal and dim light), atrium
#   pillars-pass (normal light); Lee pairs 5 frames apart (0.17 s), not overlapping.
#   real, with mocap: tum_fr1_xyz_37 (30 Hz, pairs 5 apart), tum_fr2_desk_20 (~10 Hz, pairs 2
#   apart: the same ~0.2 s).
#   PTAM: `aeroptam run --deterministic` (mapping inline: reproducible; its per-frame time then
#   includes the keyframe frames' mapping, see the md). Lee: `aeroptam lee --variant mops|contours`.
#   Evaluation: `aeroptam eval-points` (both methods), `aeroptam eval-obstacles` (PTAM warnings;
#   tried on the Lee output as well, to record why it cannot take it).
set -euo pipefail
out_arg=${1:?usage: bench/obstacle_study.sh OUT_DIR}
mkdir -p "$out_arg"
out=$(cd "$out_arg" && pwd)
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
cache=${AEROPTAM_SIM_CACHE:-.cache/sim}
data=${AEROPTAM_DATA_DIR:-../shared/data}
max_pairs=${LEE_MAX_PAIRS:-0}
max_frames=${PTAM_MAX_FRAMES:-0}
[[ -x "$bin" ]] || { echo "obstacle_study: no aeroptam binary at $bin (build first, or set AEROPTAM_BIN)" >&2; exit 1; }
mkdir -p "$cache" "$out/runs"
start_all=$(date +%s)
load_start=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "?")

# name | kind | source (scene light flight, or data folder) | Lee pair gap
sequences=(
  "meeting-room_normal_approach-chairs|sim|meeting-room normal approach-chairs|5"
  "meeting-room_dim_approach-chairs|sim|meeting-room dim approach-chairs|5"
  "atrium_normal_pillars-pass|sim|atrium normal pillars-pass|5"
  "tum_fr1_xyz_37|real|tum_fr1_xyz_37|5"
  "tum_fr2_desk_20|real|tum_fr2_desk_20|2"
)

timed() {  # timed LOG CMD...: runs CMD, appends its output to LOG, prints the wall seconds
  local log=$1; shift
  local t0 t1
  t0=$(date +%s.%N)
  if "$@" >>"$log" 2>&1; then t1=$(date +%s.%N); echo "$t0 $t1" | awk '{printf "%.1f", $2 - $1}'; return 0; fi
  t1=$(date +%s.%N); echo "$t0 $t1" | awk '{printf "%.1f", $2 - $1}'; return 1
}

manifest="$out/runs/manifest.txt"
: > "$manifest"
for entry in "${sequences[@]}"; do
  IFS='|' read -r name kind src gap <<<"$entry"
  if [[ $kind == sim ]]; then
    read -r scene light flight <<<"$src"
    seq="$cache/$name"
    if [[ ! -f "$seq/frames.txt" || ! -f "$seq/obstacles.yaml" ]]; then
      echo "obstacle_study: rendering $name" >&2
      rm -rf "$seq.tmp"
      "$bin" simulate --scene "$scene" --light "$light" --flight "$flight" --out "$seq.tmp" --quiet >/dev/null
      rm -rf "$seq"
      mv "$seq.tmp" "$seq"
    fi
  else
    seq="$data/$src"
    if [[ ! -f "$seq/frames.txt" ]]; then
      echo "obstacle_study: $seq not found, skipping $name" >&2
      continue
    fi
  fi
  seq=$(cd "$seq" && pwd)
  dir="$out/runs/$name"
  rm -rf "$dir"
  mkdir -p "$dir"
  echo "obstacle_study: $name" >&2

  # PTAM + our perception.
  ptam="$dir/ptam"
  args=(run "$seq" --out "$ptam" --deterministic --quiet)
  [[ $max_frames -gt 0 ]] && args+=(--max-frames "$max_frames")
  mkdir -p "$ptam"
  s=$(timed "$ptam/log.txt" "$bin" "${args[@]}") || echo "obstacle_study: PTAM run failed on $name (see $ptam/log.txt)" >&2
  echo "$name ptam run_s $s" >> "$manifest"
  ref_args=()
  [[ $kind == real ]] && ref_args=(--reference "$ptam")
  "$bin" eval-points "$ptam" "$seq" --json "${ref_args[@]}" > "$ptam/points.json" 2>> "$ptam/log.txt" || echo '{}' > "$ptam/points.json"
  if [[ $kind == sim ]]; then
    "$bin" eval-obstacles "$ptam" "$seq" --json > "$ptam/warnings.json" 2>> "$ptam/log.txt" || echo '{}' > "$ptam/warnings.json"
  fi

  # Lee et al., both variants, on non-overlapping pairs `gap` frames apart.
  for variant in mops contours; do
    lee="$dir/lee_$variant"
    mkdir -p "$lee"
    args=(lee "$seq" --out "$lee" --variant "$variant" --pair-gap "$gap")
    [[ $max_pairs -gt 0 ]] && args+=(--max-pairs "$max_pairs")
    s=$(timed "$lee/log.txt" "$bin" "${args[@]}") || echo "obstacle_study: Lee ($variant) failed on $name (see $lee/log.txt)" >&2
    echo "$name lee_$variant run_s $s" >> "$manifest"
    "$bin" eval-points "$lee" "$seq" --json "${ref_args[@]}" > "$lee/points.json" 2>> "$lee/log.txt" || echo '{}' > "$lee/points.json"
    if [[ $kind == sim ]]; then
      # eval-obstacles needs warnings.jsonl, which `aeroptam lee` does not write: keep its answer.
      if "$bin" eval-obstacles "$lee" "$seq" --json > "$lee/warnings.json" 2> "$lee/eval_obstacles_error.txt"; then :; else
        echo '{}' > "$lee/warnings.json"
      fi
    fi
  done
  echo "$name kind $kind" >> "$manifest"
  echo "$name seq $seq" >> "$manifest"
  echo "$name gap $gap" >> "$manifest"
done
end_all=$(date +%s)
echo "all total_s $((end_all - start_all))" >> "$manifest"
echo "all load_start $load_start" >> "$manifest"
echo "all load_end $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "?")" >> "$manifest"

python3 - "$out" "$max_pairs" "$max_frames" "$bin" <<'PY'
import json, os, sys, datetime, platform

out, max_pairs, max_frames, binary = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
runs = os.path.join(out, "runs")
man = {}
order = []
for line in open(os.path.join(runs, "manifest.txt")):
    parts = line.split()
    if len(parts) < 3:
        continue
    name, key, val = parts[0], parts[1], " ".join(parts[2:])
    if name != "all" and name not in order:
        order.append(name)
    man.setdefault(name, {})[key] = val

METHODS = [("ptam", "PTAM (ours)"), ("lee_mops", "Lee-MOPS"), ("lee_contours", "Lee-contours")]

def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except Exception:
        return {}

results = []
for name in order:
    kind = man[name].get("kind", "?")
    for key, label in METHODS:
        d = os.path.join(runs, name, key)
        r = {"sequence": name, "kind": kind, "method": key, "label": label, "run_s": None}
        r["points"] = load(os.path.join(d, "points.json"))
        r["warnings"] = load(os.path.join(d, "warnings.json"))
        err = os.path.join(d, "eval_obstacles_error.txt")
        r["eval_obstacles_error"] = open(err).read().strip() if os.path.exists(err) else ""
        results.append(r)
# run times from the manifest ("<name> <method> run_s <s>")
for line in open(os.path.join(runs, "manifest.txt")):
    p = line.split()
    if len(p) == 4 and p[2] == "run_s":
        for r in results:
            if r["sequence"] == p[0] and r["method"] == p[1]:
                r["run_s"] = float(p[3]) if p[3] else None
total_s = float(man.get("all", {}).get("total_s", "nan"))

def f(x, nd=2, dash="-"):
    return dash if x is None or (isinstance(x, float) and x != x) else f"{x:.{nd}f}"

def err_cell(s):
    if not s or not s.get("count"):
        return "-"
    return f"{s['median']:.3f} / {s['p90']:.3f} ({s['count']})"

def stage(p, name, stat="median_ms"):
    for t in p.get("times", []):
        if t["stage"] == name:
            return t[stat]
    return None

L = []
L.append("# Obstacle methods compared: Lee et al. 2011 (MOPS, contours) and PTAM (issue 8)")
L.append("")
L.append(f"Generated by `bench/obstacle_study.sh` on {datetime.date.today()} ({platform.node()}, "
         f"{os.cpu_count()} cores), `{binary}`; whole study {total_s:.0f} s wall time including rendering. "
         f"Lee pairs per run: {'all' if max_pairs == 0 else max_pairs}; PTAM frames per run: "
         f"{'all' if max_frames == 0 else max_frames}. Load average (1, 5, 15 min) at the start "
         f"{man.get('all', {}).get('load_start', '?')}, at the end {man.get('all', {}).get('load_end', '?')}: "
         "on a shared machine the times are indicative. Definitions and caveats below the tables.")
L.append("")
L.append("## Matches, point accuracy, obstacles")
L.append("")
L.append("Point errors are median / p90 in metres (number of points). *One Sim(3)*: PTAM's points as it delivers them, "
         "one similarity for the whole run (its drift counts). *True pose + scale*: each pair's (Lee) or frame's / "
         "keyframe's (PTAM) points placed with the ground-truth pose and the true local scale, which is how Lee "
         "is evaluated (it has no scale of its own). *rel.*: median of error / distance from the camera the point "
         "was measured from.")
L.append("")
L.append("| sequence | method | frames / pairs with a result | matches per frame / pair: attempted -> found (ratio) | "
         "obstacle points, one Sim(3) | obstacle points, true pose + scale | map points, one Sim(3) | "
         "map points, true pose + scale | trajectory ATE, m | true obstacles found | detections on a true obstacle |")
L.append("|---|---|---|---|---|---|---|---|---|---|---|")
for r in results:
    p = r["points"]
    if not p:
        L.append(f"| {r['sequence']} | {r['label']} | failed (see runs/{r['sequence']}/{r['method']}/log.txt) | | | | | | |")
        continue
    lee = p.get("method") == "lee"
    unit = "pairs" if lee else "frames"
    res = f"{p['units_with_result']} / {p['units']} {unit}"
    if lee and p.get("pairs_skipped_baseline"):
        res += f" ({p['pairs_skipped_baseline']} below the min. true baseline)"
    m = f"{p['mean_attempted']:.0f} -> {p['mean_found']:.0f} ({p['inlier_ratio']:.2f})"
    if lee and p.get("mean_mops_putative", 0) > 0:
        m += f"; MOPS {p['mops_inlier_ratio']:.2f}, SIFT {p['sift_inlier_ratio']:.2f}"
    ref = p.get("reference")
    def pct(a, b):
        return f"{a} / {b}" + (f" ({100 * a / b:.0f}%)" if b else "")
    on = "-" if ref != "scene" else pct(p['detections_on_obstacle'], p['detections'])
    found = "-" if ref != "scene" else f"{len(p['found'])} / {len(p['relevant'])}"
    if ref == "scene" and not lee:
        on += "; true pose + scale: " + pct(p.get('detections_on_obstacle_local', 0), p.get('detections_local', 0))
        found += f"; true pose + scale: {len(p.get('found_local', []))} / {len(p['relevant'])}"
    def rel(st):
        return f"; rel. {100 * st['median']:.1f}%" if st and st.get("count") else ""
    if lee:
        near_g = "-"
        near_l = err_cell(p.get("obstacle_nearest_error_m")) + rel(p.get("obstacle_nearest_relative_error"))
        mp_g, mp_l = "-", "-"
    elif ref == "reference_map":
        near_g = near_l = mp_g = mp_l = "reference"
    else:
        near_g = err_cell(p.get("obstacle_nearest_error_m"))
        near_l = err_cell(p.get("obstacle_nearest_error_local_m")) + rel(p.get("obstacle_nearest_relative_error_local"))
        mp_g, mp_l = err_cell(p.get("map_points_error_m")), err_cell(p.get("map_points_error_local_m"))
    ate = "-" if lee else f(p.get("ate_rmse_m"), 3)
    L.append(f"| {r['sequence']} | {r['label']} | {res} | {m} | {near_g} | {near_l} | {mp_g} | {mp_l} | {ate} | {found} | {on} |")
L.append("")
L.append("## Warnings, 3 s time-to-collision rule (simulated flights)")
L.append("")
L.append("| sequence | method | rule | close approaches warned | lead time, median s | false-warning frames |")
L.append("|---|---|---|---|---|---|")
for r in results:
    if r["kind"] != "sim":
        continue
    p = r["points"]
    if r["method"] == "ptam":
        w = r["warnings"]
        if w:
            L.append(f"| {r['sequence']} | {r['label']} | warnings.jsonl (`eval-obstacles`) | {w['warned']} / {w['approaches']} | "
                     f"{f(w['median_lead_s']) if w['warned'] else '-'} | {w['false_frames']} / {w['frames']} ({100 * w['false_fraction']:.1f}%) |")
        continue
    for key, rule in (("own_warnings", "own: d x (t1 - t0) < 3 s"), ("oracle_warnings", "oracle: true scale + speed")):
        w = p.get(key)
        if not w:
            continue
        L.append(f"| {r['sequence']} | {r['label']} | {rule} | {w['warned']} / {w['approaches']} | "
                 f"{f(w['median_lead_s']) if w['warned'] else '-'} | {w['false_frames']} / {w['frames']} ({100 * w['false_fraction']:.1f}%) |")
lee_err = next((r["eval_obstacles_error"] for r in results if r["method"].startswith("lee") and r["eval_obstacles_error"]), "")
if lee_err:
    L.append("")
    L.append(f"`aeroptam eval-obstacles` on an `aeroptam lee` folder: `{lee_err}`")
L.append("")
L.append("## Time per frame (PTAM) and per pair (Lee), ms")
L.append("")
L.append("| sequence | method | per | median | p95 | mean | MOPS detect + describe | contours | SIFT (2 frames) | "
         "matching MOPS + SIFT | homography | triangulation | outlines + types | decisions per s at the median |")
L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in results:
    p = r["points"]
    if not p:
        continue
    if p.get("method") == "lee":
        tot = stage(p, "total")
        def s2(a, b):
            x, y = stage(p, a), stage(p, b)
            return None if x is None or y is None else x + y
        cells = [f(tot, 1), f(stage(p, "total", "p95_ms"), 1), f(stage(p, "total", "mean_ms"), 1),
                 f(s2("mops_detect", "mops_describe"), 1), f(stage(p, "contours"), 1), f(stage(p, "sift"), 1),
                 f(s2("matching_mops", "matching_sift"), 1), f(stage(p, "homography"), 1),
                 f(stage(p, "triangulation"), 1), f(s2("outlines", "classification"), 1),
                 f(1000.0 / tot if tot else None, 1)]
        L.append(f"| {r['sequence']} | {r['label']} | pair | " + " | ".join(cells) + " |")
    else:
        tot = stage(p, "tracking_tracked")
        cells = [f(tot, 1), f(stage(p, "tracking_tracked", "p95_ms"), 1), f(stage(p, "tracking_tracked", "mean_ms"), 1)]
        L.append(f"| {r['sequence']} | {r['label']} | tracked frame (tracking + perception + inline mapping; "
                 f"all frames: median {f(stage(p, 'tracking'), 1)}) | " + " | ".join(cells)
                 + " | - | - | - | - | - | - | - | " + f(1000.0 / tot if tot else None, 0) + " |")
L.append("")
L.append("Stage medians are taken per stage, so they do not add up to the total's median. The MOPS (or contour) task runs "
         "in parallel with the SIFT task in `aeroptam lee`, so its time is hidden behind SIFT's.")
L.append("")
L.append("## True obstacles near the flight, and which each method found")
L.append("")
for name in order:
    rs = [r for r in results if r["sequence"] == name and r["points"].get("reference") == "scene"]
    if not rs:
        continue
    # The relevant set depends on the time span a method covers; list each.
    for r in rs:
        p = r["points"]
        names = p.get("relevant_names", [])
        variants = [("found", "")] if p.get("method") == "lee" else [("found", ", one Sim(3)"), ("found_local", ", true pose + scale")]
        for key, suffix in variants:
            found = set(p.get(key, []))
            cells = [f"**{n}**" if i in found else n for i, n in zip(p.get("relevant", []), names)]
            L.append(f"- {name}, {r['label']}{suffix}: " + (", ".join(cells) if cells else "none near") + " (found in bold)")
L.append("")
L.append("## Definitions")
L.append("")
L.append("""- **Matches.** PTAM: map points the tracker searched for per frame (all pyramid levels, frames.csv
  `attempted_*`) -> found (`found_*`), over the frames where it searched. Lee: putative matches per pair
  (MOPS after the outlier distance test + SIFT after the ratio test) -> triangulated (in front of both
  views, reprojection and parallax gates), from lee_pairs.csv; MOPS and SIFT ratios apart.
- **Point error, simulator.** Distance from a point, brought into the world frame, to the nearest surface
  of any object of obstacles.yaml (floor and ceiling included; `eval-points --json` also gives the distance
  to obstacle surfaces only). PTAM: map points (map.ply) and the obstacles' nearest points
  (obstacles.jsonl) mapped by the Sim(3) alignment of trajectory.txt to groundtruth.txt (`eval::evaluate`,
  S_gt_est). Lee: `aeroptam lee` writes, per obstacle, only the centre and the nearest triangulated member,
  in the first view's camera frame in units of its estimated baseline; the nearest members are mapped with
  the *ground-truth* pose of the first view and scaled by the *true* baseline |C_gt(t1) - C_gt(t0)|. This
  gives Lee a known metric scale and pose (the real method has neither): only its own triangulation is
  measured. Pairs with a true baseline under 2 cm (take-off, hover) are skipped and counted.
- **PTAM with the same benefit ("true pose + scale").** A PTAM obstacle of the frame at t goes through
  that frame's estimated pose (trajectory.txt) into the camera, is scaled by the local scale
  |C_gt(t+0.5 s) - C_gt(t-0.5 s)| / |C_est(t+0.5 s) - C_est(t-0.5 s)| (tracked poses nearest those times)
  and is placed with the ground-truth pose at t; a map point the same way through its source keyframe
  (final pose from keyframes.txt, time t of the keyframe). Times with a true chord under 2 cm are skipped.
  This removes the drift of the run, as Lee's per-pair alignment does.
- **Point error, real clips.** No scene geometry: the reference is PTAM's map aligned to the mocap
  trajectory by Sim(3), and a Lee point's error is its distance to the nearest reference point (a lower
  bound of the true error, limited by the reference's sparsity: `reference_spacing_m` in the json; PTAM's
  own ATE on these clips is a few mm). PTAM is the reference there, so it has no point error of its own.
- **True obstacles found.** A true obstacle (obstacle: true in obstacles.yaml) is *relevant* when, at some
  ground-truth frame in the span the method covered, its surface point nearest to the camera is within
  2 m and projects into the image; it is *found* when the centre of some detected obstacle (any frame or
  pair, world frame) lies inside its axis-aligned bounds grown by 0.25 m. *Detections on a true obstacle*:
  detected centres (over all frames / pairs) inside some obstacle's grown bounds.
- **Warnings.** The rule of the perception module: warn while an obstacle's centre is closer than 3 s x the
  speed (same units). PTAM: its warnings.jsonl through `aeroptam eval-obstacles` (recall of true close
  approaches, true TTC < 3 s; lead time to the closest frame; false-warning frames where the true TTC is
  above 4.5 s). `aeroptam lee` writes no warnings.jsonl (no speed, no obstacle ids, no TTC in its
  obstacles.jsonl), so eval-obstacles cannot take it; `eval-points` applies the rule per pair instead, with
  the same truth bookkeeping (`eval::evaluate_warnings`): *own* uses only Lee's output (speed = 1 baseline
  per (t1 - t0), distance in baselines from the first view: d x (t1 - t0) < 3 s); *oracle* uses the true
  scale and the true horizontal speed. A warned pair holds until the next pair; processing time is not
  added (a real Lee would decide one pair-processing time later: 90-520 ms here).
- **Time.** Wall-clock ms on this machine. PTAM: `tracking_ms` of frames.csv over the frames tracked
  (status good or dodgy; the median over all frames, lost ones with their relocalisation attempts
  included, is given beside it), the whole `System::process` call:
  tracking, obstacle perception and, in these `--deterministic` runs, the keyframe frames' mapping
  (inline), which is what drives p95 and the mean; perception is not timed apart there (README: 0.1-1.5 ms
  per frame in bench/). Lee: lee_pairs.csv per stage, per pair (both frames' features are computed for every
  pair). "Decisions per s": one obstacle update per tracked frame (PTAM) or per pair (Lee).""")
L.append("")
# A few plain facts for the conclusion.
facts = []
for name in order:
    rs = {r["method"]: r["points"] for r in results if r["sequence"] == name and r["points"]}
    if "ptam" not in rs:
        continue
    pt = stage(rs["ptam"], "tracking_tracked")
    for key in ("lee_mops", "lee_contours"):
        if key in rs and pt:
            lt = stage(rs[key], "total")
            lm, pm = stage(rs[key], "total", "mean_ms"), stage(rs["ptam"], "tracking_tracked", "mean_ms")
            if lt:
                facts.append(f"{name}: {dict(METHODS)[key]} {lt:.0f} ms per pair vs PTAM {pt:.1f} ms per tracked frame "
                             f"(x{lt / pt:.0f}); means, PTAM's with its inline mapping: {lm:.0f} vs {pm:.1f} ms (x{lm / pm:.0f})")
if facts:
    L.append("## Time ratios")
    L.append("")
    for x in facts:
        L.append(f"- {x}")
    L.append("")
open(os.path.join(out, "obstacle_study.md"), "w").write("\n".join(L) + "\n")
json.dump({"total_s": total_s, "max_pairs": max_pairs, "max_frames": max_frames, "results": results},
          open(os.path.join(out, "obstacle_study.json"), "w"), indent=1)

# Figure: median time per frame / pair (log scale) and median obstacle-point error, per sequence.
colors = {"ptam": "#1b7837", "lee_mops": "#c51b7d", "lee_contours": "#e08214"}
W, rowh, left = 900, 22, 230
seqs = order
H = 90 + len(seqs) * (3 * rowh + 14) * 1
def panel(x0, width, title, values, log, unit):
    import math
    svg = [f'<text x="{x0}" y="40" font-size="14" font-weight="bold">{title}</text>']
    vals = [v for v in values.values() if v and v > 0]
    if not vals:
        return svg
    vmax = max(vals)
    vmin = min(vals)
    y = 60
    for s in seqs:
        svg.append(f'<text x="{x0}" y="{y + 12}" font-size="11">{s}</text>')
        y += 14
        for key, label in METHODS:
            v = values.get((s, key))
            if v and v > 0:
                if log:
                    lo = math.log10(vmin) - 0.3
                    frac = (math.log10(v) - lo) / (math.log10(vmax) - lo)
                else:
                    frac = v / vmax
                w = max(1, frac * (width - 120))
                svg.append(f'<rect x="{x0}" y="{y}" width="{w:.1f}" height="{rowh - 6}" fill="{colors[key]}"/>')
                svg.append(f'<text x="{x0 + w + 4:.1f}" y="{y + 12}" font-size="10">{v:.3g} {unit}</text>')
            else:
                label_na = "reference" if (s, key) in refs else "n/a"
                svg.append(f'<text x="{x0}" y="{y + 12}" font-size="10" fill="#777">{label_na}</text>')
            y += rowh
    return svg
times, errs = {}, {}
refs = {(r["sequence"], r["method"]) for r in results if r["method"] == "ptam" and r["points"].get("reference") == "reference_map"}
for r in results:
    p = r["points"]
    if not p:
        continue
    times[(r["sequence"], r["method"])] = stage(p, "total") if p.get("method") == "lee" else stage(p, "tracking_tracked")
    e = p.get("obstacle_nearest_error_m") if p.get("method") == "lee" else p.get("obstacle_nearest_error_local_m")
    errs[(r["sequence"], r["method"])] = e.get("median") if e and e.get("count") else None
H = 70 + len(seqs) * (14 + 3 * rowh) + 40
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif">',
       f'<rect width="{W}" height="{H}" fill="white"/>',
       '<text x="10" y="20" font-size="15" font-weight="bold">Lee et al. (MOPS, contours) vs PTAM: median time and obstacle-point error</text>']
svg += panel(10, W // 2 - 20, "time per frame (PTAM) / pair (Lee), ms, log scale", times, True, "ms")
svg += panel(W // 2 + 10, W // 2 - 20, "obstacle points, true pose + scale: median error, m", errs, False, "m")
y = H - 15
x = 10
for key, label in METHODS:
    svg.append(f'<rect x="{x}" y="{y - 10}" width="12" height="12" fill="{colors[key]}"/><text x="{x + 16}" y="{y}" font-size="12">{label}</text>')
    x += 160
svg.append("</svg>")
open(os.path.join(out, "obstacle_study.svg"), "w").write("\n".join(svg) + "\n")
print(open(os.path.join(out, "obstacle_study.md")).read())
PY
