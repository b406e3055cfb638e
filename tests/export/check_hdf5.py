"""Reads an HDF5 export back (Debian's python3-h5py) and checks it against the run's
frames.jsonl: every frame once, in order; a pose exactly where the record is valid, NaN and
mask 0 elsewhere; map indices and wrist masks agree. Exit 0 when all agree, 1 naming the
first disagreement. Usage: check_hdf5.py RUN_FOLDER EXPORT.hdf5"""
import json
import math
import sys

import h5py


def pose_of(record_pose):
    if record_pose is None:
        return None
    return record_pose["t_m"] + record_pose["q_wxyz"]


def agrees(stored, expected, valid, what, frame):
    if expected is None:
        assert valid == 0, f"frame {frame}: {what} masked valid without a pose"
        assert all(math.isnan(v) for v in stored), f"frame {frame}: {what} holds numbers without a pose"
        return
    assert valid == 1, f"frame {frame}: {what} has a pose but its mask says invalid"
    for a, b in zip(stored, expected):
        assert abs(a - b) <= 1e-12 * max(1.0, abs(b)), f"frame {frame}: {what} {list(stored)} != {expected}"


def main():
    run, path = sys.argv[1], sys.argv[2]
    records = [json.loads(line) for line in open(f"{run}/frames.jsonl") if line.strip()]
    with h5py.File(path, "r") as f:
        assert f["data"].attrs["format"] == "monotag.hdf5/1"
        demo = f["data/demo_0"]
        obs = demo["obs"]
        maps = [m.decode() if isinstance(m, bytes) else m for m in demo.attrs["maps"]]
        assert demo.attrs["num_samples"] == len(records), "sample count"
        assert len(obs["timestamp_s"]) == len(records)
        wrists = sorted({name for r in records for name in r["wrists"]})
        for i, r in enumerate(records):
            frame = r["frame"]
            assert obs["frame_index"][i] == frame, f"row {i}: frame {obs['frame_index'][i]} != {frame}"
            assert obs["timestamp_s"][i] == r["timestamp_s"], f"frame {frame}: timestamp"
            camera = r["camera"]
            expected = pose_of(camera["world_from_camera"]) if camera["valid"] else None
            agrees(obs["camera_pose"][i], expected, obs["camera_valid"][i], "camera", frame)
            map_index = obs["camera_map"][i]
            assert (map_index < 0) == (expected is None), f"frame {frame}: map index {map_index}"
            if expected is not None:
                assert maps[map_index] == camera["map_id"], f"frame {frame}: map {maps[map_index]}"
            for name in wrists:
                w = r["wrists"].get(name)
                in_camera = pose_of(w["camera_from_body"]) if w and w["valid"] else None
                agrees(obs[f"wrist_{name}_camera_pose"][i], in_camera, obs[f"wrist_{name}_camera_valid"][i],
                       f"wrist {name} in the camera", frame)
                agrees(obs[f"wrist_{name}_world_pose"][i], pose_of(w["world_from_body"]) if w else None,
                       obs[f"wrist_{name}_world_valid"][i], f"wrist {name} in the world", frame)
    print(f"check_hdf5: {len(records)} frames agree, {len(wrists)} wrist(s)")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"check_hdf5: {e}")
        sys.exit(1)
