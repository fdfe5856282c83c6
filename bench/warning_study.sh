#!/usr/bin/env bash
# Obstacle-warning study (issue 6; 000_c343fcac66caaa4b.txt section III.B).
#
# Usage: bench/warning_study.sh [OUT_DIR]   (default out/warning_study)
#   AEROPTAM_BIN   the aeroptam binary (default build/release/bin/aeroptam; a Release build)
# Needs python3 (stdlib only).
#
# Every flight of every built-in scene (aeroptam simulate --list), in normal and in dim light,
# rendered once into .cache/sim/<scene>_<light>_<flight>; on each, `aeroptam run --deterministic`
# with the K-means detector, with the Euclidean-cluster detector (both with the default warning
# rule: nearest point, 30-degree corridor) and with K-means under the paper's own rule
# ("kmeans-paper": distance to the cluster centre, obstacles in every direction), then
# `aeroptam eval-obstacles` against the simulator's truth: close approaches (true TTC < 3 s),
# recall, median / minimum lead time (closest point - warning start), false-warning frames
# (a warning up while the true TTC is above 4.5 s or infinite), nearest-obstacle distance error at
# the run's Sim(3) scale, and the perception time per tracked frame (perception_ms of
# obstacles.jsonl: clustering, obstacle tracking and warnings).
#
# Writes OUT_DIR/warning_study.md (the table and the totals), warning_study.json and the run
# folders runs/<flight>/<detector>/.
set -euo pipefail
[[ -n "${1:-}" ]] && out=$(realpath -m "$1")
[[ -n "${AEROPTAM_BIN:-}" ]] && AEROPTAM_BIN=$(realpath -m "$AEROPTAM_BIN")
cd "$(dirname "$0")/.."
bin=${AEROPTAM_BIN:-build/release/bin/aeroptam}
out=${out:-out/warning_study}
cache=.cache/sim
[[ -x "$bin" ]] || { echo "warning_study: no aeroptam binary at $bin (set AEROPTAM_BIN)" >&2; exit 1; }
mkdir -p "$out" "$cache"
t_begin=$(date +%s)

