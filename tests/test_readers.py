"""Pose-estimator readers and layout conversion, on hand-made and real files."""

import json
import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skcross import convert_layout, get_layout, keypoint_columns
from skcross.datasets import read_alphapose, read_openpose, read_poses
from skcross.datasets._formats import iter_pose_videos

DATA = Path(__file__).parent / "data"


def test_openpose_body25_directory():
    df = read_openpose(DATA / "openpose_body25")
    assert df.attrs["layout"] == "body25"
    assert list(df.columns) == ["video", "frame", "person"] + keypoint_columns(
        "body25", confidence=True
    )
    assert df[["video", "frame", "person"]].values.tolist() == [["clip", 3, 0], ["clip", 3, 1]]
    # the empty frame was read, it just has nobody in it
    assert list(df.attrs["frames"]) == [("clip", 3), ("clip", 4)]
    assert df.loc[0, "mid_hip_x"] == 401.0 and df.loc[0, "r_heel_c"] == 0.57
    # 0, 0, 0 is how OpenPose marks a missing keypoint: NaN coordinates
    second = df.loc[1]
    assert np.isnan(second.l_elbow_x) and np.isnan(second.l_wrist_y) and second.l_ear_c == 0
    assert second.l_shoulder_c == 0.42


def test_frames_in_attrs_cost_pandas_no_copy(tmp_path):
    # pandas deep-copies attrs on every operation: the frames must not be copied
    pose = [10.0, 20.0, 0.9] * 25
    for video in ("a", "b"):
        for frame in range(3):
            people = [{"pose_keypoints_2d": pose}] if frame else []
            path = tmp_path / f"{video}_{frame:012d}_keypoints.json"
            path.write_text(json.dumps({"people": people}))
    df = read_openpose(tmp_path)
    frames = df.attrs["frames"]
    assert (df["neck_x"] + 1).attrs["frames"] is frames
    assert df[df.frame > 1].attrs["frames"] is frames
    assert df.assign(x=1).attrs["frames"] is frames
    # still a tuple of pairs: pickled, written to Parquet metadata (JSON), split per video
    assert pickle.loads(pickle.dumps(frames)) == frames
    assert json.loads(json.dumps(df.attrs))["frames"][0] == ["a", 0]
    videos = list(iter_pose_videos(tmp_path))
    assert [list(v.load().attrs["frames"]) for v in videos] == [
        [(v, f) for f in range(3)] for v in ("a", "b")
    ]
    assert read_poses(tmp_path).attrs["frames"] == frames


def test_openpose_coco18_single_file_and_list():
    path = DATA / "openpose_coco18" / "clip_000000000010_keypoints.json"
    one = read_openpose(path)
    listed = read_openpose([path])
    assert one.attrs["layout"] == "coco18" and one.equals(listed)
    assert one.loc[0, "frame"] == 10 and one.loc[0, "neck_y"] == 330.0
    assert np.isnan(one.loc[0, "l_ear_x"])  # confidence 0.00


def test_openpose_frame_only_names_take_the_folder(tmp_path):
    folder = tmp_path / "video_0007"
    folder.mkdir()
    (folder / "000000000042_keypoints.json").write_text(
        json.dumps({"people": [{"pose_keypoints_2d": [1.0, 2.0, 0.5] * 18}]})
    )
    df = read_openpose(tmp_path)
    assert df[["video", "frame"]].values.tolist() == [["video_0007", 42]]


def test_openpose_keypoint_with_nan_confidence_is_missing(tmp_path):
    # the rules' missing mask: NaN confidence is missing like 0 (json writes NaN)
    pose = [1.0, 2.0, 0.5] * 18
    pose[2], pose[5] = float("nan"), 0.0
    (tmp_path / "clip_000000000001_keypoints.json").write_text(
        json.dumps({"people": [{"pose_keypoints_2d": pose}]})
    )
    df = read_openpose(tmp_path)
    assert np.isnan(df.loc[0, ["nose_x", "nose_y", "neck_x", "neck_y"]].astype(float)).all()
    assert df.loc[0, "r_shoulder_x"] == 1.0


