"""``skcross data synth`` and ``skcross data jaad``."""

from pathlib import Path

import pandas as pd

from skcross import keypoint_columns
from skcross.cli import main

DATA = Path(__file__).parent / "data"


def test_synth_writes_the_pose_table(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    assert main(["data", "synth", "--out", str(out), "--n", "60", "--seed", "3"]) == 0
    table = pd.read_csv(out)
    assert list(table.columns) == ["ped_id", "label"] + keypoint_columns("coco18", confidence=True)
    assert len(table) == 60 and set(table.label) == {"C", "NC", "LONG"}
    counts = table.label.value_counts()
    printed = capsys.readouterr().out
    assert printed.startswith("wrote 60 poses")
    assert f"C {counts['C']}, NC {counts['NC']}, LONG {counts['LONG']}" in printed


def test_synth_sequences_without_confidence(tmp_path, capsys):
    out = tmp_path / "tracks.csv"
    args = ["data", "synth", "--out", str(out), "--sequences", "3", "--no-confidence",
            "--layout", "coco17"]  # fmt: skip
    assert main(args) == 0
    table = pd.read_csv(out)
    assert list(table.columns) == ["ped_id", "frame", "label"] + keypoint_columns("coco17")
    assert table.ped_id.nunique() == 3
    assert "3 tracks, 135 frames" in capsys.readouterr().out


def test_jaad_openpose_prints_what_each_filter_removed(tmp_path, capsys, jaad_sample_dir):
    out = tmp_path / "jaad.csv"
    args = ["data", "jaad", "--root", str(jaad_sample_dir), "--openpose",
            str(jaad_sample_dir / "openpose"), "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    table = pd.read_csv(out)
    assert "annotated pedestrian boxes" in printed
    assert "removed: box width <= 60 px" in printed
    assert f"wrote {len(table)} poses" in printed and len(table) > 200
    assert list(table.columns[:4]) == ["video", "ped_id", "frame", "label"]


def test_jaad_alphapose_and_errors(tmp_path, capsys, jaad_sample_dir):
    out = tmp_path / "jaad.csv"
    args = ["data", "jaad", "--root", str(jaad_sample_dir), "--videos", "video_0054",
            "--alphapose", str(DATA / "alphapose_halpe26.json"), "--out", str(out)]  # fmt: skip
    assert main(args) == 2  # nothing kept is an error, and nothing is written
    captured = capsys.readouterr()
    # the fixture's one detection (frame 193) is not where 0_54_239b stands
    assert "1 removed: no pose in the box" in captured.out
    assert "= 0 kept" in captured.out
    assert "skcross data jaad: error: no pose is left after the filters" in captured.err
    assert not out.exists()
    (tmp_path / "op").mkdir()  # not the folder --out is in: that is refused first
    bad = ["data", "jaad", "--root", str(tmp_path), "--openpose", str(tmp_path / "op"),
           "--out", str(out)]  # fmt: skip
    assert main(bad) == 2
    assert str(tmp_path / "annotations") in capsys.readouterr().err
