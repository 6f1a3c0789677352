"""Loaders that never lose or double data, and errors that name the file (issue 12).

The JAAD cases use a tiny hand-written JAAD root (two videos, a few boxes)
and OpenPose files (tests/helpers/jaad_files.py), so they need no data set.
"""

import json

import numpy as np
import pandas as pd
import pytest
from sklearn.linear_model import LogisticRegression

from skcross.datasets import (
    load_jaad,
    load_jaad_boxes,
    make_crossing_poses,
    read_alphapose,
    read_openpose,
)
from skcross.model_selection import compare_models

from helpers import POSE, jaad_box, write_jaad, write_openpose_frame


@pytest.fixture
def jaad_root(tmp_path):
    return write_jaad(
        tmp_path / "jaad",
        {
            "video_0001": [("pedestrian", [jaad_box(5, "0_1_1b"), jaad_box(6, "0_1_1b")])],
            "video_0002": [("ped", [jaad_box(5, "ped1")]), ("people", [jaad_box(5, "people1")])],
        },
    )


# -- 1: no box at all gives an empty typed table and its report ----------------------------


@pytest.mark.parametrize("videos", [[], ["video_0002"]], ids=["videos=[]", "only bystanders"])
def test_no_pedestrian_box_gives_an_empty_typed_table(jaad_root, videos):
    boxes, report = load_jaad_boxes(jaad_root, videos=videos, return_report=True)
    assert boxes.empty and report.total == 0 and report.kept == 0
    assert boxes["frame"].dtype == np.int64 and boxes["xtl"].dtype == np.float64
    full = load_jaad_boxes(jaad_root, videos=["video_0001"])
    assert list(boxes.columns) == list(full.columns)

    poses = write_openpose_frame(jaad_root / "op", "video_0001", 5, [(POSE, 0)]).parent
    data, report = load_jaad(jaad_root, poses, videos=videos, return_report=True)
    assert data.empty and report.kept == 0
    assert list(data.columns) == list(load_jaad(jaad_root, poses).columns)


def test_an_empty_annotations_folder_gives_an_empty_table(tmp_path):
    root = write_jaad(tmp_path / "jaad", {})
    boxes, report = load_jaad_boxes(root, return_report=True)
    assert boxes.empty and report.total == 0


# -- 2: duplicates are refused, naming both sources ------------------------------------------


def test_read_openpose_refuses_two_copies_of_a_run(tmp_path):
    first = write_openpose_frame(tmp_path / "run", "clip", 7, [(POSE, 0)])
    copy = write_openpose_frame(tmp_path / "run" / "backup", "clip", 7, [(POSE, 0)])
    with pytest.raises(ValueError, match="both hold clip frame 7") as info:
        read_openpose(tmp_path / "run")
    assert str(first) in str(info.value) and str(copy) in str(info.value)


def test_read_alphapose_refuses_a_repeated_person_in_one_image(tmp_path):
    det = {"image_id": "12.jpg", "keypoints": [5.0, 6.0, 0.8] * 17, "score": 1.0, "idx": 3}
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps([det, dict(det, idx=4), dict(det, idx=3)]))
    with pytest.raises(ValueError, match=r"detection 2 repeats person 3 .*\(detection 0\)"):
        read_alphapose(path)


def test_load_jaad_boxes_refuses_a_video_named_twice(jaad_root):
    with pytest.raises(ValueError, match=r"names video_0001 twice \(1 and 'video_0001'\)"):
        load_jaad_boxes(jaad_root, videos=[1, "video_0001"])


def test_load_jaad_boxes_refuses_two_boxes_of_one_pedestrian_in_a_frame(tmp_path):
    root = write_jaad(
        tmp_path / "jaad", {"video_0001": [("pedestrian", [jaad_box(5, "0_1_1b")] * 2)]}
    )
    with pytest.raises(ValueError, match=r"video_0001.xml: pedestrian 0_1_1b has two boxes"):
        load_jaad_boxes(root)


def test_one_detection_is_never_joined_to_two_pedestrians(tmp_path):
    # two pedestrians side by side in frame 5, one detection between them
    root = write_jaad(
        tmp_path / "jaad",
        {
            "video_0001": [
                ("pedestrian", [jaad_box(5, "0_1_1b")]),
                ("pedestrian", [jaad_box(5, "0_1_2b")]),
            ]
        },
    )
    folder = tmp_path / "op"
    write_openpose_frame(folder, "video_0001", 5, [(POSE, 0)])
    poses = read_openpose(folder)
    data, report = load_jaad(root, poses, return_report=True)
    assert len(data) == 1 and report.removed["no pose in the box"] == 1
    # the same detection twice (two copies of a run merged) is refused, not joined twice
    doubled = pd.concat([poses, poses.assign(person=1)], ignore_index=True)
    with pytest.raises(ValueError, match=r"1 repeated detection row\(s\), e\.g\. rows \[0, 1\]"):
        load_jaad(root, doubled)
    with pytest.raises(ValueError, match=r"repeated \(video, frame, person\)"):
        load_jaad(root, pd.concat([poses, poses], ignore_index=True))
    # two people without any keypoint found are alike, not a repeated detection
    blank = poses.assign(**{c: np.nan for c in poses.columns if c.endswith(("_x", "_y"))})
    empty_people = pd.concat([poses, blank.assign(person=1), blank.assign(person=2)])
    assert len(load_jaad(root, empty_people.reset_index(drop=True))) == 1


