"""read_mmpose, read_ultralytics, detect_pose_format and read_poses."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross.datasets import (
    detect_pose_format,
    read_mmpose,
    read_openpose,
    read_poses,
    read_ultralytics,
)

DATA = Path(__file__).parent / "data"
SIZE = (1920, 1080)


def test_mmpose_video_predictions():
    df = read_mmpose(DATA / "mmpose_coco17.json")
    assert df.attrs["layout"] == "coco17" and df.attrs["person_is_track"] is False
    assert df[["frame", "person"]].values.tolist() == [[1, 0], [1, 1], [2, 0]]
    assert list(df.columns[:8]) == ["video", "frame", "person", "score", "xtl", "ytl", "xbr", "ybr"]
    assert list(df.columns[8:]) == keypoint_columns("coco17", confidence=True)
    raw = json.loads((DATA / "mmpose_coco17.json").read_text())["instance_info"]
    first = raw[0]["instances"][0]
    assert df.loc[0, "l_shoulder_x"] == first["keypoints"][5][0]
    assert df.loc[0, "xbr"] == first["bbox"][0][2] and df.loc[0, "score"] == first["bbox_score"]
    # a keypoint with score 0 is missing
    assert np.isnan(df.loc[2, "l_wrist_x"]) and df.loc[2, "l_wrist_c"] == 0
    assert list(df.attrs["frames"]) == [("mmpose_coco17", 1), ("mmpose_coco17", 2)]


def test_mmpose_single_image_list_and_track_ids(tmp_path):
    inst = {"keypoints": [[1.0, 2.0]] * 17, "keypoint_scores": [0.5] * 17, "track_id": 7}
    path = tmp_path / "results_frame_0042.json"
    path.write_text(json.dumps([inst]))
    df = read_mmpose(path)
    assert df[["video", "frame", "person"]].values.tolist() == [["frame_0042", 42, 7]]
    assert df.attrs["person_is_track"] is True
    assert df[["xtl", "ybr"]].isna().all(axis=None)  # no bbox given


def _inferencer_folder(folder, frames=(3, 1, 2)):
    """What MMPoseInferencer(...)(image_folder, pred_out_dir=folder) writes: one
    <image stem>.json per image, each the list of its instances."""
    folder.mkdir()
    for frame in frames:
        inst = {"keypoints": [[frame, 2.0]] * 17, "keypoint_scores": [0.5] * 17,
                "bbox": [[0.0, 0.0, 9.0, 9.0]], "bbox_score": 0.9}  # fmt: skip
        people = [inst] * (frame != 2)  # frame 2: nobody
        (folder / f"{frame:06d}.json").write_text(json.dumps(people))
    return folder


def test_mmpose_folder_of_per_image_predictions(tmp_path):
    folder = _inferencer_folder(tmp_path / "walk")
    (folder / "._000001.json").write_bytes(b"\x00\x05\x16\x07")  # macOS AppleDouble
    with pytest.warns(UserWarning, match=r"Skipped 1 hidden file .*\._000001.json"):
        df = read_mmpose(folder)
    assert df[["video", "frame", "l_hip_x"]].values.tolist() == [["walk", 1, 1.0], ["walk", 3, 3.0]]
    assert list(df.attrs["frames"]) == [("walk", 1), ("walk", 2), ("walk", 3)]
    assert detect_pose_format(folder) == "mmpose"
    with pytest.warns(UserWarning, match="hidden"):
        assert read_poses(folder).equals(df)
    (folder / "._000001.json").unlink()
    (folder / "notes.json").write_text("[]")
    with pytest.raises(ValueError, match=r"notes.json: .*need a frame number in the file name"):
        read_mmpose(folder)
    with pytest.raises(FileNotFoundError, match=r"no MMPose predictions \(\*.json\)"):
        read_mmpose((tmp_path / "empty").mkdir() or tmp_path / "empty")


def test_mmpose_folder_of_video_files_and_duplicates(tmp_path):
    folder = tmp_path / "preds"
    folder.mkdir()
    inst = {"keypoints": [[1.0, 2.0]] * 17, "keypoint_scores": [0.5] * 17}
    # the inferencer's file for a video: a list of frame_id entries
    for video in ("a", "b"):
        entries = [{"frame_id": i, "instances": [inst]} for i in range(2)]
        (folder / f"{video}.json").write_text(json.dumps(entries))
    df = read_mmpose(folder)
    assert df[["video", "frame"]].values.tolist() == [["a", 0], ["a", 1], ["b", 0], ["b", 1]]
    (folder / "copy").mkdir()
    (folder / "copy" / "a.json").write_text((folder / "a.json").read_text())
    with pytest.raises(ValueError, match=r"a.json and .*a.json both hold a frame 0"):
        read_mmpose(folder)


@pytest.mark.parametrize(
    "content, message",
    [
        ({"instance_info": [{"frame_id": 1, "instances": [{"keypoints": [[0, 0]] * 16}]}]},
         r"frame entry 0 \(frame 1\), instance 0: expected 17 keypoints"),
        ({"instance_info": [{"frame_id": "a", "instances": []}]}, "no integer 'frame_id'"),
        ({"something": 1}, "expected MMPose predictions"),
    ],
)  # fmt: skip
def test_mmpose_errors_name_file_and_entry(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(ValueError, match=message) as info:
        read_mmpose(path)
    assert str(path) in str(info.value)


def test_ultralytics_txt_denormalizes_and_marks_missing():
    df = read_ultralytics(DATA / "ultralytics_txt", image_size=SIZE)
    assert df[["video", "frame", "person"]].values.tolist() == [
        ["clip", 1, 0], ["clip", 1, 1], ["clip", 2, 0]
    ]  # fmt: skip
    assert df.attrs["person_is_track"] is False
    first = (DATA / "ultralytics_txt" / "clip_000001.txt").read_text().split("\n")[0].split()
    values = np.array(first, dtype=float)
    cx, cy, w, h = values[1:5] * [1920, 1080, 1920, 1080]
    assert df.loc[0, ["xtl", "ytl", "xbr", "ybr"]].tolist() == pytest.approx(
        [cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2]
    )
    assert df.loc[0, "nose_x"] == pytest.approx(values[5] * 1920)
    assert df.loc[0, "nose_c"] == values[7]
    assert (df["score"] == values[-1]).all()  # save_conf detected from the width
    assert np.isnan(df.loc[2, "l_ear_x"]) and df.loc[2, "l_ear_c"] == 0


def test_ultralytics_folder_skips_hidden_files_and_says_so(tmp_path):
    folder = tmp_path / "labels"
    shutil.copytree(DATA / "ultralytics_txt", folder)
    first = sorted(folder.glob("*.txt"))[0]
    (folder / f"._{first.name}").write_bytes(b"\x00\x05\x16\x07\xff")  # macOS AppleDouble
    with pytest.warns(UserWarning, match=rf"Skipped 1 hidden file .*\._{first.name}"):
        df = read_ultralytics(folder, image_size=SIZE)
    assert df.equals(read_ultralytics(DATA / "ultralytics_txt", image_size=SIZE))


def test_ultralytics_txt_needs_image_size_and_names_bad_lines(tmp_path):
    with pytest.raises(ValueError, match="image_size"):
        read_ultralytics(DATA / "ultralytics_txt")
    bad = tmp_path / "clip_1.txt"
    bad.write_text("0 0.5 0.5 0.1 0.1 0.2 0.3\n")
    with pytest.raises(ValueError, match=r"clip_1.txt, line 1: 7 values fit no COCO-17"):
        read_ultralytics(bad, image_size=SIZE)


def test_ultralytics_txt_ambiguous_tail(tmp_path):
    pose = " ".join(["0.5 0.5 0.9"] * 17)
    path = tmp_path / "clip_3.txt"
    path.write_text(f"0 0.5 0.5 0.1 0.4 {pose} 4\n0 0.5 0.5 0.1 0.4 {pose} 9\n")
    df = read_ultralytics(path, image_size=SIZE)  # whole numbers > 1: track ids
    assert df["person"].tolist() == [4, 9] and df.attrs["person_is_track"]
    path.write_text(f"0 0.5 0.5 0.1 0.4 {pose} 1\n")
    with pytest.raises(ValueError, match="pass save_conf"):
        read_ultralytics(path, image_size=SIZE)
    assert read_ultralytics(path, image_size=SIZE, save_conf=True)["score"].tolist() == [1.0]


def test_ultralytics_txt_without_visibility(tmp_path):
    path = tmp_path / "cam_10.txt"
    path.write_text("0 0.5 0.5 0.1 0.4 " + " ".join(["0.25 0.5"] * 17) + "\n")
    df = read_ultralytics(path, image_size=SIZE)
    assert list(df.columns[8:]) == keypoint_columns("coco17")
    assert df.loc[0, "r_ankle_y"] == 540.0 and df.loc[0, "frame"] == 10


def test_ultralytics_csv_tracked():
    df = read_ultralytics(DATA / "ultralytics_csv")
    assert df.attrs["person_is_track"] is True
    assert df[["frame", "person"]].values.tolist() == [[1, 1], [1, 2], [2, 1], [2, 2]]
    raw = pd.read_csv(DATA / "ultralytics_csv" / "clip_000002.csv")
    assert df.loc[3, "score"] == raw.loc[0, "confidence"]  # track 2 is the first row there
    assert df.loc[3, "xtl"] == eval(raw.loc[0, "box"])["x1"]  # noqa: S307 - test data


def test_ultralytics_csv_errors(tmp_path):
    path = tmp_path / "clip_5.csv"
    path.write_text('name,class,confidence,box,keypoints\nperson,0,0.9,"[1, 2]","{}"\n')
    with pytest.raises(ValueError, match=r"clip_5.csv, row 0: column 'box' is not a dict"):
        read_ultralytics(path)


def test_detect_pose_format():
    assert detect_pose_format(DATA / "openpose_body25") == "openpose"
    assert detect_pose_format(DATA / "alphapose_coco17.json") == "alphapose"
    assert detect_pose_format(DATA / "mmpose_coco17.json") == "mmpose"
    assert detect_pose_format(DATA / "ultralytics_txt") == "ultralytics"
    assert detect_pose_format(DATA / "ultralytics_csv") == "ultralytics"
    assert detect_pose_format(DATA / "ultralytics_csv" / "clip_000001.csv") == "ultralytics"


def test_detect_pose_format_errors(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="empty"):
        detect_pose_format(tmp_path / "empty")
    odd = tmp_path / "poses.xml"
    odd.write_text("<a/>")
    with pytest.raises(ValueError, match="poses.xml: unknown pose format"):
        detect_pose_format(odd)
    other = tmp_path / "other.json"
    other.write_text('{"frames": []}')
    with pytest.raises(ValueError, match="other.json: unknown JSON pose format"):
        detect_pose_format(other)


def test_read_poses_tidy_table_round_trip(tmp_path):
    poses = read_openpose(DATA / "openpose_body25")
    path = tmp_path / "poses.csv"
    poses.to_csv(path, index=False)
    again = read_poses(path)
    assert again.attrs["layout"] == "body25"
    pd.testing.assert_frame_equal(again[poses.columns], poses, check_dtype=False)


def test_read_poses_tidy_table_errors(tmp_path):
    path = tmp_path / "poses.csv"
    pd.DataFrame({"frame": [1], "a_x": [1.0]}).to_csv(path, index=False)
    with pytest.raises(ValueError, match="poses.csv: no keypoint columns of a known layout"):
        read_poses(path)
    table = read_openpose(DATA / "openpose_body25")
    table = pd.concat([table.assign(video="a"), table.assign(video="b"), table.assign(video="a")])
    table.to_csv(path, index=False)
    with pytest.raises(ValueError, match="rows of video 'a' are not together"):
        read_poses(path)