def test_openpose_empty_body_entries_are_skipped_and_counted(tmp_path):
    pose = [1.0, 2.0, 0.5] * 25
    people = [{"pose_keypoints_2d": []}, {"pose_keypoints_2d": pose}]
    (tmp_path / "clip_000000000001_keypoints.json").write_text(json.dumps({"people": people}))
    with pytest.warns(UserWarning, match=r"Skipped 1 OpenPose person entry .*#0"):
        df = read_openpose(tmp_path)
    assert len(df) == 1 and df["person"].tolist() == [1]
    assert df.attrs["empty_poses"] == 1 and df.attrs["layout"] == "body25"


def test_openpose_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        read_openpose(tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="No .*_keypoints.json"):
        read_openpose(tmp_path)
    odd = tmp_path / "clip_000000000001_keypoints.json"
    odd.write_text(json.dumps({"people": [{"pose_keypoints_2d": [1.0, 2.0, 0.5] * 19}]}))
    with pytest.raises(ValueError, match=r"clip_000000000001_keypoints.json.*19 keypoints"):
        read_openpose(odd)
    broken = tmp_path / "clip_000000000002_keypoints.json"
    broken.write_text("{not json")
    with pytest.raises(ValueError, match="clip_000000000002_keypoints.json.*not valid JSON"):
        read_openpose(broken)
    mixed = [
        DATA / "openpose_body25" / "clip_000000000003_keypoints.json",
        DATA / "openpose_coco18" / "clip_000000000010_keypoints.json",
    ]
    with pytest.raises(ValueError, match="one layout at a time"):
        read_openpose(mixed)
    with pytest.raises(ValueError, match="'coco18' has 18"):
        read_openpose(mixed[0], layout="coco18")


def test_openpose_folder_skips_hidden_files_and_says_so(tmp_path):
    pose = [1.0, 2.0, 0.5] * 25
    (tmp_path / "clip_000000000001_keypoints.json").write_text(
        json.dumps({"people": [{"pose_keypoints_2d": pose}]})
    )
    # a macOS AppleDouble companion (binary, not JSON) and a notebook checkpoint copy
    (tmp_path / "._clip_000000000001_keypoints.json").write_bytes(b"\x00\x05\x16\x07\xff")
    (tmp_path / ".ipynb_checkpoints").mkdir()
    (tmp_path / ".ipynb_checkpoints" / "clip_000000000001_keypoints.json").write_text("{}")
    with pytest.warns(UserWarning, match=r"Skipped 2 hidden files .*\._clip_000000000001"):
        df = read_openpose(tmp_path)
    assert len(df) == 1 and list(df.attrs["frames"]) == [("clip", 1)]
    with pytest.warns(UserWarning, match="Skipped 2 hidden files"):
        assert len(read_poses(tmp_path)) == 1
    (tmp_path / "clip_000000000001_keypoints.json").unlink()
    with pytest.warns(UserWarning), pytest.raises(FileNotFoundError, match="only 2 hidden"):
        read_openpose(tmp_path)


def test_openpose_file_without_people_list(tmp_path):
    path = tmp_path / "clip_000000000001_keypoints.json"
    path.write_text(json.dumps({"version": 1.3, "persons": []}))
    with pytest.raises(ValueError, match=r"000001_keypoints.json: .*'people' list; got an obj"):
        read_openpose(path)
    big = {"version": 1.3, "people": None, "other": list(range(1000))}
    path.write_text(json.dumps(big))
    with pytest.raises(ValueError, match=r"000001_keypoints.json: 'people' .*; got null\.$"):
        read_openpose(path)
    path.write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"000001_keypoints.json: .*; got a JSON list\.$"):
        read_openpose(path)


def test_alphapose_coco17():
    df = read_alphapose(DATA / "alphapose_coco17.json", video="video_0001")
    assert df.attrs["layout"] == "coco17"
    assert list(df.columns[:4]) == ["video", "frame", "person", "score"]
    assert df[["frame", "person"]].values.tolist() == [[21, 1], [21, 2], [22, 1]]
    assert (df.video == "video_0001").all()
    assert df.loc[1, "score"] == 2.42 and df.loc[1, "l_ear_c"] == 0.40
    # without a video name, the results file's stem stands in
    assert (read_alphapose(DATA / "alphapose_coco17.json").video == "alphapose_coco17").all()


def test_alphapose_halpe26_takes_the_video_from_the_image_folder():
    df = read_alphapose(DATA / "alphapose_halpe26.json")
    assert df.attrs["layout"] == "halpe26"
    assert df.loc[0, ["video", "frame", "person"]].tolist() == ["video_0054", 193, 0]
    assert df.loc[0, "neck_y"] == 327.0 and df.loc[0, "r_heel_c"] == 0.61