source bench/flights.sh
mapfile -t flights < <(builtin_flights "$bin")
(( ${#flights[@]} > 0 )) || { echo "warning_study: aeroptam simulate --list gave no flights" >&2; exit 1; }

detectors=(kmeans euclidean kmeans-paper)
printf 'perception:\n  detector:\n    kind: kmeans\n' > "$out/kmeans.yaml"
printf 'perception:\n  detector:\n    kind: euclidean\n' > "$out/euclidean.yaml"
printf 'perception:\n  detector:\n    kind: kmeans\n  warning:\n    distance: centre\n    corridor: false\n' > "$out/kmeans-paper.yaml"

manifest="$out/manifest.tsv"
: > "$manifest"
for f in "${flights[@]}"; do
  read -r scene flight <<<"$f"
  for light in normal dim; do
    label="${scene}_${light}_${flight}"
    seq=$(simulated_flight "$bin" "$cache" "$scene" "$light" "$flight")
    for d in "${detectors[@]}"; do
      run="$out/runs/$label/$d"
      rm -rf "$run"
      mkdir -p "$(dirname "$run")"
      cfg="$out/$d.yaml"
      echo "warning_study: $label $d" >&2
      "$bin" run "$seq" --out "$run" --deterministic --config "$cfg" --quiet 2> "$run.stderr" || true
      "$bin" eval-obstacles "$run" "$seq" --json > "$run/eval_obstacles.json" 2>> "$run.stderr" || rm -f "$run/eval_obstacles.json"
      printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$scene" "$flight" "$light" "$d" "$run" >> "$manifest"
    done
  done
done
t_runs=$(( $(date +%s) - t_begin ))

python3 - "$manifest" "$out" "$t_runs" <<'PY'
import json, sys, os
manifest, out, t_runs = sys.argv[1], sys.argv[2], int(sys.argv[3])

def pct(v, p):
    v = sorted(v)
    if not v:
        return None
    k = (len(v) - 1) * p
    lo = int(k)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)

rows = []
for line in open(manifest):
    label, scene, flight, light, det, run = line.rstrip("\n").split("\t")
    r = {"flight": label, "scene": scene, "name": flight, "light": light, "detector": det, "run": run}
    try:
        j = json.load(open(os.path.join(run, "run.json")))
        r["tracked"], r["frames"] = j["tracked_frames"], j["frames"]
    except (OSError, KeyError, ValueError):
        r["tracked"], r["frames"] = 0, 0
    try:
        e = json.load(open(os.path.join(run, "eval_obstacles.json")))
        r.update({k: e.get(k) for k in ("approaches", "warned", "recall", "lead_times_s", "median_lead_s", "min_lead_s",
                                        "false_frames", "false_fraction", "warnings")})
        r["distance_error_median_m"] = e.get("distance", {}).get("median_abs_m")
        r["distance_error_median_rel"] = e.get("distance", {}).get("median_rel")
    except (OSError, KeyError, ValueError):
        r["approaches"] = None
    ms = []
    try:
        for l in open(os.path.join(run, "obstacles.jsonl")):
            o = json.loads(l)
            if o.get("perception_ms") is not None:
                ms.append(float(o["perception_ms"]))
    except (OSError, ValueError):
        pass
    r["perception_ms_median"], r["perception_ms_p95"] = pct(ms, 0.5), pct(ms, 0.95)
    rows.append(r)

def f(v, spec, none="–"):
    return none if v is None else format(v, spec)

lines = ["| flight | light | detector | tracked | close approaches warned | median / min lead (s) | false-warning frames | "
         "warnings | distance error (median) | perception ms (median / p95) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
for r in rows:
    if r.get("approaches") is None:
        lines.append(f"| {r['scene']} {r['name']} | {r['light']} | {r['detector']} | {r['tracked']}/{r['frames']} | run or evaluation failed (see {r['run']}.stderr) | | | | | |")
        continue
    lead = "–" if not r["warned"] else f"{r['median_lead_s']:.2f} / {r['min_lead_s']:.2f}"
    dist = "–" if r["distance_error_median_m"] is None else f"{r['distance_error_median_m']:.2f} m ({100 * r['distance_error_median_rel']:.0f} %)"
    lines.append(f"| {r['scene']} {r['name']} | {r['light']} | {r['detector']} | {r['tracked']}/{r['frames']} | "
                 f"{r['warned']}/{r['approaches']} | {lead} | {100 * r['false_fraction']:.1f} % | {r['warnings']} | {dist} | "
                 f"{f(r['perception_ms_median'], '.2f')} / {f(r['perception_ms_p95'], '.2f')} |")
totals = ["", "| detector | close approaches warned (recall) | median lead over all warned approaches (s) | min lead (s) | "
          "flights with false-warning frames <= 5 % | false-warning frames, all flights | perception ms, median of the flights' medians |",
          "|---|---|---|---|---|---|---|"]
summary = {}
for det in sorted({r["detector"] for r in rows}):
    rs = [r for r in rows if r["detector"] == det and r.get("approaches") is not None]
    appr = sum(r["approaches"] for r in rs)
    warned = sum(r["warned"] for r in rs)
    leads = [x for r in rs for x in (r["lead_times_s"] or [])]
    frames = sum(r["frames"] for r in rs)
    false_frames = sum(r["false_frames"] for r in rs)
    ok = sum(1 for r in rs if r["false_fraction"] <= 0.05)
    med_ms = pct([r["perception_ms_median"] for r in rs if r["perception_ms_median"] is not None], 0.5)
    summary[det] = {"approaches": appr, "warned": warned, "recall": warned / appr if appr else 1.0,
                    "median_lead_s": pct(leads, 0.5), "min_lead_s": min(leads) if leads else None,
                    "flights_false_le_5pct": ok, "flights": len(rs), "false_fraction_all": false_frames / frames if frames else 0.0,
                    "perception_ms_median": med_ms}
    s = summary[det]
    totals.append(f"| {det} | {warned}/{appr} ({100 * s['recall']:.0f} %) | {f(s['median_lead_s'], '.2f')} | {f(s['min_lead_s'], '.2f')} | "
                  f"{ok}/{len(rs)} | {100 * s['false_fraction_all']:.1f} % | {f(med_ms, '.2f')} |")
notes = ["",
         "Close approach: a run of frames whose true time to collision along the velocity is under 3 s; warned when a "
         "warning overlaps it (up to 3 s early counts); lead = time of the closest frame - warning start. False-warning "
         "frame: a warning is up while the true TTC is above 4.5 s or infinite (passing beside an obstacle counts). "
         "Distance error: the smallest distance to an obstacle's nearest point, at the run's Sim(3) scale, against the "
         "true distance to the nearest surface in any direction.",
         f"Run time of the study: {t_runs} s."]
open(os.path.join(out, "warning_study.md"), "w").write("\n".join(lines + totals + notes) + "\n")
json.dump({"rows": rows, "summary": summary, "run_time_s": t_runs}, open(os.path.join(out, "warning_study.json"), "w"), indent=1)
print("\n".join(lines + totals + notes))
PY
echo "warning_study: $out/warning_study.md, $out/warning_study.json ($(( $(date +%s) - t_begin )) s)" >&2
