"""JAAD 2.0 annotations + OpenPose output -> labelled poses, on the real sample.

Facts asserted here were read off the sample's XML files:

- behaviour-annotated pedestrians (``<track label="pedestrian">``) and their
  ``motion_direction`` (``annotations_attributes``): video_0001 0_1_2b,
  0_1_3b; video_0005 0_5_12b, 0_5_13b, 0_5_14b, 0_5_16b, 0_5_18b, 0_5_19b;
  video_0017 0_17_74b, all LONG; video_0054 0_54_239b, video_0066 0_66_308b
  and the eight of video_0067, all LAT;
- 0_1_3b stands in frames 0-363 and walks in 364-568; 0_67_319b walks in
  26-149, stands in 150-205 and walks again in 206-239;
- 0_66_308b is ``cross="crossing"`` in frames 91-251 (its ``crossing_point``
  attribute is 91) and not crossing in 45-90 and 252-329; 0_54_239b crosses
  in 0-327 and not in 328-350.
"""

import shutil

import numpy as np
import pandas as pd
import pytest

from skcross import STABLE_KEYPOINTS, convert_layout, keypoint_columns, make_paper_pipeline
from skcross.datasets import FilterReport, load_jaad, load_jaad_boxes, read_openpose

LONG_PEDESTRIANS = {
    "video_0001": {"0_1_2b", "0_1_3b"},
    "video_0005": {"0_5_12b", "0_5_13b", "0_5_14b", "0_5_16b", "0_5_18b", "0_5_19b"},
    "video_0017": {"0_17_74b"},
}
LAT_PEDESTRIANS = {
    "video_0054": {"0_54_239b"},
    "video_0066": {"0_66_308b"},
    "video_0067": {f"0_67_{n}b" for n in (311, 312, 315, 319, 320, 323, 324, 325)},
}


@pytest.fixture(scope="module")
def paper_boxes(jaad_sample_dir):
    return load_jaad_boxes(jaad_sample_dir, return_report=True)


@pytest.fixture(scope="module")
def joined(jaad_sample_dir):
    return load_jaad(jaad_sample_dir, jaad_sample_dir / "openpose", return_report=True)


def _frames(boxes, ped_id, label=None):
    rows = boxes[boxes.ped_id == ped_id]
    if label is not None:
        rows = rows[rows.label == label]
    return set(rows.frame)


def test_pedestrians_and_motion_directions(paper_boxes):
    boxes, _ = paper_boxes
    found = boxes.groupby("video").ped_id.agg(set).to_dict()
    assert found == {**LONG_PEDESTRIANS, **LAT_PEDESTRIANS}
    direction = boxes.groupby("ped_id").motion_direction.agg(set)
    for peds, value in ((LONG_PEDESTRIANS, "LONG"), (LAT_PEDESTRIANS, "LAT")):
        for ped in set().union(*peds.values()):
            assert direction[ped] == {value}


def test_paper_mapping_long_pedestrians_are_long_where_they_walk(paper_boxes):
    boxes, report = paper_boxes
    long_rows = boxes[boxes.video.isin(LONG_PEDESTRIANS)]
    walking = long_rows.action == "walking"
    assert walking.sum() > 1000
    assert (long_rows.label[walking] == "LONG").all()
    assert (long_rows.label[~walking] == "NC").all()
    assert _frames(boxes, "0_1_3b", "NC") == set(range(0, 364))
    assert _frames(boxes, "0_1_3b", "LONG") == set(range(364, 569))
    assert len(boxes[boxes.ped_id == "0_17_74b"]) == 270  # walks in all 270 frames


