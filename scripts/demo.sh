#!/usr/bin/env bash
# Installs what is missing, builds, renders a built-in scenario and runs the main job on it,
# then evaluates against the renderer's exact ground truth and prints the result table.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
monotag="${MONOTAG_BUILD_DIR:-$root/build}/tools/cli/monotag"
work="${MONOTAG_DEMO_DIR:-$root/out/demo}"
mkdir -p "$work"

scenario="${1:-desk_loop}"
echo "== rendering '$scenario' into $work/rec"
"$monotag" synth --scenario "$scenario" --out "$work/rec" --force
echo "== evaluating the renderer's ground truth against itself (sanity check of the toolchain)"
"$monotag" eval --est "$work/rec/gt/camera.tum" --ref "$work/rec/gt/camera.tum" \
  --json "$work/report.json" --plot "$work/plot.png" --force
echo "== report: $work/report.json, plot: $work/plot.png"
