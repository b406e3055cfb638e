#!/usr/bin/env python3
"""Fault battery: `monotag` given bad files, bad content, bad configuration, bad
calibration, misused outputs, concurrent and interrupted runs, and misused evaluation.

Every case asserts the exit code, the key words of the message, that no input and no
previous output changed (checksums of whole trees), and, for runs that publish poses,
that frames without image evidence stay invalid.

usage: fault_battery.py MONOTAG WORK_DIR [--only SUBSTRING] [--list] [--keep]
  (MONOTAG_DATA_DIR names the project's data/ folder; --keep reuses the fixtures)
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

MONOTAG = None
WORK = None
BLANK = (5, 6, 7)  # frames of the `blank` recording painted black


def digest(path):
    """One checksum over a file or a whole tree (names and bytes); None when absent."""
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return None
    h = hashlib.sha256()
    if path.is_file():
        h.update(path.read_bytes())
        return h.hexdigest()
    for item in sorted(path.rglob("*")):
        h.update(str(item.relative_to(path)).encode())
        if item.is_file():
            h.update(item.read_bytes())
    return h.hexdigest()


def run(args, timeout=300):
    proc = subprocess.run([MONOTAG, "-v", "1"] + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


def copy_recording(name, source="rec"):
    target = WORK / "cases" / name
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(WORK / source, target)
    return target


def edit_json(path, change):
    data = json.loads(Path(path).read_text())
    change(data)
    Path(path).write_text(json.dumps(data))


class Case:
    def __init__(self, name, args, code, words=(), setup=None, protect=("input",), check=None, changes=()):
        self.name, self.args, self.code, self.words = name, args, code, words
        self.setup, self.protect, self.check, self.changes = setup, protect, check, changes


CASES = []


def case(*args, **kwargs):
    CASES.append(Case(*args, **kwargs))


# ---------------------------------------------------------------------------------------
# Shared fixtures: a 12-frame desk_loop recording, one with black frames, a finished output.

def prepare_fixtures():
    (WORK / "cases").mkdir(parents=True, exist_ok=True)
    for name, frames in (("rec", 12), ("rec_long", 30)):
        if not (WORK / name / "recording.json").exists():
            code, text = run(["synth", "--scenario", "desk_loop", "--frames", frames, "--out", WORK / name, "--force"])
            assert code == 0, text
    blank = WORK / "blank"
    if not blank.exists():
        shutil.copytree(WORK / "rec_long", blank)
        black = Path(os.environ["MONOTAG_DATA_DIR"]) / "fixtures" / "black_640x480.png"
        for i in BLANK:
            shutil.copyfile(black, blank / "images" / f"{i:06d}.png")
    prev = WORK / "prev"
    if not prev.exists():
        code, text = run(["run", WORK / "rec", "--mode", "markers", "--out", prev])
        assert code == 0, text


# Each case gets a context: `input` (its own copy of a recording, or None), `out` (a fresh
# output path), and whatever its setup adds; args may name them as {input}, {out}, ...

def ctx_paths(name):
    return {"work": WORK, "case": WORK / "cases" / name, "out": WORK / "cases" / (name + "_out"),
            "rec": WORK / "rec", "prev": WORK / "prev", "data": Path(os.environ["MONOTAG_DATA_DIR"])}


def with_input(mutate=None, source="rec"):
    def setup(ctx):
        ctx["input"] = copy_recording(ctx["name"], source)
        if mutate:
            mutate(ctx["input"], ctx)
    return setup


# ---------------------------------------------------------------------------------------
# Bad files: the input itself.

def fifo(rec, ctx):
    ctx["fifo"] = ctx["case"].parent / (ctx["name"] + ".fifo")
    if ctx["fifo"].exists():
        ctx["fifo"].unlink()
    os.mkfifo(ctx["fifo"])


case("input_missing", ["run", "{work}/does_not_exist", "--out", "{out}"], 3, ["does not exist"], protect=())
case("input_dev_null", ["run", "/dev/null", "--out", "{out}"], 3, ["character device"], protect=())
case("input_fifo", ["run", "{fifo}", "--out", "{out}"], 3, ["a pipe"], setup=with_input(fifo))
case("input_empty_folder", ["run", "{input}/images_empty", "--out", "{out}"], 3, ["holds no images"],
     setup=with_input(lambda r, c: (r / "images_empty").mkdir()))
case("input_text_only_folder", ["run", "{input}/notes", "--out", "{out}"], 3, ["holds no images"],
     setup=with_input(lambda r, c: ((r / "notes").mkdir(), (r / "notes" / "a.txt").write_text("x"))))
case("frame_not_an_image", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3,
     ["cannot read image", "000004.png"], setup=with_input(lambda r, c: (r / "images" / "000004.png").write_text("no")))
case("frame_zero_bytes", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["cannot read image"],
     setup=with_input(lambda r, c: (r / "images" / "000003.png").write_bytes(b"")))
case("frame_truncated", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["cannot read image"],
     setup=with_input(lambda r, c: (r / "images" / "000002.png").write_bytes(
         (r / "images" / "000002.png").read_bytes()[:500])))


def other_size(rec, ctx):
    euroc = Path(os.environ["MONOTAG_DATA_DIR"]) / "euroc_v101_micro" / "cam0" / "data"  # 752x480
    shutil.copyfile(sorted(euroc.iterdir())[0], rec / "images" / "000006.png")


case("frame_other_size", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["frame 6", "earlier frames"],
     setup=with_input(other_size))
case("folder_one_image_missing_from_timestamps", ["run", "{input}", "--out", "{out}"], 3, ["entries for"],
     setup=with_input(lambda r, c: (r / "images" / "000011.png").unlink()))

# recording.json
for name, content, words in [
    ("manifest_not_json", "{not json", ["not valid JSON"]),
    ("manifest_array", "[1, 2]", ["JSON object"]),
    ("manifest_empty", "", ["not valid JSON"]),
    ("manifest_number_overflow", '{"schema": "monotag.recording/1", "video": "images/", "fps": 1e400}', ["not valid JSON"]),
]:
    case(name, ["run", "{input}", "--out", "{out}"], 2, words,
         setup=with_input(lambda r, c, content=content: (r / "recording.json").write_text(content)))

for name, change, code, words in [
    ("manifest_schema_wrong", lambda d: d.update(schema="other/1"), 2, ["schema"]),
    ("manifest_schema_missing", lambda d: d.pop("schema"), 2, ["schema"]),
    ("manifest_video_missing", lambda d: d.pop("video"), 2, ["'video' is missing"]),
    ("manifest_video_not_string", lambda d: d.update(video=3), 2, ["'video' must be a string"]),
    ("manifest_video_absent_folder", lambda d: d.update(video="nowhere/"), 3, ["does not exist"]),
    ("manifest_unknown_key", lambda d: d.update(timestamp="timestamps.txt"), 2, ["unknown key 'timestamp'"]),
    ("manifest_fps_negative", lambda d: (d.pop("timestamps"), d.update(fps=-30)), 2, ["'fps' must be a positive"]),
    ("manifest_fps_zero", lambda d: (d.pop("timestamps"), d.update(fps=0)), 2, ["'fps' must be a positive"]),
    ("manifest_fps_string", lambda d: d.update(fps="30"), 2, ["'fps' must be a positive"]),
    ("manifest_timestamps_absent", lambda d: d.update(timestamps="none.txt"), 3, ["none.txt"]),
    ("manifest_camera_absent", lambda d: d.update(camera="none.yaml"), 3, ["does not exist"]),
    ("manifest_markers_absent", lambda d: d.update(markers="none.json"), 3, ["none.json"]),
]:
    case(name, ["run", "{input}", "--out", "{out}"], code, words,
         setup=with_input(lambda r, c, change=change: edit_json(r / "recording.json", change)))


# timestamps.txt
def set_timestamps(lines):
    return with_input(lambda r, c: (r / "timestamps.txt").write_text("".join(f"{l}\n" for l in lines)))


def stamps(f):
    return [f(i) for i in range(12)]


for name, lines, words in [
    ("timestamps_not_increasing", stamps(lambda i: f"{i} {0.1 * i if i != 5 else 0.1}"), ["not increasing", "frame 5"]),
    ("timestamps_equal", stamps(lambda i: f"{i} 1.0"), ["not increasing"]),
    ("timestamps_overflow", stamps(lambda i: f"{i} {1e12 + i}"), ["bad timestamp", "at most"]),
    ("timestamps_nanoseconds", stamps(lambda i: f"{i} {1403715273262142976 + i * 50000000}"), ["bad timestamp"]),
    ("timestamps_nan", stamps(lambda i: f"{i} nan"), ["bad timestamp"]),
    ("timestamps_word", stamps(lambda i: f"{i} soon"), ["bad timestamp"]),
    ("timestamps_three_columns", stamps(lambda i: f"{i} {0.1 * i} 7"), ["expected 'index timestamp_s'"]),
    ("timestamps_index_out_of_order", stamps(lambda i: f"{11 - i} {0.1 * i}"), ["out of order"]),
    ("timestamps_too_few", stamps(lambda i: f"{i} {0.1 * i}")[:10], ["10 entries for 12 images"]),
    ("timestamps_too_many", stamps(lambda i: f"{i} {0.1 * i}") + ["12 1.2"], ["13 entries for 12 images"]),
    ("timestamps_negative_jump", stamps(lambda i: f"{i} {-0.1 * i}"), ["not increasing"]),
]:
    case(name, ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, words, setup=set_timestamps(lines))

# ---------------------------------------------------------------------------------------
# Bad calibration.

CAMERA = json.dumps({"image_size": [640, 480], "camera_matrix": [[500, 0, 319.5], [0, 500, 239.5], [0, 0, 1]]})


def calibration(text, name="calib.json"):
    def mutate(rec, ctx):
        ctx["calib"] = rec / name
        ctx["calib"].write_text(text)
    return with_input(mutate)


def json_calibration(**fields):
    data = json.loads(CAMERA)
    data.update(fields)
    return calibration(json.dumps(data))


for name, fields, words in [
    ("calib_skew", {"camera_matrix": [500, 2, 319.5, 0, 500, 239.5, 0, 0, 1]}, ["skew"]),
    ("calib_k22", {"camera_matrix": [1000, 0, 639, 0, 1000, 479, 0, 0, 2]}, ["0 0 1"]),
    ("calib_bottom_row", {"camera_matrix": [500, 0, 319.5, 0, 500, 239.5, 0.1, 0, 1]}, ["0 0 1"]),
    ("calib_2x2", {"camera_matrix": [500, 0, 0, 500]}, ["3x3"]),
    ("calib_fx_negative", {"camera_matrix": [-500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]}, ["calibration"]),
    ("calib_fx_zero", {"camera_matrix": [0, 0, 319.5, 0, 500, 239.5, 0, 0, 1]}, ["calibration"]),
    ("calib_principal_point_outside", {"camera_matrix": [500, 0, 3195, 0, 500, 239.5, 0, 0, 1]}, ["outside the 640x480"]),
    ("calib_principal_point_negative", {"camera_matrix": [500, 0, -3, 0, 500, 239.5, 0, 0, 1]}, ["outside"]),
    ("calib_size_zero", {"image_size": [0, 480]}, ["calibration"]),
    ("calib_size_three", {"image_size": [640, 480, 3]}, ["expected [w, h]"]),
    ("calib_string_number", {"camera_matrix": ["500", 0, 319.5, 0, 500, 239.5, 0, 0, 1]}, ["must hold numbers"]),
    ("calib_unknown_model", {"model": "omnidirectional"}, ["unknown camera model"]),
    ("calib_model_not_string", {"model": 3}, ["must be a string"]),
    ("calib_radtan_three", {"dist_coeffs": [0.1, 0.01, 0.0], "model": "radtan"}, ["at least 4"]),
    ("calib_fisheye_five", {"dist_coeffs": [0.1, 0.01, 0.0, 0.0, 0.0], "model": "fisheye"}, ["exactly 4"]),
    ("calib_pinhole_distortion", {"dist_coeffs": [0.1, 0, 0, 0], "model": "pinhole"}, ["non-zero distortion"]),
    ("calib_rational_terms", {"dist_coeffs": [0.1, 0, 0, 0, 0, 0.3, 0, 0], "model": "radtan"}, ["rational"]),
    ("calib_other_aspect", {"image_size": [640, 360], "camera_matrix": [500, 0, 319.5, 0, 500, 179.5, 0, 0, 1]},
     ["aspect ratio"]),
    ("calib_other_resolution", {"image_size": [320, 240], "camera_matrix": [250, 0, 159.5, 0, 250, 119.5, 0, 0, 1]},
     ["320x240", "640x480", "--calib-scale"]),
]:
    case(name, ["run", "{input}", "--mode", "markers", "--calib", "{calib}", "--out", "{out}"], 2, words,
         setup=json_calibration(**fields))

case("calib_other_resolution_scaled_when_asked",
     ["run", "{input}", "--mode", "markers", "--calib", "{calib}", "--calib-scale", "--out", "{out}"], 0,
     ["320x240", "scaled by 2"],
     setup=json_calibration(image_size=[320, 240], camera_matrix=[250, 0, 159.5, 0, 250, 119.5, 0, 0, 1]))
case("calib_principal_point_off_centre_warned", ["run", "{input}", "--mode", "markers", "--calib", "{calib}", "--out",
                                                 "{out}"], 0, ["far from the centre"],
     setup=json_calibration(camera_matrix=[500, 0, 600, 0, 500, 239.5, 0, 0, 1]))
for name, text, words in [
    ("calib_yaml_garbage", "%YAML:1.0\n: : :\n  - [\n", ["calibration"]),
    ("calib_yaml_empty", "", ["calibration"]),
    ("calib_yaml_no_matrix", "%YAML:1.0\nimage_width: 640\nimage_height: 480\n", ["camera_matrix"]),
    ("calib_yaml_width_text", "%YAML:1.0\nimage_width: wide\nimage_height: 480\n", ["image_width"]),
    ("calib_kalibr_camchain", "cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n", ["calibration"]),
    ("calib_kalibr_omni", "cam0:\n  camera_model: omni\n  intrinsics: [500, 500, 320, 240]\n  resolution: [640, 480]\n",
     ["omni", "cam0"]),
    ("calib_kalibr_fov", "cam0:\n  distortion_model: fov\n  distortion_coeffs: [0.9]\n"
     "  intrinsics: [500, 500, 320, 240]\n  resolution: [640, 480]\n", ["fov"]),
]:
    case(name, ["run", "{input}", "--mode", "markers", "--calib", "{calib}", "--out", "{out}"], 2, words,
         setup=calibration(text, "calib.yaml"))
case("calib_json_invalid", ["run", "{input}", "--calib", "{calib}", "--out", "{out}"], 2, ["invalid JSON"],
     setup=calibration("{\"image_size\": [640,"))
case("calib_missing_file", ["run", "{input}", "--calib", "{input}/nothing.yaml", "--out", "{out}"], 3, ["does not exist"],
     setup=with_input())

# ---------------------------------------------------------------------------------------
# Bad markers.json.

MARKERS = {"schema": "monotag.markers/1", "dictionary": "DICT_4X4_50",
           "anchors": [{"ids": [0], "side_m": 0.048}, {"ids": [1], "side_m": 0.048}], "constellations": []}


def markers(change=None, text=None):
    def mutate(rec, ctx):
        if text is not None:
            (rec / "markers.json").write_text(text)
        else:
            data = json.loads(json.dumps(MARKERS))
            change(data)
            (rec / "markers.json").write_text(json.dumps(data))
    return with_input(mutate)


def anchors(*entries):
    return lambda d: d.update(anchors=list(entries))


for name, setup, code, words in [
    ("markers_not_json", markers(text="{"), 2, ["not valid JSON"]),
    ("markers_empty", markers(text=""), 2, ["not valid JSON"]),
    ("markers_array", markers(text="[]"), 2, ["expected an object"]),
    ("markers_schema_wrong", markers(lambda d: d.update(schema="x")), 2, ["schema"]),
    ("markers_dictionary_missing", markers(lambda d: d.pop("dictionary")), 2, ["needs a 'dictionary'"]),
    ("markers_dictionary_unknown", markers(lambda d: d.update(dictionary="DICT_9X9_7")), 2, ["DICT_9X9_7"]),
    ("markers_unknown_key", markers(lambda d: d.update(anchor=[])), 2, ["unknown key 'anchor'"]),
    ("markers_anchors_not_array", markers(lambda d: d.update(anchors={})), 2, ["expected an array"]),
    ("markers_ids_missing", markers(anchors({"side_m": 0.05})), 2, ["needs 'ids'"]),
    ("markers_id_beyond_dictionary", markers(anchors({"ids": [50], "side_m": 0.05})), 2, ["not in DICT_4X4_50"]),
    ("markers_id_negative", markers(anchors({"ids": [-1], "side_m": 0.05})), 2, ["-1"]),
    ("markers_id_2_pow_32", markers(anchors({"ids": [4294967296], "side_m": 0.05})), 2, ["4294967296"]),
    ("markers_range_huge", markers(anchors({"ids": ["0-2147483647"], "side_m": 0.05})), 2, ["DICT_4X4_50"]),
    ("markers_range_overflow", markers(anchors({"ids": ["0-4294967296"], "side_m": 0.05})), 2, ["4294967296"]),
    ("markers_range_reversed", markers(anchors({"ids": ["5-2"], "side_m": 0.05})), 2, ["5-2"]),
    ("markers_range_text", markers(anchors({"ids": ["a-b"], "side_m": 0.05})), 2, ["a-b"]),
    ("markers_id_fraction", markers(anchors({"ids": [1.5], "side_m": 0.05})), 2, ["ids"]),
    ("markers_duplicate_id", markers(anchors({"ids": [0], "side_m": 0.05}, {"ids": [0], "side_m": 0.05})), 2,
     ["already declared"]),
    ("markers_side_zero", markers(anchors({"ids": [0], "side_m": 0})), 2, ["side_m must be positive"]),
    ("markers_side_negative", markers(anchors({"ids": [0], "side_m": -0.05})), 2, ["side_m must be positive"]),
    ("markers_side_missing", markers(anchors({"ids": [0]})), 2, ["side_m must be positive"]),
    ("markers_side_text", markers(anchors({"ids": [0], "side_m": "48mm"})), 2, ["side_m"]),
    ("markers_board_layout_missing", markers(lambda d: d.update(boards=[{"name": "b", "layout": "none.json"}])), 3,
     ["none.json"]),
    ("markers_board_without_name", markers(lambda d: d.update(boards=[{"layout": "none.json"}])), 2, ["needs a 'name'"]),
]:
    case(name, ["run", "{input}", "--out", "{out}"], code, words, setup=setup)

# Plausibility: accepted, but never silently.
case("markers_side_in_millimetres", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 0,
     ["side_m 48 m", "implausible"], setup=markers(anchors({"ids": [0, 1], "side_m": 48})))
case("markers_side_tiny", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 0, ["implausible"],
     setup=markers(anchors({"ids": [0, 1], "side_m": 0.000048})))
case("markers_wrong_dictionary", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 0,
     ["no marker of dictionary DICT_APRILTAG_36h11"], setup=markers(lambda d: d.update(dictionary="DICT_APRILTAG_36h11")))
case("markers_ids_never_seen", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 0,
     ["none of the declared marker ids"], setup=markers(anchors({"ids": [30, 31], "side_m": 0.048})))
for mode in ("markers", "full"):
    case(f"markers_one_side_doubled_{mode}", ["run", "{input}", "--mode", mode, "--out", "{out}"], 0,
         ["marker 1: declared side 0.096 m"], setup=markers(anchors({"ids": [0], "side_m": 0.048},
                                                                       {"ids": [1], "side_m": 0.096}), ),
         check=lambda ctx: expect_side_contradicted(ctx["out"], 1))


def expect_side_contradicted(out, marker):
    summary = json.loads((out / "summary.json").read_text())
    ids = [a["id"] for m in summary["maps"] for a in m.get("side_contradicted_anchors", [])]
    assert ids == [marker], f"side_contradicted_anchors {ids}"


# ---------------------------------------------------------------------------------------
# Bad configuration: every numeric key just outside its declared range, integers given
# fractions, and malformed --set, --config, --frames, --mode, --threads.

def option_rows():
    code, text = run(["config", "--list", "--json"])
    assert code == 0, text
    return json.loads(text[text.index("["):])


def outside(row):
    r, default = row["range"], row["default"]
    integer = isinstance(default, int) and not isinstance(default, bool)
    if r.startswith(">= "):
        low = float(r[3:])
        return int(low) - 1 if integer else low - 0.5
    if r == "positive":
        return 0
    if r.startswith("in "):
        high = float(r[3:].strip("[]()").split(",")[1])
        return int(high) + 1 if integer else high + 0.5
    return None


def add_option_cases():
    for row in option_rows():
        value = outside(row)
        if value is None or row["key"] in ("threads",):
            continue
        case(f"config_out_of_range_{row['key']}", ["run", "{rec}", "--set", f"{row['key']}={value}", "--out", "{out}"], 2,
             [row["key"]], protect=("rec",))
        if isinstance(row["default"], int) and not isinstance(row["default"], bool) and row["key"].startswith("tracker."):
            case(f"config_fraction_{row['key']}", ["run", "{rec}", "--set", f"{row['key']}={row['default']}.5", "--out",
                                                    "{out}"], 2, ["must be a whole number"], protect=("rec",))


for name, args, code, words in [
    ("set_unknown_section", ["--set", "trakcer.orb_features=900"], 2, ["trakcer"]),
    ("set_unknown_key", ["--set", "tracker.orb_featurez=900"], 2, ["orb_featurez"]),
    ("set_without_equals", ["--set", "tracker.orb_features"], 2, ["expected key=value"]),
    ("set_empty_key", ["--set", "=3"], 2, ["expected key=value"]),
    ("set_empty_component", ["--set", "tracker..orb_features=3"], 2, ["empty path component"]),
    ("set_value_overflow", ["--set", "tracker.orb_features=1e400"], 2, ["out of range"]),
    ("set_integer_overflow", ["--set", "tracker.orb_features=1e20"], 2, ["out of range"]),
    ("set_bool_as_text", ["--set", "metric.enabled=yes"], 2, ["metric.enabled"]),
    ("set_number_as_text", ["--set", "tracker.orb_features=many"], 2, ["tracker.orb_features"]),
    ("mode_unknown", ["--mode", "slam"], 2, ["slam"]),
    ("detector_unknown", ["--detector", "qr"], 2, ["qr"]),
    ("detector_plugin_missing", ["--detector", "/nowhere/plugin.so"], 2, ["plugin.so"]),
    ("threads_zero", ["--threads", "0"], 2, ["threads"]),
    ("threads_too_many", ["--threads", "1000"], 2, ["threads"]),
    ("frames_syntax", ["--frames", "a:b"], 2, ["a:b"]),
    ("frames_reversed", ["--frames", "9:3"], 2, ["9:3"]),
    ("frames_beyond_end", ["--frames", "100:200", "--mode", "markers"], 3, ["has no frames"]),
    ("config_missing_file", ["--config", "/nowhere/profile.json"], 3, ["profile.json"]),
    ("out_empty", [], 2, ["--out"]),
]:
    extra = [] if name == "out_empty" else ["--out", "{out}"]
    case(name, ["run", "{rec}"] + args + (extra if name != "out_empty" else ["--out", ""]), code, words, protect=("rec",))


def profile(text):
    def mutate(rec, ctx):
        ctx["profile"] = rec / "profile.json"
        ctx["profile"].write_text(text)
    return with_input(mutate)


for name, text, words in [
    ("profile_not_json", "{", ["not valid JSON"]),
    ("profile_array", "[1]", ["JSON object"]),
    ("profile_unknown_section", '{"trackr": {}}', ["trackr"]),
    ("profile_out_of_range", '{"tracker": {"keyframe_inlier_ratio": 3}}', ["keyframe_inlier_ratio"]),
    ("profile_wrong_type", '{"tracker": {"orb_features": "many"}}', ["orb_features"]),
]:
    case(name, ["run", "{input}", "--config", "{profile}", "--out", "{out}"], 2, words, setup=profile(text))

# ---------------------------------------------------------------------------------------
# Outputs: nothing a user owns is replaced without --force, or ever covered.

def existing_output(rec, ctx):
    ctx["out"].parent.mkdir(parents=True, exist_ok=True)
    if ctx["out"].exists():
        shutil.rmtree(ctx["out"])
    shutil.copytree(WORK / "prev", ctx["out"])


def file_at_out(content):
    def mutate(rec, ctx):
        if ctx["out"].exists():
            shutil.rmtree(ctx["out"]) if ctx["out"].is_dir() else ctx["out"].unlink()
        ctx["out"].write_text(content)
    return mutate


def foreign_partial(rec, ctx):
    partial = Path(str(ctx["out"]) + ".partial")
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    (partial / "my_notes.txt").write_text("mine")
    ctx["partial"] = partial


case("out_exists", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["--force"],
     setup=with_input(existing_output), protect=("input", "out"))
case("out_exists_replaced_with_force", ["run", "{input}", "--mode", "markers", "--out", "{out}", "--force"], 0, [],
     setup=with_input(existing_output))
case("out_trailing_slash_with_force", ["run", "{input}", "--mode", "markers", "--out", "{out}/", "--force"], 0, [],
     setup=with_input(existing_output), check=lambda ctx: expect_files(ctx["out"], ["frames.jsonl"], [".partial"]))
case("out_is_a_file", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["not a folder"],
     setup=with_input(file_at_out("my data")), protect=("input", "out"))
case("out_is_a_file_with_force", ["run", "{input}", "--mode", "markers", "--out", "{out}", "--force"], 3, ["not a folder"],
     setup=with_input(file_at_out("my data")), protect=("input", "out"))
case("out_is_an_empty_file", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, ["not a folder"],
     setup=with_input(file_at_out("")), protect=("input", "out"))
case("out_foreign_partial", ["run", "{input}", "--mode", "markers", "--out", "{out}"], 3, [".partial"],
     setup=with_input(foreign_partial), protect=("input", "partial"))
case("out_is_the_input", ["run", "{input}", "--out", "{input}", "--force"], 3, ["is the input"], setup=with_input())
case("out_inside_the_input", ["run", "{input}", "--out", "{input}/out", "--force"], 3, ["inside the input"],
     setup=with_input())
case("out_contains_the_input", ["run", "{input}", "--out", "{case}/..", "--force"], 3, ["input"], setup=with_input())
case("out_is_the_calibration", ["run", "{input}", "--calib", "{input}/camera.yaml", "--out", "{input}/camera.yaml",
                                "--force"], 3, ["input"], setup=with_input())
case("eval_json_exists", ["eval", "--est", "{prev}", "--ref", "{rec}/gt/camera.tum", "--json", "{input}/recording.json"],
     3, ["--force"], setup=with_input(), protect=("input", "prev"))
case("detect_json_exists", ["detect", "{input}/images/000000.png", "--json", "{input}/recording.json"], 3, ["--force"],
     setup=with_input())
case("synth_out_exists", ["synth", "--scenario", "desk_loop", "--frames", "2", "--out", "{input}"], 3, ["--force"],
     setup=with_input())


def expect_files(folder, present, absent):
    for name in present:
        assert (folder / name).exists(), f"{folder / name} missing"
    for name in absent:
        assert not (folder / name).exists(), f"{folder / name} left behind"


# ---------------------------------------------------------------------------------------
# Evaluation misuse.

def tum_file(lines, name="est.tum"):
    def mutate(rec, ctx):
        ctx["est"] = rec / name
        ctx["est"].write_text("".join(l + "\n" for l in (lines() if callable(lines) else lines)))
    return with_input(mutate)


def ref_poses(count, scale=1.0, separator=" "):
    lines = []
    for line in (WORK / "rec" / "gt" / "camera.tum").read_text().splitlines()[:count]:
        fields = line.split()
        fields[0] = repr(float(fields[0]) * scale)
        lines.append(separator.join(fields))
    return lines


EVAL = ["eval", "--est", "{est}", "--ref", "{rec}/gt/camera.tum"]
for name, setup, args, code, words in [
    ("eval_one_pose", tum_file(lambda: ref_poses(1)), EVAL, 1, ["only 1 of 1", "at least 10"]),
    ("eval_nanoseconds_against_seconds", tum_file(lambda: ref_poses(12, 1e9)), EVAL, 1, ["time units differ"]),
    ("eval_comma_tum_reference", tum_file(lambda: ref_poses(12, 1.0, ","), "ref.csv"),
     ["eval", "--est", "{prev}", "--ref", "{est}"], 3, ["not integer nanoseconds"]),
    ("eval_not_unit_quaternion", tum_file(lambda: [l.rsplit(" ", 1)[0] + " 2.0" for l in ref_poses(12)]), EVAL, 3,
     ["not unit-norm"]),
    ("eval_seven_fields", tum_file(lambda: [l.rsplit(" ", 1)[0] for l in ref_poses(12)]), EVAL, 3, ["8 TUM fields"]),
    ("eval_tolerance_zero", tum_file(lambda: ref_poses(12)), EVAL + ["--tolerance", "0"], 2, ["--tolerance"]),
    ("eval_tolerance_negative", tum_file(lambda: ref_poses(12)), EVAL + ["--tolerance", "-1"], 2, ["--tolerance"]),
    ("eval_rpe_delta_zero", tum_file(lambda: ref_poses(12)), EVAL + ["--rpe-delta", "0"], 2, ["--rpe-delta"]),
    ("eval_rpe_delta_negative", tum_file(lambda: ref_poses(12)), EVAL + ["--rpe-delta", "-1"], 2, ["--rpe-delta"]),
    ("eval_min_poses_one", tum_file(lambda: ref_poses(12)), EVAL + ["--min-poses", "1"], 2, ["--min-poses"]),
    ("eval_est_missing", with_input(), ["eval", "--est", "{input}/none.tum", "--ref", "{rec}/gt/camera.tum"], 3,
     ["does not exist"]),
    ("eval_ref_missing", tum_file(lambda: ref_poses(12)), ["eval", "--est", "{est}", "--ref", "{input}/none.tum"], 3, ["none.tum"]),
    ("eval_folder_without_frames", with_input(lambda r, c: (r / "empty_out").mkdir()),
     ["eval", "--est", "{input}/empty_out", "--ref", "{rec}/gt/camera.tum"], 3, ["neither frames.jsonl nor maps"]),
    ("eval_frames_jsonl_broken", tum_file(['{"frame": 0', '{}'], "frames.jsonl"), EVAL, 3, ["invalid JSON"]),
    ("eval_frames_jsonl_field_missing", tum_file(['{"frame": 0, "timestamp_s": 0}'], "frames.jsonl"), EVAL, 3,
     ["missing or malformed"]),
    # A recovered pose must say how it was recovered (its provenance in the report).
    ("eval_frames_jsonl_recovered_without_method",
     tum_file(['{"frame": 0, "timestamp_s": 0, "camera": {"valid": true, "map_id": "map_0", "recovered": {}, '
               '"world_from_camera": {"t_m": [0, 0, 0], "q_wxyz": [1, 0, 0, 0]}}}'], "frames.jsonl"),
     EVAL, 3, ["line 1", "missing or malformed", "method"]),
]:
    case(name, args, code, words, setup=setup, protect=("input", "prev"))
case("eval_twelve_poses_scored", ["eval", "--est", "{est}", "--ref", "{rec}/gt/camera.tum"], 0, ["associated 12"],
     setup=tum_file(lambda: ref_poses(12)))

# ---------------------------------------------------------------------------------------
# synth and detect misuse.

for name, args, code, words in [
    ("synth_frames_zero", ["--scenario", "desk_loop", "--frames", "0"], 2, ["--frames"]),
    ("synth_frames_negative", ["--scenario", "desk_loop", "--frames", "-5"], 2, ["--frames"]),
    ("synth_scenario_unknown", ["--scenario", "moon_base"], 2, ["moon_base"]),
    ("synth_camera_unknown", ["--scenario", "desk_loop", "--camera", "orthographic"], 2, ["--camera"]),
    ("synth_resolution_bad", ["--scenario", "desk_loop", "--resolution", "640x"], 2, ["640x"]),
    ("synth_scene_missing", ["--scene", "/nowhere/scene.json"], 3, ["scene.json"]),
]:
    case(name, ["synth"] + args + ["--out", "{out}"], code, words, protect=())
case("synth_scene_invalid", ["synth", "--scene", "{input}/recording.json.bad", "--out", "{out}"], 2, ["JSON"],
     setup=with_input(lambda r, c: (r / "recording.json.bad").write_text("{")))
case("detect_dictionary_unknown", ["detect", "{rec}/images/000000.png", "--dictionary", "DICT_1X1"], 2, ["DICT_1X1"],
     protect=("rec",))
case("detect_input_missing", ["detect", "{work}/nothing.png"], 3, ["does not exist"], protect=())
case("detect_calib_other_resolution", ["detect", "{input}/images/000000.png", "--calib", "{calib}", "--markers",
                                       "{input}/markers.json"], 2, ["--calib-scale"],
     setup=json_calibration(image_size=[320, 240], camera_matrix=[250, 0, 159.5, 0, 250, 119.5, 0, 0, 1]))
CHARUCO = ["--board", "charuco", "--squares", "5x7", "--square-m", "0.04", "--marker-m", "0.02"]
case("calib_camera_image_missing", ["calib", "camera", "{work}/nothing.jpg", "--out", "{out}"], 3, ["does not exist"],
     protect=())
case("calib_camera_bad_squares", ["calib", "camera", "{data}/opencv_charuco", "--squares", "5by7", "--out", "{out}"], 2,
     ["5by7", "5x7"], protect=())
case("calib_camera_marker_larger_than_square", ["calib", "camera", "{data}/opencv_charuco", "--marker-m", "0.05",
                                                "--out", "{out}"], 2, ["marker side"], protect=())
case("calib_camera_unknown_model", ["calib", "camera", "{data}/opencv_charuco", "--model", "omni", "--out", "{out}"], 2,
     ["omni"], protect=())
case("calib_camera_no_board", ["calib", "camera", "{data}/opencv_charuco/singlemarkersoriginal.jpg", *CHARUCO,
                               "--out", "{out}"], 2, ["found in 0 of 1"], protect=())
case("calib_camera_out_exists", ["calib", "camera", "{data}/opencv_charuco", *CHARUCO, "--out", "{rec}/camera.yaml"], 3,
     ["exists", "--force"], protect=("rec",))
case("print_unknown_format", ["print", "markers", "--ids", "0-3", "--side-mm", "48", "--out", "{out}.png"], 2,
     [".pdf or .svg"], protect=())
case("print_svg_many_pages", ["print", "markers", "--ids", "0-49", "--side-mm", "48", "--out", "{out}.svg"], 2,
     ["more than one page"], protect=())
case("print_marker_larger_than_page", ["print", "markers", "--ids", "0", "--side-mm", "400", "--out", "{out}.pdf"], 2,
     ["does not fit"], protect=())
case("print_ids_beyond_dictionary", ["print", "markers", "--ids", "0-60", "--side-mm", "48", "--out", "{out}.pdf"], 2,
     ["not in DICT_4X4_50"], protect=())
case("print_side_zero", ["print", "markers", "--ids", "0", "--side-mm", "0", "--out", "{out}.pdf"], 2,
     ["--side-mm"], protect=())
case("print_out_exists", ["print", "markers", "--ids", "0", "--side-mm", "48", "--out", "{rec}/camera.yaml"], 3,
     ["exists", "--force"], protect=("rec",))


def suite_file(entries, **top):
    def setup(ctx):
        ctx["case"].mkdir(parents=True, exist_ok=True)
        ctx["suite"] = ctx["case"] / "suite.json"
        data = {"schema": "monotag.bench_suite/1", "entries": entries}
        data.update(top)
        ctx["suite"].write_text(json.dumps(data) if entries is not None else "{\"schema\": ")
    return setup


for name, entries, words in [
    ("bench_suite_invalid_json", None, ["not valid JSON"]),
    ("bench_unknown_scenario", [{"name": "a", "scenario": "desk_lop"}], ["unknown scenario 'desk_lop'"]),
    ("bench_recording_and_scenario", [{"name": "a", "scenario": "desk_loop", "recording": "x"}], ["exactly one of"]),
    ("bench_unknown_metric", [{"name": "a", "scenario": "desk_loop", "tolerances": {"ate": 1}}], ["unknown metric 'ate'"]),
    ("bench_name_twice", [{"name": "a", "scenario": "desk_loop"}, {"name": "a", "scenario": "desk_loop"}], ["used twice"]),
    ("bench_name_with_slash", [{"name": "../a", "scenario": "desk_loop"}], ["folder name"]),
    ("bench_recording_without_reference", [{"name": "a", "recording": "rec"}], ["needs a 'reference'"]),
    ("bench_no_entries", [], ["non-empty array"]),
    # An entry's settings are read before anything is rendered: the failed run writes nothing.
    ("bench_unknown_set_key", [{"name": "a", "scenario": "desk_loop", "set": ["tracker.nope=1"]}],
     ["entry a", "unknown key 'nope'"]),
    ("bench_set_out_of_range", [{"name": "a", "scenario": "desk_loop", "set": ["tracker.min_tracking_inliers=2"]}],
     ["entry a", "min_tracking_inliers"]),
]:
    case(name, ["bench", "{suite}", "--out", "{out}"], 2, words, setup=suite_file(entries), protect=())


def suite_with_baseline(text):
    def setup(ctx):
        suite_file([{"name": "a", "scenario": "desk_loop"}], baseline="baseline.json")(ctx)
        (ctx["case"] / "baseline.json").write_text(text)
    return setup


case("bench_check_corrupt_baseline", ["bench", "{suite}", "--check"], 2, ["baseline", "not valid JSON"],
     setup=suite_with_baseline("{\"entries\": "), protect=())
case("bench_check_baseline_of_another_schema", ["bench", "{suite}", "--check"], 2, ["monotag.bench_baseline/1"],
     setup=suite_with_baseline("{\"entries\": {}}"), protect=())
case("bench_check_baseline_schema_not_a_string", ["bench", "{suite}", "--check"], 2, ["monotag.bench_baseline/1"],
     setup=suite_with_baseline("{\"schema\": 1, \"entries\": {}}"), protect=())
case("bench_without_out", ["bench", "{suite}"], 2, ["--out", "--check"],
     setup=suite_file([{"name": "a", "scenario": "desk_loop"}]), protect=())
case("bench_check_with_out", ["bench", "{suite}", "--check", "--out", "{out}"], 2, ["--out", "--check"],
     setup=suite_file([{"name": "a", "scenario": "desk_loop"}]), protect=())
case("bench_out_is_a_file", ["bench", "{suite}", "--out", "{suite}"], 3, ["is a file"],
     setup=suite_file([{"name": "a", "scenario": "desk_loop"}]), protect=())
case("unknown_command", ["calibrate"], 2, ["calibrate"], protect=())
case("no_command", [], 2, ["subcommand"], protect=())

# ---------------------------------------------------------------------------------------
# Saved Atlases: damaged, foreign or misplaced files exit before anything is written; the
# user's files are never replaced without --force.

def atlas_file(mutate=None):
    def setup(rec, ctx):
        saved = WORK / "saved.atlas"
        if not saved.exists():
            code, text = run(["run", WORK / "rec", "--out", WORK / "saved_atlas_out", "--atlas-out", saved, "--force"])
            assert code == 0, text
        data = saved.read_bytes()
        ctx["atlas"] = ctx["case"].parent / (ctx["name"] + ".atlas")
        ctx["atlas"].write_bytes(mutate(data) if mutate else data)
    return with_input(setup)


def flip(data, at):
    return data[:at] + bytes([data[at] ^ 0x40]) + data[at + 1:]


for name, mutate, words in [
    ("atlas_in_truncated", lambda d: d[: len(d) // 3], ["truncated"]),
    ("atlas_in_header_only", lambda d: d[:32], ["truncated"]),
    ("atlas_in_flipped", lambda d: flip(d, len(d) // 2), ["corrupted", "checksum"]),
    ("atlas_in_other_version", lambda d: d[:8] + bytes([7]) + d[9:], ["format version 7"]),
    ("atlas_in_text", lambda d: b"not an atlas\n", ["not a MonoTag Atlas file"]),
    ("atlas_in_empty", lambda d: b"", ["not a MonoTag Atlas file"]),
]:
    case(name, ["run", "{input}", "--atlas-in", "{atlas}", "--out", "{out}"], 3, words, setup=atlas_file(mutate),
         protect=("input", "atlas"))
case("atlas_in_missing", ["run", "{input}", "--atlas-in", "{case}/none.atlas", "--out", "{out}"], 3,
     ["cannot read atlas file"], setup=with_input())
case("atlas_in_other_calibration", ["run", "{input}", "--atlas-in", "{atlas}", "--calib", "{input}/calib.json",
                                    "--out", "{out}"], 3, ["another calibration", "parameter 0"],
     setup=lambda ctx: (atlas_file()(ctx), (ctx["input"] / "calib.json").write_text(CAMERA)), protect=("input", "atlas"))
case("atlas_in_mode_markers", ["run", "{input}", "--mode", "markers", "--atlas-in", "{atlas}", "--out", "{out}"], 2,
     ["mode full or orb"], setup=atlas_file(), protect=("input", "atlas"))
case("atlas_out_exists", ["run", "{input}", "--atlas-out", "{atlas}", "--out", "{out}"], 3, ["--force"],
     setup=atlas_file(), protect=("input", "atlas"))
case("atlas_out_is_the_calibration", ["run", "{input}", "--atlas-out", "{input}/camera.yaml", "--out", "{out}",
                                      "--force"], 3, ["input"], setup=with_input())
case("atlas_out_inside_out", ["run", "{input}", "--atlas-out", "{out}/map.atlas", "--out", "{out}", "--force"], 3,
     ["inside the output folder"], setup=with_input())
case("atlas_out_is_a_folder", ["run", "{input}", "--atlas-out", "{case}", "--out", "{out}", "--force"], 3,
     ["is a folder"], setup=with_input())

case("export_not_a_run", ["export", "{input}", "--format", "tum", "--out", "{out}"], 3,
     ["not the output of a finished run"], setup=with_input())
case("export_colmap_without_atlas", ["export", "{prev}", "--format", "colmap", "--out", "{out}"], 2, ["--atlas-out"],
     setup=with_input(), protect=("input", "prev"))
case("export_damaged_atlas", ["export", "{prev}", "--format", "ply", "--atlas", "{atlas}", "--out", "{out}"], 3,
     ["truncated"], setup=atlas_file(lambda d: d[:100]), protect=("input", "prev", "atlas"))
case("export_unknown_format", ["export", "{prev}", "--format", "obj", "--out", "{out}"], 2, ["obj"],
     setup=with_input(), protect=("input", "prev"))
case("export_out_exists", ["export", "{prev}", "--format", "tum", "--out", "{out}"], 3, ["--force"],
     setup=with_input(existing_output), protect=("input", "prev", "out"))

case("replay_not_a_run", ["replay", "{input}", "--video", "{case}_replay.avi"], 3,
     ["not the output of a finished run"], setup=with_input())
case("replay_unknown_container", ["replay", "{prev}", "--video", "{case}_replay.gif"], 2, [".avi or .mp4"],
     setup=with_input(), protect=("input", "prev"))
case("replay_video_exists", ["replay", "{prev}", "--video", "{input}/camera.yaml"], 3, ["--force"],
     setup=with_input(), protect=("input", "prev"))

case("batch_missing_input", ["batch", "{case}/list.txt", "--out", "{out}"], 3, ["does not exist"],
     setup=with_input(lambda r, c: (c["case"].mkdir(parents=True, exist_ok=True),
                                    (c["case"] / "list.txt").write_text("nowhere\n"))))
case("batch_empty_manifest", ["batch", "{case}/list.txt", "--out", "{out}"], 2, ["lists no recording"],
     setup=with_input(lambda r, c: (c["case"].mkdir(parents=True, exist_ok=True),
                                    (c["case"] / "list.txt").write_text("# nothing\n"))))
case("batch_bad_schema", ["batch", "{case}/batch.json", "--out", "{out}"], 2, ["monotag.batch/1"],
     setup=with_input(lambda r, c: (c["case"].mkdir(parents=True, exist_ok=True),
                                    (c["case"] / "batch.json").write_text('{"schema": "x", "recordings": []}'))))
case("batch_out_foreign_folder", ["batch", "{case}/list.txt", "--out", "{prev}"], 3, ["not a batch"],
     setup=with_input(lambda r, c: (c["case"].mkdir(parents=True, exist_ok=True),
                                    (c["case"] / "list.txt").write_text(str(r) + "\n"))), protect=("input", "prev"))

# ---------------------------------------------------------------------------------------
# No pose without evidence: black frames inside tracked motion stay invalid in every mode.

def expect_blank_invalid(ctx):
    for line in (ctx["out"] / "frames.jsonl").read_text().splitlines():
        record = json.loads(line)
        if record["frame"] in BLANK:
            assert not record["camera"]["valid"], f"black frame {record['frame']} has a pose"
            assert record["camera"]["world_from_camera"] is None


for mode in ("markers", "full", "orb"):
    case(f"blank_frames_stay_invalid_{mode}", ["run", "{input}", "--mode", mode, "--out", "{out}"], 0, [],
         setup=with_input(source="blank"), check=expect_blank_invalid)

# ---------------------------------------------------------------------------------------
# Concurrent and interrupted runs.


def concurrent_second_writer(ctx):
    first = subprocess.Popen([MONOTAG, "-v", "0", "run", str(ctx["input"]), "--out", str(ctx["out"])],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    lock = Path(str(ctx["out"]) + ".lock")
    for _ in range(300):
        if Path(str(ctx["out"]) + ".partial").exists() or first.poll() is not None:
            break
        time.sleep(0.01)
    code, text = run(["run", ctx["input"], "--out", ctx["out"], "--force", "--set", "tracker.orb_features=600"])
    first_code = first.wait(timeout=300)
    if first.returncode is not None and code == 0:
        # The first run had already finished: nothing was concurrent, the case proves nothing.
        raise Skip("the first run finished before the second started")
    assert code == 3 and "being written by another run" in text, f"second writer: exit {code}: {text[-400:]}"
    assert first_code == 0, f"first writer exit {first_code}"
    config = json.loads((ctx["out"] / "effective_config.json").read_text())
    assert config["tracker"]["orb_features"] != 600, "the output holds the second run's configuration"
    del lock


def interrupted(sig):
    def body(ctx):
        shutil.copytree(WORK / "prev", ctx["out"])
        before = digest(ctx["out"])
        proc = subprocess.Popen([MONOTAG, "-v", "0", "run", str(ctx["input"]), "--out", str(ctx["out"]), "--force"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        partial = Path(str(ctx["out"]) + ".partial")
        for _ in range(500):
            if (partial / "frames.jsonl").exists() or (partial / "observations.jsonl").exists() or proc.poll() is not None:
                break
            time.sleep(0.01)
        if proc.poll() is not None:
            raise Skip("the run finished before the signal")
        proc.send_signal(sig)
        code = proc.wait(timeout=120)
        assert code != 0, f"an interrupted run exited 0"
        assert digest(ctx["out"]) == before, "the previous output changed"
        assert partial.exists(), "the partial results of the interrupted run are gone"
    return body


class Skip(Exception):
    pass


PROCEDURES = {
    "concurrent_second_writer_refused": (concurrent_second_writer, "rec_long"),
    "sigint_keeps_previous_output": (interrupted(signal.SIGINT), "rec_long"),
    "sigterm_keeps_previous_output": (interrupted(signal.SIGTERM), "rec_long"),
}

# ---------------------------------------------------------------------------------------


def run_case(c):
    ctx = ctx_paths(c.name)
    ctx["name"] = c.name
    ctx["input"] = None
    for path in (ctx["out"], Path(str(ctx["out"]) + ".partial")):
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    if c.setup:
        c.setup(ctx)
    protected = {key: digest(ctx[key]) for key in c.protect if ctx.get(key) is not None}
    out_before = digest(ctx["out"])
    args = [a.format(**{k: v for k, v in ctx.items() if v is not None}) if isinstance(a, str) else a for a in c.args]
    code, text = run(args)
    problems = []
    if code != c.code:
        problems.append(f"exit {code}, expected {c.code}")
    for word in c.words:
        if word.lower() not in text.lower():
            problems.append(f"message lacks '{word}'")
    for key, before in protected.items():
        if digest(ctx[key]) != before:
            problems.append(f"{key} changed")
    if code != 0 and "out" not in c.protect and digest(ctx["out"]) != out_before:
        problems.append("a failed run changed its output")
    if not problems and c.check:
        try:
            c.check(ctx)
        except AssertionError as error:
            problems.append(str(error))
    return problems, text


def main():
    global MONOTAG, WORK
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    MONOTAG, WORK = sys.argv[1], Path(sys.argv[2])
    only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else ""
    # The work folder is the battery's own (tagged): emptied on each run, never a user's.
    tag = WORK / ".monotag-fault-battery"
    if WORK.exists() and any(WORK.iterdir()) and not tag.exists():
        print(f"{WORK} exists and is not the battery's work folder")
        return 2
    if tag.exists() and "--keep" not in sys.argv:
        shutil.rmtree(WORK)
    WORK.mkdir(parents=True, exist_ok=True)
    tag.touch()
    prepare_fixtures()
    add_option_cases()
    names = [c.name for c in CASES] + list(PROCEDURES)
    assert len(names) == len(set(names)), "duplicate case names"
    if "--list" in sys.argv:
        print("\n".join(names))
        return 0
    failures, skipped, passed = [], [], 0
    start = time.time()
    for c in CASES:
        if only not in c.name:
            continue
        problems, text = run_case(c)
        if problems:
            failures.append(c.name)
            print(f"FAIL {c.name}: {'; '.join(problems)}\n     {' '.join(map(str, c.args))}\n     "
                  + text.strip().replace("\n", "\n     ")[-800:])
        else:
            passed += 1
    for name, (body, source) in PROCEDURES.items():
        if only not in name:
            continue
        ctx = ctx_paths(name)
        ctx["name"] = name
        for path in (ctx["out"], Path(str(ctx["out"]) + ".partial")):
            if path.exists():
                shutil.rmtree(path)
        ctx["input"] = copy_recording(name, source)
        before = digest(ctx["input"])
        try:
            body(ctx)
            assert digest(ctx["input"]) == before, "the input changed"
            passed += 1
        except Skip as reason:
            skipped.append(f"{name} ({reason})")
        except (AssertionError, subprocess.TimeoutExpired) as error:
            failures.append(name)
            print(f"FAIL {name}: {error}")
    print(f"fault battery: {passed} passed, {len(failures)} failed, {len(skipped)} not applicable "
          f"({time.time() - start:.0f} s){''.join(chr(10) + '  skipped ' + s for s in skipped)}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