def test_paper_mapping_lateral_walkers_cross_and_standers_do_not(paper_boxes):
    boxes, report = paper_boxes
    assert _frames(boxes, "0_67_319b", "NC") == set(range(150, 206))
    assert _frames(boxes, "0_67_319b", "C") == set(range(26, 150)) | set(range(206, 240))
    # the paper's mapping ignores the per-frame cross attribute
    assert _frames(boxes, "0_66_308b", "C") == set(range(45, 330))
    # nothing in the sample lacks a label under it
    assert report.kept == report.total == len(boxes)
    assert report.labels == {k: int((boxes.label == k).sum()) for k in ("C", "NC", "LONG")}
    assert report.labels["LONG"] > 1000 and report.labels["NC"] == 364 + 56


def test_cross_mapping_follows_the_cross_attribute(jaad_sample_dir):
    boxes, report = load_jaad_boxes(jaad_sample_dir, mapping="cross", return_report=True)
    assert _frames(boxes, "0_66_308b", "C") == set(range(91, 252))
    assert _frames(boxes, "0_66_308b") == set(range(91, 252))  # walking LAT, not crossing: out
    assert _frames(boxes, "0_54_239b") == set(range(0, 328))
    assert _frames(boxes, "0_67_319b", "NC") == set(range(150, 206))
    long_rows = boxes[boxes.video.isin(LONG_PEDESTRIANS)]
    assert set(long_rows.label) == {"LONG", "NC"}
    reason = (
        "no label under mapping 'cross' (action=walking, cross=not-crossing, motion_direction=LAT)"
    )
    assert report.kept == len(boxes) and report.total - report.kept == report.removed[reason]
    # 0_66_308b contributes 124 not-crossing walking frames, 0_54_239b 23
    sample = load_jaad_boxes(jaad_sample_dir, mapping="cross", videos=[54, 66], return_report=True)
    assert sample[1].removed[reason] == 23 + 124


def test_whole_path_on_real_openpose(joined, jaad_sample_dir):
    data, report = joined
    assert list(data.columns[:8]) == [
        "video", "ped_id", "frame", "label", "xtl", "ytl", "xbr", "ybr"
    ]  # fmt: skip
    assert list(data.columns[8:]) == keypoint_columns("coco18", confidence=True)
    assert len(data) == report.kept > 200
    assert report.kept + sum(report.removed.values()) == report.total
    steps = list(report.removed)
    assert steps[-2:] == [
        "mean confidence of the 9 stable keypoints < 0.6",
        "a stable keypoint's confidence < 0.5",
    ]
    assert report.removed["frame not processed by the pose estimator"] > 1000
    assert report.removed["no pose in the box"] > 0
    # only the LAT videos have OpenPose output, and all their walkers map to C
    assert set(data.video) == {"video_0054", "video_0066", "video_0067"}
    assert set(data.label) == {"C"} and report.labels == {"C": len(data), "NC": 0, "LONG": 0}
    # the poses are the sample's own numbers, frame by frame
    raw = read_openpose(jaad_sample_dir / "openpose")
    first = data.iloc[0]
    match = raw[(raw.video == first.video) & (raw.frame == first.frame)]
    assert (match.neck_x == first.neck_x).any()


def test_filters_hold_on_every_kept_pose(joined, paper_boxes):
    data, _ = joined
    conf = data[[f"{kp}_c" for kp in STABLE_KEYPOINTS]].to_numpy()
    assert (conf.mean(axis=1) >= 0.6).all() and (conf >= 0.5).all()
    assert ((data.xbr - data.xtl) > 60).all()
    boxes, _ = paper_boxes
    occlusion = data.merge(boxes, on=["video", "ped_id", "frame"]).occlusion
    assert len(occlusion) == len(data) and "full" not in set(occlusion)
    assert not data.duplicated(["video", "frame", "neck_x", "neck_y"]).any()  # one box per pose


