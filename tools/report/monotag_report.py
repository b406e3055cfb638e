"""Plots and a self-contained HTML page for one `monotag run` output (`monotag report`).

Reads OUT/frames.jsonl, events.jsonl, marker_map.json and summary.json, and optionally a
reference trajectory with the per-map alignments `monotag eval` computed (--eval). Writes
into --out-dir: trajectory_top and trajectory_side (every map, the reference, anchors and
events), ate (error over time, with a reference), coverage (valid by source / invalid by
reason over time), each as PNG and SVG, and report.html with the PNGs embedded.
Matplotlib from Debian (python3-matplotlib); no network, no other files."""
import argparse
import base64
import html
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "monotag"  # the same SVG bytes for the same run
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

EVENT_STYLE = {  # type: (marker, colour, legend label)
    "re_anchoring": ("D", "#d62728", "re-anchoring"),
    "map_merge": ("P", "#9467bd", "merge"),
    "loop_accepted": ("*", "#2ca02c", "loop"),
    "marker_loop_accepted": ("*", "#17becf", "marker loop"),
    "recovery": ("v", "#8c564b", "recovery"),
    "lost": ("x", "#000000", "lost"),
    "relocalization": ("^", "#ff7f0e", "relocalisation"),
}
SOURCE_COLOUR = {"marker": "#1f77b4", "marker+orb": "#2ca02c", "orb": "#17becf"}


def read_lines(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class Alignment:
    """ref_from_est of one map: p_ref = s R p + t (identity without a reference)."""

    def __init__(self, entry=None):
        self.s, self.R, self.t = 1.0, np.eye(3), np.zeros(3)
        if entry:
            self.s = entry["scale"]
            self.R = quat_to_matrix(entry["q_wxyz"])
            self.t = np.array(entry["t_m"])

    def apply(self, p):
        return self.s * (self.R @ np.asarray(p)) + self.t


def read_reference(path):
    times, positions = [], []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            v = [float(x) for x in line.replace(",", " ").split()]
            if "," in line:  # EuRoC csv: ns, p, q
                times.append(v[0] * 1e-9)
            else:
                times.append(v[0])
            positions.append(v[1:4])
    return np.array(times), np.array(positions)


def save(fig, out_dir, name):
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out_dir, f"{name}.{ext}"), dpi=110, metadata={"Date": None} if ext == "svg" else {})
    plt.close(fig)


def trajectories(frames, alignments):
    """Per map id: times, aligned positions of the valid frames, and frame -> position."""
    maps = {}
    for r in frames:
        c = r["camera"]
        if not c["valid"]:
            continue
        p = alignments.get(c["map_id"], Alignment()).apply(c["world_from_camera"]["t_m"])
        m = maps.setdefault(c["map_id"], {"t": [], "p": [], "at": {}})
        m["t"].append(r["timestamp_s"])
        m["p"].append(p)
        m["at"][r["frame"]] = p
    for m in maps.values():
        m["p"] = np.array(m["p"])
    return maps


def plot_views(maps, anchors, events, reference, alignments, out_dir):
    for name, (a, b, labels) in {"trajectory_top": (0, 1, ("x [m]", "y [m]")),
                                 "trajectory_side": (0, 2, ("x [m]", "z [m]"))}.items():
        fig, ax = plt.subplots(figsize=(7.5, 6))
        if reference is not None:
            ax.plot(reference[:, a], reference[:, b], "-", color="#bbbbbb", lw=4.0, label="reference")
        for map_id, m in sorted(maps.items()):
            ax.plot(m["p"][:, a], m["p"][:, b], lw=1.4, label=f"{map_id} ({len(m['t'])} frames)")
        shown = set()
        for map_id, markers in anchors.items():
            al = alignments.get(map_id, Alignment())
            for marker in markers:
                p = al.apply(marker["world_from_marker"]["t_m"])
                ax.plot(p[a], p[b], "s", color="#444444", ms=6, mfc="none",
                        label=None if "anchor" in shown else "registered anchor")
                ax.annotate(str(marker["id"]), (p[a], p[b]), textcoords="offset points", xytext=(4, 4), fontsize=7)
                shown.add("anchor")
        for e in events:
            style = EVENT_STYLE.get(e["type"])
            if not style or e.get("map_id") not in maps:
                continue
            at = maps[e["map_id"]]["at"]
            frame = e.get("frame")
            if frame is None or not at:
                continue
            nearest = min(at, key=lambda f: abs(f - frame))
            p = at[nearest]
            ax.plot(p[a], p[b], style[0], color=style[1], ms=8, label=None if e["type"] in shown else style[2])
            shown.add(e["type"])
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        ax.set_title(("Top view" if b == 1 else "Side view") + (" (aligned to the reference)" if reference is not None else ""))
        save(fig, out_dir, name)