def test_alphapose_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.json"):
        read_alphapose(tmp_path / "missing.json")
    path = tmp_path / "halpe136.json"
    path.write_text(json.dumps([{"image_id": "1.jpg", "keypoints": [0.0, 0.0, 0.1] * 136}]))
    with pytest.raises(ValueError, match=r"halpe136.json.*136 keypoints.*17 \(coco17\)"):
        read_alphapose(path)
    path.write_text(json.dumps({"image_id": "1.jpg"}))
    with pytest.raises(ValueError, match="halpe136.json.*list of detections"):
        read_alphapose(path)


def test_coco17_to_coco18_neck_is_mid_shoulders_with_the_lower_confidence():
    df = read_alphapose(DATA / "alphapose_coco17.json")
    out = convert_layout(df, "coco17", "coco18")
    assert list(out.columns) == ["video", "frame", "person", "score"] + keypoint_columns(
        "coco18", confidence=True
    )
    assert out.attrs["layout"] == "coco18"
    np.testing.assert_allclose(out.neck_x, (df.r_shoulder_x + df.l_shoulder_x) / 2)
    np.testing.assert_allclose(out.neck_c, np.minimum(df.r_shoulder_c, df.l_shoulder_c))
    for kp in ("nose", "r_hip", "l_ankle"):
        np.testing.assert_array_equal(out[f"{kp}_x"], df[f"{kp}_x"])


def test_derived_keypoint_is_missing_when_a_part_is():
    layout = get_layout("coco17")
    pose = np.ones((2, 17, 3))
    pose[1, layout.index("l_shoulder")] = [np.nan, np.nan, 0.0]
    out = convert_layout(pose, "coco17", "coco18")
    neck = get_layout("coco18").index("neck")
    assert out[0, neck].tolist() == [1.0, 1.0, 1.0]
    assert np.isnan(out[1, neck, :2]).all() and out[1, neck, 2] == 0
    # 2-D without confidences: NaN propagates
    flat = convert_layout(pose[:, :, :2].reshape(2, -1), "coco17", "coco18")
    assert flat.shape == (2, 36) and np.isnan(flat[1, 2 * neck])


def test_body25_to_coco18_is_a_selection_and_halpe_keeps_its_neck():
    df = read_openpose(DATA / "openpose_body25")
    out = convert_layout(df, "body25", "coco18")
    cols = keypoint_columns("coco18", confidence=True)
    pd.testing.assert_frame_equal(out[cols], df[cols])
    halpe = read_alphapose(DATA / "alphapose_halpe26.json")
    assert convert_layout(halpe, "halpe26", "coco18").neck_y.item() == 327.0
    # down to COCO-17 and back: the neck becomes the mid-shoulder point
    back = convert_layout(convert_layout(df, "body25", "coco17"), "coco17", "coco18")
    np.testing.assert_allclose(back.neck_x, (df.r_shoulder_x + df.l_shoulder_x) / 2)


def test_conversion_that_needs_absent_keypoints_raises():
    with pytest.raises(ValueError, match=r"'coco18' has no \['l_big_toe'"):
        convert_layout(np.zeros((1, 54)), "coco18", "body25")
    with pytest.raises(ValueError, match="coco18"):
        convert_layout(np.zeros((1, 54)), "coco18", "mpii")
    with pytest.raises(ValueError, match="54"):
        convert_layout(np.zeros((1, 50)), "coco18", "coco17")


def test_real_openpose_sample(jaad_sample_dir):
    df = read_openpose(jaad_sample_dir / "openpose")
    assert df.attrs["layout"] == "body25"
    assert sorted(df.video.unique()) == ["video_0054", "video_0066", "video_0067"]
    frames = pd.DataFrame(df.attrs["frames"], columns=["video", "frame"])
    assert frames.groupby("video").frame.agg(["min", "max", "size"]).values.tolist() == [
        [193, 304, 112],
        [149, 180, 32],
        [131, 232, 102],
    ]
    conf = df[[c for c in df.columns if c.endswith("_c")]].to_numpy()
    xs = df[[c for c in df.columns if c.endswith("_x")]].to_numpy()
    assert np.isnan(xs).any() and (np.isnan(xs) == (conf == 0)).all()
    assert np.nanmax(xs) <= 1920
