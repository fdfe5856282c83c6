#!/usr/bin/env bash
# Browser test of the ground station: renders a short approach flight, then runs
# station_test.mjs (playwright-core + Debian's chromium) against `aeroptam run --serve`.
#
# Usage: tests/web/run_station_test.sh BIN OUT_BASE
#   BIN       the aeroptam binary (its build tree holds the served copy of web/)
#   OUT_BASE  a scratch folder: OUT_BASE/seq (sequence), OUT_BASE/run (outputs of the run),
#             OUT_BASE/artifacts (screenshots, aeroptam.log)
# Exit: 0 passed, 1 failed, 77 skipped (no /usr/bin/chromium, or no node/npm).
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 BIN OUT_BASE" >&2
  exit 2
fi
BIN=$(realpath "$1")
OUT_BASE=$(realpath -m "$2")
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

if [ ! -x /usr/bin/chromium ]; then
  echo "SKIP: /usr/bin/chromium is missing (apt-get install chromium); the browser test needs it"
  exit 77
fi
for tool in node npm; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIP: $tool is missing (apt-get install nodejs npm); the browser test needs it"
    exit 77
  fi
done
if [ ! -x "$BIN" ]; then
  echo "FAIL: $BIN is not an executable" >&2
  exit 1
fi

# playwright-core from the lock file; node_modules is git-ignored. No browser download:
# playwright-core never fetches one, the test uses /usr/bin/chromium.
if [ ! -d "$HERE/node_modules/playwright-core" ] || [ "$HERE/package-lock.json" -nt "$HERE/node_modules" ]; then
  echo "installing tests/web dependencies (npm ci)"
  (cd "$HERE" && npm ci --no-audit --no-fund --loglevel=error)
  touch "$HERE/node_modules"
fi

# The sequence: the meeting-room approach to the chairs, 12 s of flight (360 frames at 30 Hz):
# take-off, hover, the approach (the ground truth has TTC < 3 s from about 5.3 s to 7.5 s) and
# the hover in front of the chair, long enough for the warning to end. Rendered once per
# OUT_BASE, again when the binary is newer than the sequence.
SEQ="$OUT_BASE/seq"
SIM_ARGS=(simulate --scene meeting-room --light normal --flight approach-chairs --size 640x360 --frames 360 --quiet)
STAMP="$SEQ/.station_test_args"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "${SIM_ARGS[*]}" ] || [ "$BIN" -nt "$STAMP" ]; then
  rm -rf "$SEQ"
  mkdir -p "$OUT_BASE"
  echo "rendering $SEQ"
  "$BIN" "${SIM_ARGS[@]}" --out "$SEQ"
  echo "${SIM_ARGS[*]}" > "$STAMP"
fi

# The sequence must contain a warning interval, else the test would prove nothing.
if ! awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "ttc") c = i; next }
              c && $c != "inf" && $c + 0 > 0 && $c + 0 < 3 { n++ }
              END { exit !(c && n >= 15) }' "$SEQ/truth.csv"; then
  echo "FAIL: $SEQ/truth.csv has no approach with TTC < 3 s (flight changed?)" >&2
  exit 1
fi

RUN="$OUT_BASE/run"
ARTIFACTS="$OUT_BASE/artifacts"
rm -rf "$RUN" "$ARTIFACTS"
mkdir -p "$ARTIFACTS"
exec node "$HERE/station_test.mjs" --aeroptam "$BIN" --seq "$SEQ" --out "$RUN" --artifacts "$ARTIFACTS"