def test_every_joined_pose_lies_in_its_box(joined):
    data, _ = joined
    x = data[[f"{kp}_x" for kp in STABLE_KEYPOINTS]].to_numpy()
    y = data[[f"{kp}_y" for kp in STABLE_KEYPOINTS]].to_numpy()
    x1, y1, x2, y2 = (data[c].to_numpy()[:, None] for c in ("xtl", "ytl", "xbr", "ybr"))
    w, h = x2 - x1, y2 - y1
    inside = (x >= x1 - 0.1 * w) & (x <= x2 + 0.1 * w) & (y >= y1 - 0.1 * h) & (y <= y2 + 0.1 * h)
    assert (inside.sum(axis=1) >= 5).all()
    # the torso centre lies in the box itself
    cx, cy = x[:, [0, 3, 4]].mean(axis=1), y[:, [0, 3, 4]].mean(axis=1)
    assert ((cx > data.xtl) & (cx < data.xbr) & (cy > data.ytl) & (cy < data.ybr)).all()


def test_coco17_poses_join_the_same_boxes(joined, jaad_sample_dir):
    data, _ = joined
    coco17 = convert_layout(read_openpose(jaad_sample_dir / "openpose"), "body25", "coco17")
    other, report = load_jaad(jaad_sample_dir, coco17, layout="coco17", return_report=True)
    assert list(other.columns[8:]) == keypoint_columns("coco17", confidence=True)
    same = set(zip(other.ped_id, other.frame, strict=True))
    same &= set(zip(data.ped_id, data.frame, strict=True))
    assert len(same) >= 0.9 * len(data)


def test_filters_can_be_switched_off(jaad_sample_dir, joined):
    data, _ = joined
    loose, report = load_jaad(
        jaad_sample_dir, jaad_sample_dir / "openpose", min_box_width=None, drop_occluded=None,
        min_mean_confidence=None, min_keypoint_confidence=None, return_report=True,
    )  # fmt: skip
    assert len(loose) > len(data)
    assert not any("confidence" in step or "width" in step for step in report.removed)


def test_report_prints_and_tabulates(joined):
    _, report = joined
    text = str(report)
    assert text.splitlines()[0] == f"{report.total} annotated pedestrian boxes"
    assert f"= {report.kept} kept (C {report.kept}, NC 0, LONG 0)" in text
    assert "removed: box width <= 60 px" in text
    table = report.to_frame()
    assert table.remaining.iloc[-1] == report.kept
    assert repr(report) == f"<FilterReport: {report.kept} of {report.total} {report.what} kept>"
    untouched = FilterReport("x", 3)  # no filter yet: all kept
    assert untouched.kept == 3 and str(untouched) == "3 x\n  = 3 kept"


def test_xy_groups_train_the_paper_pipeline(joined):
    data, _ = joined
    X = data[keypoint_columns("coco18", confidence=True)]
    both = data.copy()
    both.loc[both.index[::2], "label"] = "NC"  # any second label, to be able to fit
    pipe = make_paper_pipeline(hidden_layer_sizes=(8,), max_epochs=1, random_state=0)
    pipe.fit(X, both.label)
    np.testing.assert_array_equal(pipe.feature_names_in_, X.columns)
    # the confidence filters keep only poses whose 9 stable keypoints are all
    # there: every kept pose normalizes, nothing is left for the imputer
    assert np.isfinite(pipe[:2].transform(X)).all()
    assert set(pipe.predict(X)) <= {"C", "NC"}
    assert data.ped_id.nunique() >= 5  # groups for a grouped split


def test_bad_input(jaad_sample_dir, tmp_path):
    with pytest.raises(FileNotFoundError, match=str(tmp_path / "annotations")):
        load_jaad_boxes(tmp_path)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        load_jaad(jaad_sample_dir, tmp_path / "nowhere")
    with pytest.raises(ValueError, match="paper.*cross|cross.*paper"):
        load_jaad_boxes(jaad_sample_dir, mapping="lateral")
    with pytest.raises(ValueError, match="coco18"):
        load_jaad(jaad_sample_dir, jaad_sample_dir / "openpose", layout="mpii")
    with pytest.raises(FileNotFoundError, match="video_0099.xml"):
        load_jaad_boxes(jaad_sample_dir, videos=[99])
    root = tmp_path / "jaad"
    shutil.copytree(jaad_sample_dir / "annotations", root / "annotations")
    shutil.copytree(jaad_sample_dir / "annotations_attributes", root / "annotations_attributes")
    (root / "annotations" / "video_0066.xml").write_text("<annotations><track>")
    with pytest.raises(ValueError, match=r"Malformed JAAD XML in .*video_0066\.xml"):
        load_jaad_boxes(root)
    (root / "annotations_attributes" / "video_0017_attributes.xml").unlink()
    with pytest.raises(FileNotFoundError, match="video_0017_attributes.xml"):
        load_jaad_boxes(root, videos=["video_0017"])


