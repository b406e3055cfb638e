#!/usr/bin/env bash
# A long recording: `two_stations` walked LAPS times (20 s a lap, 600 frames), rendered once,
# then `monotag run --mode MODE` on it. Prints accuracy, the map's size and the wall time of
# every tenth of the run, to see whether the per-frame cost stays flat as revisits pile up.
# Usage: benchmarks/long_run.sh [LAPS] [MODE] [WORKDIR] [RUN OPTIONS...]
# (options after WORKDIR go to `monotag run`, e.g. --set tracker.keyframe_novelty_ratio=0)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
laps="${1:-5}"
mode="${2:-full}"
work="${3:-/tmp/monotag_long_run}"
shift $(( $# < 3 ? $# : 3 ))
monotag="${MONOTAG_BUILD_DIR:-$root/build}/tools/cli/monotag"
rec="$work/two_stations_x$laps"
out="$work/two_stations_x$laps-$mode"
mkdir -p "$work"
if [ ! -d "$rec" ]; then
  "$monotag" synth --scenario two_stations --print-scene > "$work/lap.json"
  python3 - "$work/lap.json" "$laps" "$work/scene.json" <<'PY'
import json, sys
scene = json.load(open(sys.argv[1])); laps = int(sys.argv[2])
lap = scene["camera_path"]; period = lap[-1]["t_s"]
path = list(lap)
for k in range(1, laps):  # a lap ends where it starts: later laps skip the first waypoint
    path += [dict(w, t_s=w["t_s"] + k * period) for w in lap[1:]]
scene["camera_path"] = path
scene["frames"] = int(round(laps * period * scene["fps"]))
scene["name"] = f"two_stations_x{laps}"
json.dump(scene, open(sys.argv[3], "w"))
PY
  "$monotag" -v 0 synth --scene "$work/scene.json" --out "$rec"
fi
rm -rf "$out"
log="$work/run-$mode.log"
/usr/bin/time -f "peak RSS %M kB" "$monotag" run "$rec" --mode "$mode" --out "$out" "$@" 2> "$log"
"$monotag" -v 0 eval --est "$out" --ref "$rec/gt/camera.tum"
python3 - "$log" "$out/summary.json" <<'PY'
import json, re, sys
from datetime import datetime
stamps = []
for line in open(sys.argv[1]):
    m = re.match(r"\[(\d\d:\d\d:\d\d\.\d+)\] \[info\] \w+: (\d+)/(\d+)", line)
    if m: stamps.append((int(m.group(2)), datetime.strptime(m.group(1), "%H:%M:%S.%f")))
    if line.startswith("peak RSS"): print(line.strip())
prev_f, prev_t = stamps[0]
print("frames      ms/frame")
for f, t in stamps[1:]:
    print(f"{prev_f:5d}-{f:5d} {1000 * (t - prev_t).total_seconds() / (f - prev_f):8.1f}")
    prev_f, prev_t = f, t
s = json.load(open(sys.argv[2]))
for m in s["maps"]:
    print(f"{m['map_id']}: {m['keyframes']} keyframes, {m['map_points']} points, {m['valid_frames']} valid frames")
t = s["timings_s"]
print("total {:.1f} s; ".format(t["total"]) + ", ".join(f"{k} {v:.1f} s" for k, v in sorted(t["tracker_stages"].items())))
events = {}
for line in open(sys.argv[2].replace("summary.json", "events.jsonl")):
    e = json.loads(line); events[e["type"]] = events.get(e["type"], 0) + 1
print(", ".join(f"{k} {v}" for k, v in sorted(events.items())))
PY
