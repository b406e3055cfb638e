#!/usr/bin/env bash
# Renders every built-in scenario and runs `monotag run --mode MODE` on it, then evaluates
# against the ground truth. Prints a markdown table (benchmarks/RESULTS.md).
# Usage: benchmarks/run_scenarios.sh [MODE] [WORKDIR] [CAMERA]
# CAMERA (pinhole | radtan | fisheye) replaces every scenario's camera model; without it each
# scenario keeps its own (marker_board: radtan with k1 -0.42).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode="${1:-markers}"
work="${2:-/tmp/monotag_scenarios}"
camera="${3:-}"
label="${camera:-own}"
monotag="${MONOTAG_BUILD_DIR:-$root/build}/tools/cli/monotag"
mkdir -p "$work"
echo "| scenario | camera | mode | frames | valid | maps | align | ATE RMSE mm | ATE max mm | Sim3 scale | RPE 1s mm | run ms/frame |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for scenario in desk_loop two_stations two_stations_low_parallax wrist_static wrist_dynamic low_texture no_markers marker_sizes room_loop marker_board room_walk; do
  rec="$work/$scenario-${camera:-own}"
  out="$work/$scenario-${camera:-own}-$mode"
  [ -d "$rec" ] || "$monotag" -v 0 synth --scenario "$scenario" ${camera:+--camera "$camera"} --out "$rec"
  # A fresh output: an old one's observation cache would skip the marker detection.
  rm -rf "$out"
  start=$(date +%s.%N)
  if ! "$monotag" -v 0 run "$rec" --mode "$mode" --out "$out" --force; then
    echo "| $scenario | $label | $mode | run failed | | | | | | | | |"
    continue
  fi
  end=$(date +%s.%N)
  frames=$(python3 -c "import json;print(json.load(open('$out/summary.json'))['frames'])")
  valid=$(python3 -c "import json;print(json.load(open('$out/summary.json'))['valid_frames'])")
  if [ "$valid" -gt 0 ]; then
    "$monotag" -v 0 eval --est "$out" --ref "$rec/gt/camera.tum" --json "$out/eval.json" --force > /dev/null
    python3 - "$scenario" "$label" "$mode" "$frames" "$valid" "$start" "$end" "$out/eval.json" <<'PY'
import json, sys
scenario, camera, mode, frames, valid, start, end, path = sys.argv[1:]
r = json.load(open(path)); p = r["primary"]
ms = 1000 * (float(end) - float(start)) / int(frames)
print(f"| {scenario} | {camera} | {mode} | {frames} | {int(valid)/int(frames):.3f} | {r['num_maps']} | {p['align']} | "
      f"{1000*p['ate_rmse_m']:.2f} | {1000*p['ate_max_m']:.2f} | {p['sim3_scale']:.4f} | {p['rpe_1s_trans_mm']:.2f} | {ms:.1f} |")
PY
  else
    echo "| $scenario | $label | $mode | $frames | 0.000 | 0 | - | - | - | - | - | |"
  fi
done