def plot_ate(frames, alignments, reference_t, reference_p, out_dir):
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    by_map = {}
    for r in frames:
        c = r["camera"]
        if not c["valid"]:
            continue
        i = int(np.argmin(np.abs(reference_t - r["timestamp_s"])))
        if abs(reference_t[i] - r["timestamp_s"]) > 0.02:
            continue
        p = alignments.get(c["map_id"], Alignment()).apply(c["world_from_camera"]["t_m"])
        by_map.setdefault(c["map_id"], ([], []))
        by_map[c["map_id"]][0].append(r["timestamp_s"])
        by_map[c["map_id"]][1].append(1000.0 * np.linalg.norm(p - reference_p[i]))
    for map_id, (t, e) in sorted(by_map.items()):
        rms = math.sqrt(sum(x * x for x in e) / len(e))
        ax.plot(t, e, ".", ms=3, label=f"{map_id}: RMS {rms:.2f} mm")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Absolute trajectory error over time")
    save(fig, out_dir, "ate")


def plot_coverage(frames, out_dir):
    """Consecutive frames of one state form one bar: valid by source, invalid by reason."""
    fig, ax = plt.subplots(figsize=(7.5, 2.8))
    if frames:
        dt = float(np.median(np.diff([r["timestamp_s"] for r in frames]))) if len(frames) > 1 else 1 / 30
        reasons = sorted({r["camera"]["reason"] for r in frames if not r["camera"]["valid"]})
        palette = plt.get_cmap("tab10")
        colour = {reason: palette(3 + k % 7) for k, reason in enumerate(reasons)}
        runs = []  # [valid, key, start, end]
        for r in frames:
            c = r["camera"]
            key = c["source"] if c["valid"] else c["reason"]
            if runs and runs[-1][0] == c["valid"] and runs[-1][1] == key:
                runs[-1][3] = r["timestamp_s"] + dt
            else:
                runs.append([c["valid"], key, r["timestamp_s"], r["timestamp_s"] + dt])
        labelled = set()
        for valid, key, start, end in runs:
            fill = SOURCE_COLOUR.get(key, "#2ca02c") if valid else colour[key]
            ax.broken_barh([(start, end - start)], ((1 if valid else 0) + 0.1, 0.8), facecolors=fill,
                           label=None if (valid, key) in labelled else ("valid: " if valid else "invalid: ") + key)
            labelled.add((valid, key))
    ax.set_yticks([0.5, 1.5])
    ax.set_yticklabels(["invalid", "valid"])
    ax.set_ylim(0, 2)
    ax.set_xlabel("time [s]")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.35), ncol=3)
    ax.set_title("Coverage")
    fig.tight_layout()
    save(fig, out_dir, "coverage")


