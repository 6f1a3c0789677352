"""Ids and frames are never bent, and one rule holds for every reader (issue 22)."""

import json

import numpy as np
import pandas as pd
import pytest

from skcross.cli import main
from skcross.datasets import (
    detect_pose_format,
    read_alphapose,
    read_mmpose,
    read_poses,
    read_ultralytics,
)
from skcross.pose._layouts import keypoint_columns
from skcross.tracking import CrossingStateFilter, link_tracks


def _instance(track=None, x=1.0, **extra):
    inst = {"keypoints": [[x + i, 2.0 * i] for i in range(17)], "keypoint_scores": [0.9] * 17,
            "bbox": [[0.0, 0.0, 9.0, 9.0]], "bbox_score": 0.9, **extra}  # fmt: skip
    if track is not None:
        inst["track_id"] = track
    return inst


def _mmpose_file(path, instances, frame=3):
    path.write_text(json.dumps({"instance_info": [{"frame_id": frame, "instances": instances}]}))
    return path


def _txt_line(track, x=0.5, conf=0.8):
    return "0 0.5 0.5 0.1 0.4 " + f"{x} 0.5 0.9 " * 17 + f"{conf} {track}"


# -- track ids: integers, or refused naming the file and the entries ------------------------


def test_mmpose_refuses_track_ids_with_a_fraction(tmp_path):
    path = _mmpose_file(tmp_path / "clip.json", [_instance(1.7), _instance(1.2, x=50.0)])
    with pytest.raises(ValueError, match=r"clip.json: frame entry 0 \(frame 3\), instance 0: "
                       r"'track_id' must be an integer track id; got 1.7"):  # fmt: skip
        read_mmpose(path)
    # a whole float is an integer id
    _mmpose_file(path, [_instance(1.0), _instance(2.0, x=50.0)])
    assert read_mmpose(path)["person"].tolist() == [1, 2]


def test_ultralytics_text_refuses_track_ids_with_a_fraction(tmp_path):
    (tmp_path / "clip_000003.txt").write_text(_txt_line(1.7) + "\n" + _txt_line(1.2, 0.6) + "\n")
    with pytest.raises(ValueError, match=r"clip_000003.txt, line 1: 'track id' must be an "
                       "integer track id; got 1.7"):  # fmt: skip
        read_ultralytics(tmp_path, image_size=(100, 100), save_conf=True)


def test_ultralytics_csv_refuses_track_ids_with_a_fraction(tmp_path):
    points = {"x": [5.0] * 17, "y": [6.0] * 17, "visible": [0.9] * 17}
    box = {"x1": 1.0, "y1": 2.0, "x2": 30.0, "y2": 60.0}
    rows = [{"name": "person", "class": 0, "confidence": 0.9, "box": str(box),
             "track_id": track, "keypoints": str(points)} for track in (1.7, 1.2)]  # fmt: skip
    pd.DataFrame(rows).to_csv(tmp_path / "clip_000004.csv", index=False)
    with pytest.raises(ValueError, match=r"clip_000004.csv, row 0: 'track_id' must be an integer"):
        read_ultralytics(tmp_path)


# -- one detection per person and frame, in every reader ------------------------------------


def test_mmpose_refuses_a_person_twice_in_a_frame(tmp_path):
    path = _mmpose_file(tmp_path / "clip.json", [_instance(5), _instance(5, x=50.0)])
    with pytest.raises(ValueError, match=r"clip.json, frame 3, instance 1 repeats person 5 of "
                       r"clip frame 3 \(frame 3, instance 0\)"):  # fmt: skip
        read_mmpose(path)


def test_mmpose_refuses_a_frame_entry_twice(tmp_path):
    entry = {"frame_id": 3, "instances": [_instance()]}
    path = tmp_path / "clip.json"
    path.write_text(json.dumps({"instance_info": [entry, entry]}))
    with pytest.raises(ValueError, match="repeats person 0 of clip frame 3"):
        read_mmpose(path)


def test_ultralytics_refuses_a_track_twice_in_a_frame(tmp_path):
    (tmp_path / "clip_000003.txt").write_text(_txt_line(4) + "\n" + _txt_line(4, 0.6) + "\n")
    with pytest.raises(ValueError, match=r"clip_000003.txt, line 2 repeats person 4 of clip "
                       r"frame 3 \(line 1\)"):  # fmt: skip
        read_ultralytics(tmp_path, image_size=(100, 100), save_conf=True)


def test_alphapose_keeps_its_duplicate_rule(tmp_path):
    det = {"image_id": "7.jpg", "keypoints": [1.0, 2.0, 0.9] * 17, "score": 1.0, "idx": 3}
    path = tmp_path / "res.json"
    path.write_text(json.dumps([det, det]))
    with pytest.raises(ValueError, match=r"res.json, detection 1 repeats person 3 of res frame 7 "
                       r"\(detection 0\)"):  # fmt: skip
        read_alphapose(path)


# -- messages that name the entry -----------------------------------------------------------


@pytest.mark.parametrize(
    "key, value",
    [("keypoints", {"x": 1}), ("keypoint_scores", "high"), ("bbox", {"x1": 0}),
     ("bbox_score", [0.1, 0.2])],
)  # fmt: skip
def test_mmpose_values_that_are_not_numbers_name_the_instance(tmp_path, key, value):
    inst = _instance()
    inst[key] = value
    path = _mmpose_file(tmp_path / "clip.json", [_instance(), inst])
    with pytest.raises(ValueError, match=rf"clip.json: .*instance 1.*'{key}' must"):
        read_mmpose(path)