# -- 5: every reader error names the file and the entry --------------------------------------


def _openpose_file(tmp_path, content, name="clip_000000000003_keypoints.json"):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())
    return path


@pytest.mark.parametrize(
    "content, name, message",
    [
        (b'{"people": [], "x": "\xff"}', None, "not UTF-8 text"),
        ({"people": [{"pose_keypoints_2d": [1.0, "a", 0.5] * 18}]}, None, "person 0: keypoints "
         "must be numbers; got 'a'"),
        ({"people": 5}, None, "'people' must be a list of person entries; got int"),
        ({"people": [7]}, None, "person 0: has no 'pose_keypoints_2d'"),
        ({"people": []}, "clip_99999999999999999999_keypoints.json", "frame number "
         "99999999999999999999 is too large"),
    ],
)  # fmt: skip
def test_openpose_errors_name_the_file_and_the_person(tmp_path, content, name, message):
    path = _openpose_file(tmp_path, content, name or "clip_000000000003_keypoints.json")
    with pytest.raises(ValueError, match=message) as info:
        read_openpose(tmp_path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"idx": "seven"}, "detection 1: 'idx' must be an integer track id; got 'seven'"),
        ({"idx": 1.5}, "detection 1: 'idx' must be an integer"),
        ({"score": "high"}, "detection 1: 'score' must be a number; got 'high'"),
        ({"keypoints": [None] * 51}, "detection 1: keypoints must be numbers"),
        ({"image_id": "9" * 25 + ".jpg"}, "detection 1: frame number 9+ is too large"),
    ],
)
def test_alphapose_errors_name_the_file_and_the_detection(tmp_path, change, message):
    det = {"image_id": "12.jpg", "keypoints": [5.0, 6.0, 0.8] * 17, "score": 1.0, "idx": 3}
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps([det, {**det, "idx": 4, **change}]))
    with pytest.raises(ValueError, match=message) as info:
        read_alphapose(path)
    assert str(path) in str(info.value)


# -- 6: a frame column of strings or NaN ----------------------------------------------------


def test_load_jaad_coerces_the_frame_column_or_names_the_bad_row(jaad_root, tmp_path):
    write_openpose_frame(tmp_path / "op", "video_0001", 5, [(POSE, 0)])
    poses = read_openpose(tmp_path / "op")
    poses.attrs = {}  # as read back from a CSV
    as_text = poses.assign(frame=poses["frame"].astype(str))
    assert len(load_jaad(jaad_root, as_text)) == len(load_jaad(jaad_root, poses)) == 1
    for bad, shown in (("five", "'five'"), (np.nan, "nan"), ("5.5", "'5.5'")):
        broken = pd.concat([poses, poses.assign(person=1, frame=6)], ignore_index=True)
        broken["frame"] = broken["frame"].astype(object)
        broken.loc[1, "frame"] = bad
        with pytest.raises(ValueError, match=rf"'frame' column .* row 1 \(from 0\): {shown}"):
            load_jaad(jaad_root, broken)


# -- smaller: compare_models with integer labels; make_crossing_poses arguments --------------


def test_compare_models_takes_integer_labels():
    rng = np.random.RandomState(0)
    y = np.repeat([0, 1, 2], 20)
    X = rng.normal(size=(60, 3)) + y[:, None]
    result = compare_models(
        {"lr": LogisticRegression()}, X, y, labels=(0, 1, 2), groups=np.arange(60) % 12, cv=3,
        random_state=0,
    )  # fmt: skip
    report = result.per_class_report("lr")
    assert report["Total"].tolist() == [20, 20, 20, 60]


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_make_crossing_poses_refuses_non_finite_weights(value):
    with pytest.raises(ValueError, match="weights must be finite"):
        make_crossing_poses(30, weights={"C": value, "NC": 1.0})


def test_make_crossing_poses_refuses_an_unknown_nc_behaviour():
    with pytest.raises(ValueError, match=r"unknown behaviours \['stil'\]; they are \['still'"):
        make_crossing_poses(30, nc_behaviours={"stil": 1.0})