def test_a_frame_without_any_pose_counts_its_box(jaad_sample_dir):
    poses = read_openpose(jaad_sample_dir / "openpose" / "video_0066")
    frames = poses.attrs["frames"]
    emptied = poses[poses.frame != 170].copy()
    emptied.attrs = {"layout": "body25", "frames": frames}  # frame 170 ran, found nobody
    data, report = load_jaad(jaad_sample_dir, emptied, videos=[66], return_report=True)
    kept, full = load_jaad(jaad_sample_dir, poses, videos=[66], return_report=True)
    assert 170 in set(kept.frame) and 170 not in set(data.frame)
    assert report.removed["no pose in the box"] == full.removed["no pose in the box"] + 1
    assert report.kept == full.kept - 1


def test_pose_table_without_frame_list_says_empty_frames_look_unprocessed(jaad_sample_dir):
    poses = read_openpose(jaad_sample_dir / "openpose" / "video_0054")
    poses = poses[poses.frame != 200]  # processed frame 200 now has nobody in it
    rebuilt = pd.DataFrame(poses.to_dict("list"))  # as read back from CSV: no attrs
    with_list = load_jaad(jaad_sample_dir, poses, videos=[54]).attrs["filter_report"]
    without = load_jaad(jaad_sample_dir, rebuilt, videos=[54]).attrs["filter_report"]
    assert with_list.kept == without.kept
    step = "frame not processed by the pose estimator"
    assert (
        with_list.removed[step] + 1
        == without.removed[step + " (or nobody detected: the pose table has no attrs['frames'])"]
    )


def test_pose_index_joins_rows_back_to_their_detections(jaad_sample_dir):
    poses = read_openpose(jaad_sample_dir / "openpose")
    poses.index = poses.index * 10 + 3  # labels, not positions
    data = load_jaad(jaad_sample_dir, poses)
    source = poses.loc[data.attrs["pose_index"]]
    assert source.video.tolist() == data.video.tolist()
    assert source.frame.tolist() == data.frame.tolist()
    columns = keypoint_columns("coco18", confidence=True)
    np.testing.assert_array_equal(source[columns].to_numpy(), data[columns].to_numpy())


def test_the_report_counts_the_pose_detections_left_in_no_box(joined, jaad_sample_dir):
    data, report = joined
    poses = read_openpose(jaad_sample_dir / "openpose")
    total = len(poses)  # every detection of the sample is in an annotated video
    matched = len(data) + sum(n for reason, n in report.steps if "confidence" in reason)
    assert report.notes == [
        f"{total - matched} of the {total} pose detections in these videos lie in no box "
        "kept above: people not annotated as pedestrians, or in boxes removed; they are "
        "not in the table"
    ]
    assert f"  ({report.notes[0]})" in str(report).splitlines()


def test_an_infinite_keypoint_value_is_an_error_naming_its_row(jaad_sample_dir):
    # as in the pipelines: a missing keypoint is NaN or confidence 0, infinity is broken input
    poses = read_openpose(jaad_sample_dir / "openpose" / "video_0054")
    poses.loc[poses.index[4], "r_knee_y"] = np.inf
    with pytest.raises(
        ValueError, match=r"infinite values in the columns \['r_knee_y'\] at row\(s\) 4;"
    ):
        load_jaad(jaad_sample_dir, poses, videos=[54])
