"""The command line fails early, in one line, and writes one complete run (issue 12)."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from skcross._io import MANIFEST, read_table
from skcross.cli._main import build_parser, main

from helpers import jaad_box, write_jaad, write_poses_csv


@pytest.fixture(scope="module")
def poses_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "poses.csv"
    return write_poses_csv(path, n_pedestrians=9, poses_per_pedestrian=4)


def _fail(*args, **kwargs):
    raise AssertionError("this work should not have started")


def _error_line(capsys, command):
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith(f"skcross {command}: error: "), err
    assert not any("Traceback" in line for line in err)
    return err[-1]


# -- 10, 11: argument types; usage errors are one line, exit 2 ------------------------------


@pytest.mark.parametrize(
    "args, command, message",
    [
        (["compare", "--folds", "0"], "compare", "argument --folds: must be at least 2; got 0"),
        (["compare", "--n-jobs", "0"], "compare", "argument --n-jobs: must be a positive"),
        (["compare", "--seed", "-1"], "compare", "argument --seed: must be at least 0"),
        (["compare", "--nope"], "compare", "unrecognized arguments: --nope"),
        (["tte", "--n-pedestrians", "0"], "tte", "argument --n-pedestrians: must be at least 1"),
        (["tte", "--threads", "x"], "tte", "argument --threads: expected an integer; got 'x'"),
        (["tte", "--fps", "nan"], "tte", "argument --fps: must be a finite number"),
        (["tte", "--transition", "-1"], "tte", "argument --transition: must be at least 0"),
        (["data", "synth", "--out", "x.csv", "--n", "0"], "data synth", "argument --n: must be"),
        (["data", "synth", "--out", "x.csv", "--sequences", "-3"], "data synth", "--sequences"),
        (["data", "jaad", "--root", "r", "--openpose", "o", "--out", "x.csv",
          "--min-mean-confidence", "2"], "data jaad", "must be between 0 and 1; got 2"),
        (["data"], "data", "the following arguments are required: SOURCE"),
    ],
)  # fmt: skip
def test_usage_errors_are_one_line_and_exit_2(capsys, args, command, message):
    with pytest.raises(SystemExit) as info:
        main(args)
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"skcross {command}: error: "), err
    assert message in err[0]


def test_a_bad_argument_in_a_subprocess_is_one_line_without_traceback(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "skcross", "tte", "--out", str(tmp_path / "o"), "--model",
         str(tmp_path / "missing.joblib")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"skcross tte: error: --model file not found: {tmp_path / 'missing.joblib'}"
    ]


# -- 9: every argument and output path is checked before any work ---------------------------


def test_compare_checks_out_before_reading_or_training(poses_csv, tmp_path, monkeypatch, capsys):
    import skcross.cli._compare as compare_cli
    import skcross.cli._pose_data as pose_data_cli

    monkeypatch.setattr(compare_cli, "compare_models", _fail)
    monkeypatch.setattr(pose_data_cli, "read_table", _fail)
    a_file = tmp_path / "file.txt"
    a_file.write_text("mine")
    assert main(["compare", "--data", str(poses_csv), "--out", str(a_file)]) == 2
    assert f"output folder {a_file} is a file" in _error_line(capsys, "compare")
    assert main(["compare", "--data", str(poses_csv), "--out", str(tmp_path)]) == 2
    line = _error_line(capsys, "compare")
    assert "holds files no skcross run wrote (file.txt)" in line
    assert main(["compare", "--data", str(poses_csv), "--models", "mlp,forest"]) == 2
    assert "Unknown model 'forest'" in _error_line(capsys, "compare")


def test_tte_checks_save_model_and_out_before_training(tmp_path, monkeypatch, capsys):
    import skcross.cli._tte as tte_cli

    monkeypatch.setattr(tte_cli, "_model", _fail)
    monkeypatch.setattr(tte_cli, "_sequences", _fail)
    out = tmp_path / "out"
    assert main(["tte", "--out", str(out), "--save-model", str(tmp_path)]) == 2
    assert f"--save-model file {tmp_path} is a folder" in _error_line(capsys, "tte")
    assert main(["tte", "--out", str(out), "--save-model", str(out / "m.skcross")]) == 2
    assert "is inside --out" in _error_line(capsys, "tte")
    (tmp_path / "mine.txt").write_text("x")
    assert main(["tte", "--out", str(tmp_path)]) == 2
    assert "holds files no skcross run wrote" in _error_line(capsys, "tte")
    assert not out.exists()


def test_tte_checks_transition_before_training(tmp_path, monkeypatch, capsys):
    import skcross.cli._tte as tte_cli

    monkeypatch.setattr(tte_cli, "_model", _fail)
    out = tmp_path / "out"
    code = main(["tte", "--n-pedestrians", "5", "--transition", "999", "--out", str(out)])
    assert code == 2
    line = _error_line(capsys, "tte")
    assert "--transition 999: the sequences have 5 transitions (rows 0 to 4" in line
    assert not out.exists()


# -- 12: a synthetic table that cannot fit in memory is refused up front --------------------


def test_data_synth_refuses_a_size_that_cannot_fit(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    assert main(["data", "synth", "--out", str(out), "--n", "10000000000000"]) == 2
    line = _error_line(capsys, "data synth")
    assert "--n 10000000000000 would need about 50.0 PB of memory" in line
    assert not out.exists()


def test_tte_refuses_a_size_that_cannot_fit(tmp_path, capsys):
    out = tmp_path / "tte"
    assert main(["tte", "--out", str(out), "--n-pedestrians", "10000000000000"]) == 2
    line = _error_line(capsys, "tte")
    assert "--n-pedestrians 10000000000000 would need about" in line
    assert "of memory" in line and not out.exists()


# -- 13: --labels, --jaad with --layout and --mapping, help texts ---------------------------


def test_compare_labels_option(poses_csv, tmp_path, capsys):
    frame = pd.read_csv(poses_csv)
    two = tmp_path / "two_classes.csv"
    frame[frame["label"] != "LONG"].to_csv(two, index=False)
    assert main(["compare", "--data", str(two), "--models", "logreg", "--quick"]) == 2
    assert "pass --labels with the classes you have" in _error_line(capsys, "compare")
    args = ["--models", "svm", "--quick", "--folds", "2"]  # one-point grid: no inner search
    assert main(["compare", "--data", str(two), "--labels", "C,NC", *args]) == 0
    assert "Table I - svm" in capsys.readouterr().out
    ints = tmp_path / "int_labels.csv"
    frame.assign(label=frame["label"].map({"C": 0, "NC": 1, "LONG": 2})).to_csv(ints, index=False)
    assert main(["compare", "--data", str(ints), "--labels", "0,1,2", *args]) == 0
    assert main(["compare", "--data", str(ints), "--labels", "C,NC,LONG", *args]) == 2
    assert "must too" in _error_line(capsys, "compare")


def test_compare_jaad_passes_layout_and_mapping(tmp_path, monkeypatch, capsys):
    import skcross.datasets

    seen = {}

    def fake_load_jaad(root, poses, **kwargs):
        seen.update(kwargs)
        table = pd.DataFrame(columns=["video", "ped_id", "frame", "label"])
        from skcross.datasets import FilterReport

        return table, FilterReport("annotated pedestrian boxes", 0)

    monkeypatch.setattr(skcross.datasets, "load_jaad", fake_load_jaad)
    monkeypatch.setattr(skcross.datasets, "read_openpose", lambda path: pd.DataFrame())
    code = main(["compare", "--jaad", str(tmp_path), "--openpose", str(tmp_path), "--layout",
                 "coco17", "--mapping", "cross"])  # fmt: skip
    assert code == 2
    assert seen["layout"] == "coco17" and seen["mapping"] == "cross"
    assert "no JAAD pose is left after the filters" in _error_line(capsys, "compare")


def _subparser(name, *more):
    parser = build_parser(name)
    for part in (name, *more):
        action = next(a for a in parser._subparsers._group_actions)
        parser = action.choices[part]
    return parser


def test_every_data_jaad_option_is_explained():
    parser = _subparser("data", "jaad")
    for action in parser._actions:
        assert action.help and len(action.help) > 10, action.option_strings


def test_tte_help_prints_each_default_once():
    parser = _subparser("tte")
    text = " ".join(parser.format_help().split())
    assert "(default: 5)" in text and "(default: tte- results)" in text
    for action in parser._actions:
        if action.help:
            helped = parser._get_formatter()._expand_help(action)
            assert helped.count("default") <= 1, helped


# -- 8: atomic outputs, one run per folder, truncated input refused -------------------------


def test_a_rerun_into_the_same_out_leaves_no_stale_file(poses_csv, tmp_path, capsys):
    out = tmp_path / "results"
    args = ["compare", "--data", str(poses_csv), "--quick", "--folds", "2", "--out", str(out)]
    assert main([*args, "--models", "logreg,svm"]) == 0
    assert (out / "per_class_svm.csv").is_file()
    assert main([*args, "--models", "logreg"]) == 0
    files = sorted(p.name for p in out.iterdir())
    assert "per_class_svm.csv" not in files and "confusion_svm.png" not in files
    manifest = json.loads((out / MANIFEST).read_text())
    assert sorted(entry["name"] for entry in manifest["files"]) == sorted(
        name for name in files if name != MANIFEST
    )
    assert "--models logreg" in manifest["command"]
    # nothing else is left beside the folder (no staging or old copies)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
    # a file the run did not write is never deleted: the run is refused
    (out / "notes.txt").write_text("mine")
    assert main([*args, "--models", "logreg"]) == 2
    assert "does not list (notes.txt)" in _error_line(capsys, "compare")
    assert (out / "notes.txt").read_text() == "mine"


def test_a_synth_table_cut_at_a_row_boundary_is_refused(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    assert main(["data", "synth", "--out", str(out), "--n", "120"]) == 0
    assert len(read_table(out)) == 120
    lines = out.read_bytes().splitlines(keepends=True)
    out.write_bytes(b"".join(lines[:60]))  # a clean cut between rows: still parses
    assert main(["compare", "--data", str(out), "--models", "logreg", "--quick"]) == 2
    line = _error_line(capsys, "compare")
    assert f"{out} does not match {out}.manifest.json" in line and "cut short" in line
    assert main(["tte", "--data", str(out), "--predictions", "label", "--out",
                 str(tmp_path / "t")]) == 2  # fmt: skip
    assert "cut short" in _error_line(capsys, "tte")


def test_a_users_csv_cut_mid_row_is_refused(poses_csv, tmp_path, capsys):
    cut = tmp_path / "cut.csv"
    data = poses_csv.read_bytes()
    cut.write_bytes(data[: len(data) - 40])
    assert main(["compare", "--data", str(cut), "--models", "logreg", "--quick"]) == 2
    assert "ends in the middle of a row" in _error_line(capsys, "compare")


def test_data_jaad_with_no_kept_pose_is_an_error_and_writes_nothing(tmp_path, capsys):
    root = write_jaad(tmp_path / "jaad", {"video_0001": [("ped", [jaad_box(5, "ped1")])]})
    (tmp_path / "op").mkdir()
    (tmp_path / "op" / "video_0001_000000000005_keypoints.json").write_text('{"people": []}')
    out = tmp_path / "poses.csv"
    args = ["data", "jaad", "--root", str(root), "--openpose", str(tmp_path / "op")]
    assert main([*args, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert "0 annotated pedestrian boxes" in captured.out and "= 0 kept" in captured.out
    assert "skcross data jaad: error: no pose is left after the filters" in captured.err
    assert not out.exists()


@pytest.mark.parametrize("command", ["train", "compare"])
def test_a_non_number_among_keypoints_names_file_column_and_rows(
    poses_csv, tmp_path, monkeypatch, capsys, command
):
    import skcross.cli._compare as compare_cli

    monkeypatch.setattr(compare_cli, "compare_models", _fail)
    table = pd.read_csv(poses_csv)
    table["neck_x"] = table["neck_x"].astype(object)
    table.loc[[3, 5], "neck_x"] = ["abc", "?"]
    bad = tmp_path / "bad.csv"
    table.to_csv(bad, index=False)
    out = tmp_path / ("m.skops" if command == "train" else "out")
    assert main([command, "--data", str(bad), "--out", str(out)]) == 2
    line = _error_line(capsys, command)
    assert str(bad) in line and "'neck_x'" in line and "row(s) 3, 5 " in line, line
    assert "could not convert" not in line
    assert not out.exists()


def test_tte_data_without_the_needed_columns_names_the_file(poses_csv, tmp_path, monkeypatch,
                                                            capsys):  # fmt: skip
    import skcross.cli._tte as tte_cli

    monkeypatch.setattr(tte_cli, "_model", _fail)  # checked before any training
    header = tmp_path / "h1.csv"
    pd.read_csv(poses_csv).head(0).to_csv(header, index=False)
    out = tmp_path / "out"
    assert main(["tte", "--data", str(header), "--out", str(out)]) == 2
    line = _error_line(capsys, "tte")
    assert str(header) in line and "'frame'" in line, line
    with_frame = tmp_path / "h2.csv"
    pd.read_csv(poses_csv).head(0).assign(frame=[]).to_csv(with_frame, index=False)
    assert main(["tte", "--data", str(with_frame), "--out", str(out)]) == 2
    assert f"{with_frame} holds no frames (only a header)" in _error_line(capsys, "tte")
    assert not out.exists()
