#!/usr/bin/python3
"""Runs `monotag run` in modes full, orb and markers on a short synthetic recording and on the
real ArUco video (data/aruco_single), and validates every output file against
docs/schemas/*.schema.json, and the report of `monotag calib camera` on OpenCV's ChArUco
photos. Also checks that the schemas refuse a broken record, so that
a schema that accepts anything cannot pass.

Usage: validate_outputs.py MONOTAG SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

import jsonschema


def load_schemas(schema_dir):
    store = {}
    for name in os.listdir(schema_dir):
        if name.endswith(".schema.json"):
            with open(os.path.join(schema_dir, name)) as f:
                store[name] = json.load(f)
    return store


def validator(store, name):
    schema = store[name]
    resolver = jsonschema.RefResolver(base_uri=name, referrer=schema, store=store)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema, resolver=resolver)


def validate_output(store, out):
    checks = {"frame": validator(store, "frame.schema.json"), "event": validator(store, "event.schema.json"),
              "summary": validator(store, "summary.schema.json"), "marker_map": validator(store, "marker_map.schema.json"),
              "pose_features": validator(store, "pose_features.schema.json")}
    count = 0
    for kind, name in (("frame", "frames.jsonl"), ("event", "events.jsonl"), ("pose_features", "pose_features.jsonl")):
        if kind == "pose_features" and not os.path.exists(os.path.join(out, name)):
            assert json.load(open(os.path.join(out, "summary.json")))["mode"] == "markers", f"{out}: no {name}"
            continue  # mode markers makes no ORB pose
        with open(os.path.join(out, name)) as f:
            for number, line in enumerate(f, 1):
                error = jsonschema.exceptions.best_match(checks[kind].iter_errors(json.loads(line)))
                if error:
                    raise SystemExit(f"{out}/{name}:{number}: {error.message} at {list(error.absolute_path)}")
                count += 1
    for kind, name in (("summary", "summary.json"), ("marker_map", "marker_map.json")):
        path = os.path.join(out, name)
        if not os.path.exists(path):
            if kind == "marker_map" and json.load(open(os.path.join(out, "summary.json")))["mode"] == "orb":
                continue  # mode orb reads no markers
            raise SystemExit(f"{path}: missing")
        error = jsonschema.exceptions.best_match(checks[kind].iter_errors(json.load(open(path))))
        if error:
            raise SystemExit(f"{path}: {error.message} at {list(error.absolute_path)}")
        count += 1
    return count


def refuses_broken_records(store):
    frame = validator(store, "frame.schema.json")
    record = {"schema": "monotag.frame/1", "frame": 3, "timestamp_s": 0.1, "markers": [], "wrists": {},
              "camera": {"valid": True, "world_from_camera": None, "source": "orb", "metric_state": "metric",
                         "map_id": "map_0", "map_revision": 1, "recovered": None, "metric_recovered_later": False,
                         "inliers": 40, "rms_px": 0.5, "confidence": 0.9, "reason": "ok",
                         "anchor_consistency": {"status": "unobserved", "marker_ids": [], "max_rms_px": 0.0}}}
    assert not frame.is_valid(record), "a valid record without a pose passed"
    record["camera"]["world_from_camera"] = {"t_m": [0, 0, 0], "q_wxyz": [1, 0, 0, 0]}
    assert frame.is_valid(record), "a well-formed record failed"
    record["camera"]["source"] = "interpolated"
    assert not frame.is_valid(record), "an unknown source passed"


def run(monotag, *args):
    subprocess.run([monotag, "-v", "0", *args], check=True)


def main():
    monotag, source, work = sys.argv[1:4]
    store = load_schemas(os.path.join(source, "docs", "schemas"))
    refuses_broken_records(store)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    rec = os.path.join(work, "rec")
    run(monotag, "synth", "--scenario", "desk_loop", "--frames", "60", "--out", rec)
    outputs = []
    atlas = os.path.join(work, "desk_loop.atlas")
    for mode in ("full", "orb", "markers"):
        out = os.path.join(work, f"synth_{mode}")
        run(monotag, "run", rec, "--mode", mode, "--out", out, *(["--atlas-out", atlas] if mode == "full" else []))
        outputs.append(out)
    # A run that starts from the saved Atlas (summary.atlas, the atlas_loaded event).
    out = os.path.join(work, "synth_atlas_in")
    run(monotag, "run", rec, "--frames", "0:30", "--atlas-in", atlas, "--out", out)
    outputs.append(out)
    aruco = os.path.join(source, "data", "aruco_single")
    for mode in ("full", "orb", "markers"):
        out = os.path.join(work, f"aruco_{mode}")
        run(monotag, "run", os.path.join(aruco, "video.avi"), "--calib", os.path.join(aruco, "intrinsics.yml"),
            "--markers", os.path.join(aruco, "markers.json"), "--mode", mode, "--out", out)
        outputs.append(out)
    wrist_rec = os.path.join(work, "wrist_rec")
    run(monotag, "synth", "--scenario", "wrist_dynamic", "--frames", "60", "--out", wrist_rec)
    for mode in ("full", "markers"):
        out = os.path.join(work, f"wrist_{mode}")
        run(monotag, "run", wrist_rec, "--mode", mode, "--out", out)
        outputs.append(out)
        records = [json.loads(line) for line in open(os.path.join(out, "frames.jsonl"))]
        assert any(r["wrists"]["right"]["valid"] for r in records), f"{out}: no wrist pose to validate"
    for out in outputs:
        print(f"{out}: {validate_output(store, out)} records valid")
    layout_check = validator(store, "constellation.schema.json")
    layout = json.load(open(os.path.join(wrist_rec, "constellations", "right.json")))
    error = jsonschema.exceptions.best_match(layout_check.iter_errors(layout))
    if error:
        raise SystemExit(f"{wrist_rec}/constellations/right.json: {error.message} at {list(error.absolute_path)}")
    del layout["markers"][0]["body_from_marker"]
    assert not layout_check.is_valid(layout), "a layout marker without a pose or corners passed"
    fixture = os.path.join(work, "fixture")
    run(monotag, "synth", "--scenario", "wrist_fixture", "--frames", "120", "--out", fixture)
    found, found_report = os.path.join(work, "right.json"), os.path.join(work, "right_report.json")
    run(monotag, "calib", "constellation", fixture, "--ids", "20-24", "--side-m", "0.03", "--name", "right",
        "--out", found, "--json", found_report)
    for path, name in ((found, "constellation.schema.json"), (found_report, "constellation_calibration.schema.json")):
        error = jsonschema.exceptions.best_match(validator(store, name).iter_errors(json.load(open(path))))
        if error:
            raise SystemExit(f"{path}: {error.message} at {list(error.absolute_path)}")
        print(f"{path}: valid")
    report = os.path.join(work, "calibration.json")
    run(monotag, "calib", "camera", os.path.join(source, "data", "opencv_charuco"), "--out",
        os.path.join(work, "camera.yaml"), "--json", report)
    check = validator(store, "camera_calibration.schema.json")
    error = jsonschema.exceptions.best_match(check.iter_errors(json.load(open(report))))
    if error:
        raise SystemExit(f"{report}: {error.message} at {list(error.absolute_path)}")
    broken = json.load(open(report))
    broken["views"][0]["reason"] = "blurred"
    assert not check.is_valid(broken), "an unknown view reason passed"
    print(f"{report}: valid")


if __name__ == "__main__":
    main()
