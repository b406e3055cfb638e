#!/usr/bin/env bash
# Installs what is missing, builds, renders a built-in scenario and runs the main job on it,
# then evaluates against the renderer's exact ground truth, prints the result table and
# draws the run (plots and one HTML page).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
monotag="${MONOTAG_BUILD_DIR:-$root/build}/tools/cli/monotag"
work="${MONOTAG_DEMO_DIR:-$root/out/demo}"
mkdir -p "$work"

scenario="${1:-two_stations}"
echo "== rendering '$scenario' into $work/rec"
"$monotag" synth --scenario "$scenario" --out "$work/rec" --force
echo "== marker-aided metric SLAM (monotag run, mode full)"
"$monotag" run "$work/rec" --out "$work/out" --force
echo "== evaluation against the exact ground truth (SE(3), no scale fitted)"
"$monotag" eval --est "$work/out" --ref "$work/rec/gt/camera.tum" \
  --json "$work/report.json" --plot "$work/plot.png" --force
echo "== plots and a page that opens offline (monotag report)"
"$monotag" report "$work/out" --out "$work/report" --force
echo "== outputs: $work/out (frames.jsonl, events.jsonl, maps/, marker_map.json, summary.json);" \
  "evaluation: $work/report.json; page: $work/report/report.html"