def test_predict_on_mmpose_keypoints_that_are_an_object_is_one_line(tmp_path, capsys):
    inst = _instance()
    inst["keypoints"] = {"x": 1}
    path = _mmpose_file(tmp_path / "clip.json", [inst])
    assert main(["predict", str(path), "--out", str(tmp_path / "s.csv"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "instance 0: 'keypoints' must hold numbers" in err[0], err


# -- frame numbers ----------------------------------------------------------------------------


def _table(frames):
    columns = keypoint_columns("coco18", confidence=True)
    values = np.tile(np.arange(len(columns), dtype=float) + 1, (len(frames), 1))
    table = pd.DataFrame(values, columns=columns)
    table.insert(0, "frame", frames)
    table.insert(0, "video", "v")
    return table


def test_a_frame_beyond_int64_in_a_table_is_refused(tmp_path, capsys):
    path = tmp_path / "poses.csv"
    _table([1.0, 1e20]).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"frame values that are not integers .* at row\(s\) 1 "):
        read_poses(path)
    assert main(["predict", str(path), "--out", str(tmp_path / "s.csv"), "--quiet"]) == 2
    assert "at row(s) 1 " in capsys.readouterr().err


def test_table_frames_beyond_2_53_stay_themselves(tmp_path):
    path = tmp_path / "poses.csv"
    frames = [2**53 + 1, 2**62 + 3]
    _table(frames).assign(person=[0, 0]).to_csv(path, index=False)
    assert read_poses(path)["frame"].tolist() == frames


def test_link_tracks_keeps_frames_beyond_2_53_apart():
    """One pedestrian over four frames from 2**53: through float64, frames 2**53 and
    2**53 + 1 were one frame holding two detections, hence two tracks."""
    base = 2**53
    table = _table([base, base + 1, base + 2, base + 3])
    table[[c for c in table.columns if c.endswith("_x")]] += np.arange(4)[:, None]
    linked = link_tracks(table, layout="coco18")
    assert linked["track"].nunique() == 1
    assert linked["frame"].tolist() == [base, base + 1, base + 2, base + 3]


def test_link_tracks_refuses_a_frame_beyond_int64():
    with pytest.raises(ValueError, match=r"rows \[1\] do not \(whole"):
        link_tracks(_table([1.0, 1e20]), layout="coco18")


# -- formats and the state filter -----------------------------------------------------------


def test_an_alphapose_list_is_alphapose_whatever_keys_a_detection_has(tmp_path):
    path = tmp_path / "results.json"
    det = {"image_id": "1.jpg", "keypoints": [0.0] * 51, "people": [1, 2], "score": 1.0}
    path.write_text(json.dumps([det]))
    assert detect_pose_format(path) == "alphapose"
    openpose = tmp_path / "clip_000000000001_keypoints.json"
    openpose.write_text(json.dumps({"version": 1.3, "people": []}))
    assert detect_pose_format(openpose) == "openpose"


def test_an_empty_json_list_asks_for_the_format(tmp_path):
    path = tmp_path / "results.json"
    path.write_text("[]\n")
    with pytest.raises(ValueError, match="empty JSON list .* pass the format"):
        detect_pose_format(path)


def test_a_switch_probability_that_underflows_is_refused():
    proba = np.array([[1.0, 0.0, 0.0]] * 20 + [[0.0, 0.0, 1.0]] * 3)
    with pytest.raises(ValueError, match="so small that the filter's arithmetic underflows"):
        CrossingStateFilter(switch_probability=5e-324).filter(proba)
    with pytest.raises(ValueError, match="underflows"):
        CrossingStateFilter(switch_probability=5e-324).update("a", proba[0])
    smallest = np.finfo(float).tiny * 6  # 3 classes: the floor itself works
    assert not np.isnan(CrossingStateFilter(switch_probability=smallest).filter(proba)).any()


# -- an empty result is a valid file --------------------------------------------------------


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_an_empty_alphapose_list_gives_a_readable_empty_output(tmp_path, capsys, suffix):
    source = tmp_path / "alphapose-results.json"
    source.write_text("[]\n")
    out = tmp_path / f"states{suffix}"
    assert main(["predict", str(source), "--format", "alphapose", "--out", str(out)]) == 0
    table = pd.read_parquet(out) if suffix == ".parquet" else pd.read_csv(out)
    assert len(table) == 0
    assert {"video", "frame", "track", "state", "p_C", "p_NC", "p_LONG", "usable"} <= set(table)


# -- infinite keypoints: refused by every reader, naming the entry ---------------------------


def test_infinite_keypoints_are_refused_naming_the_entry(tmp_path):
    alphapose = tmp_path / "res.json"
    alphapose.write_text('[{"image_id": "1.jpg", "keypoints": [' + ",".join(["1e999"] * 51) + "]}]")
    with pytest.raises(ValueError, match=r"res.json, detection 0: keypoints must be finite"):
        read_alphapose(alphapose)
    inst = _instance()
    inst["keypoints"][3] = [float("inf"), 1.0]
    mmpose = _mmpose_file(tmp_path / "clip.json", [inst])
    with pytest.raises(ValueError, match=r"instance 0: 'keypoints' and 'keypoint_scores' must be"):
        read_mmpose(mmpose)
    (tmp_path / "clip_000003.txt").write_text(_txt_line(4).replace("0.5 0.5 0.9", "inf 0.5 0.9", 1))
    with pytest.raises(ValueError, match=r"clip_000003.txt, line 1: values must be finite"):
        read_ultralytics(tmp_path / "clip_000003.txt", image_size=(100, 100), save_conf=True)
    table = tmp_path / "poses.csv"
    _table([1, 2]).assign(neck_x=[1.0, float("inf")]).to_csv(table, index=False)
    with pytest.raises(ValueError, match=r"column 'neck_x' holds infinite values at row\(s\) 1 "):
        read_poses(table)