def page(summary, evaluation, images, out_dir):
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>"
                   for k, v in [("input", summary.get("input")), ("mode", summary.get("mode")),
                                ("frames", summary.get("frames")), ("valid", summary.get("valid_frames")),
                                ("valid fraction", summary.get("valid_fraction")), ("maps", summary.get("num_maps")),
                                ("invalid reasons", summary.get("invalid_reasons")), ("events", summary.get("events"))])
    metrics = ""
    if evaluation:
        head = "<tr><th>map</th><th>align</th><th>frames</th><th>coverage</th><th>ATE RMSE mm</th><th>max mm</th><th>RPE 1 s mm</th><th>Sim(3) scale</th></tr>"
        body = "".join(f"<tr><td>{m['map_id']}</td><td>{m['align']}</td><td>{m['frames']}</td><td>{m['coverage']:.3f}</td>"
                       f"<td>{1000 * m['ate_rmse_m']:.2f}</td><td>{1000 * m['ate_max_m']:.2f}</td>"
                       f"<td>{m['rpe_1s_trans_mm']:.2f}</td><td>{m['sim3_scale']:.4f}</td></tr>" for m in evaluation["maps"])
        metrics = f"<h2>Against the reference</h2><table>{head}{body}</table>"
        # Where each map's error comes from, when its poses came to be in more than one way.
        split = [(m["map_id"], p) for m in evaluation["maps"] if len(m.get("by_provenance", [])) > 1
                 for p in m["by_provenance"]]
        if split:
            rows_split = "".join(f"<tr><td>{html.escape(map_id)}</td><td>{html.escape(p['provenance'])}</td>"
                                 f"<td>{p['frames']}</td><td>{1000 * p['ate_rmse_m']:.2f}</td>"
                                 f"<td>{1000 * p['ate_max_m']:.2f}</td></tr>" for map_id, p in split)
            metrics += ("<h3>By provenance (each map's one alignment)</h3><table><tr><th>map</th><th>provenance</th>"
                        f"<th>frames</th><th>ATE RMSE mm</th><th>max mm</th></tr>{rows_split}</table>")
    figures = ""
    for name in images:
        with open(os.path.join(out_dir, name + ".png"), "rb") as f:
            data = base64.b64encode(f.read()).decode()
        figures += f'<figure><img alt="{name}" src="data:image/png;base64,{data}"><figcaption>{name}</figcaption></figure>'
    style = ("body{font-family:sans-serif;margin:2em;max-width:60em}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}img{max-width:100%}")
    text = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>MonoTag run report</title><style>{style}</style>"
            f"</head><body><h1>MonoTag run report</h1><table>{rows}</table>{metrics}{figures}</body></html>\n")
    with open(os.path.join(out_dir, "report.html"), "w") as f:
        f.write(text)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--run", required=True)
    parser.add_argument("--out-dir", required=True)
    parser.add_argument("--ref")
    parser.add_argument("--eval")
    args = parser.parse_args()
    frames = read_lines(os.path.join(args.run, "frames.jsonl"))
    events = read_lines(os.path.join(args.run, "events.jsonl"))
    with open(os.path.join(args.run, "summary.json")) as f:
        summary = json.load(f)
    anchors = {}
    marker_map = os.path.join(args.run, "marker_map.json")
    if os.path.exists(marker_map):
        with open(marker_map) as f:
            for m in json.load(f)["maps"]:
                anchors[m["map_id"]] = [x for x in m["markers"] if x["state"] == "registered"]
    evaluation, alignments, reference_t, reference_p = None, {}, None, None
    if args.eval:
        with open(args.eval) as f:
            evaluation = json.load(f)
        alignments = {m["map_id"]: Alignment(m["ref_from_est"]) for m in evaluation["maps"]}
    if args.ref:
        reference_t, reference_p = read_reference(args.ref)
    maps = trajectories(frames, alignments)
    plot_views(maps, anchors, events, reference_p, alignments, args.out_dir)
    images = ["trajectory_top", "trajectory_side"]
    if reference_p is not None and evaluation:
        plot_ate(frames, alignments, reference_t, reference_p, args.out_dir)
        images.append("ate")
    plot_coverage(frames, args.out_dir)
    images.append("coverage")
    page(summary, evaluation, images, args.out_dir)


if __name__ == "__main__":
    main()
