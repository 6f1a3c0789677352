"""``skcross train``: arguments checked before any work, a held-out score, a model file."""

import json

import numpy as np
import pandas as pd
import pytest

import skcross.datasets
from skcross import load_model, read_model_metadata
from skcross.cli import main
from skcross.datasets import make_crossing_poses

TINY = ["--param", "hidden_layer_sizes=[16]", "--param", "max_epochs=2"]


@pytest.fixture(scope="module")
def poses_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "poses.csv"
    make_crossing_poses(240, random_state=0, as_frame=True).frame.to_csv(path, index=False)
    return path


def _fails(argv, capsys, message):
    """The command exits 2 with one error line containing ``message`` and trains nothing."""
    code = main(["train", *argv])
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert lines[-1].startswith("skcross train: error: ") and message in lines[-1], captured.err
    assert "held-out" not in captured.out
    return lines[-1]


def test_trains_on_a_csv_prints_the_held_out_score_and_writes_the_model(
    poses_csv, tmp_path, capsys
):
    out = tmp_path / "models" / "paper.skcross"  # missing folders are created
    code = main(["train", "--data", str(poses_csv), "--out", str(out), *TINY])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "held-out score" in captured.out and "by pedestrian" in captured.out
    assert "balanced accuracy" in captured.out
    model, meta = load_model(out, return_metadata=True)
    assert meta["data"]["n_poses"] == 240 and str(poses_csv) in meta["data"]["description"]
    assert meta["recipe"]["model"] == "mlp"  # the default; "paper" is its alias
    assert meta["recipe"]["params"] == {"hidden_layer_sizes": [16], "max_epochs": 2}
    assert f"accuracy {meta['scores']['accuracy']:.3f}" in captured.out
    assert meta["layout"] == "coco18" and meta["classes"] == ["C", "LONG", "NC"]
    table = pd.read_csv(poses_csv)
    assert model.predict(table[meta["feature_names_in"]]).shape == (240,)
    # the held-out scores beside the model, as the model file records them
    assert sorted(p.name for p in out.parent.iterdir()) == ["paper.metrics.json", "paper.skcross"]
    metrics = json.loads((out.parent / "paper.metrics.json").read_text())
    assert metrics["scores"] == meta["scores"] and metrics["model_file"] == "paper.skcross"


@pytest.mark.parametrize("name, step", [("svm", "svm"), ("logreg", "logreg")])
def test_trains_the_baselines_with_probabilities(poses_csv, tmp_path, capsys, name, step):
    out = tmp_path / f"{name}.skcross"
    assert main(["train", "--data", str(poses_csv), "--model", name, "--out", str(out)]) == 0
    model = load_model(out)
    assert step in model.named_steps
    X = pd.read_csv(poses_csv)[read_model_metadata(out)["feature_names_in"]]
    np.testing.assert_allclose(model.predict_proba(X).sum(axis=1), 1.0)


def test_imbalanced_classes_get_a_note_unless_the_model_weighs_them(poses_csv, tmp_path, capsys):
    table = pd.read_csv(poses_csv)
    keep = table["label"].eq("C") | (table.groupby("label").cumcount() < 30)
    data = tmp_path / "skewed.csv"
    table[keep].to_csv(data, index=False)
    argv = ["train", "--data", str(data), "--model", "logreg"]
    assert main([*argv, "--out", str(tmp_path / "a.skcross")]) == 0
    err = capsys.readouterr().err
    assert "note: the classes are imbalanced (C " in err
    assert "--param class_weight=balanced" in err
    weighed = [*argv, "--param", "class_weight=balanced", "--out", str(tmp_path / "b.skcross")]
    assert main(weighed) == 0
    assert "are imbalanced" not in capsys.readouterr().err
    assert main(["train", "--data", str(poses_csv), "--model", "logreg",
                 "--out", str(tmp_path / "c.skcross")]) == 0  # fmt: skip
    assert "are imbalanced" not in capsys.readouterr().err  # the synthetic classes are even


def test_a_data_file_that_is_not_parquet_is_named(tmp_path, capsys):
    bad = tmp_path / "poses.parquet"
    bad.write_bytes(b"not parquet")
    _fails(["--data", str(bad), "--out", str(tmp_path / "m.skcross")], capsys,
           f"{bad}: not a readable --data file (")  # fmt: skip


def test_synthetic_default_is_the_embedded_set(monkeypatch, tmp_path, capsys):
    small = make_crossing_poses(300, random_state=2)
    monkeypatch.setattr(skcross.datasets, "load_synthetic", lambda: small)
    out = tmp_path / "m.skcross"
    assert main(["train", "--model", "logreg", "--out", str(out), "--seed", "3"]) == 0
    meta = read_model_metadata(out)
    assert meta["data"]["description"].startswith("synthetic default data set")
    assert meta["data"]["n_poses"] == 300
    assert "random_state=3" in meta["scores"]["split"]
    assert meta["recipe"]["random_state"] == 3


@pytest.mark.parametrize("name", ["mlp", "paper"])
def test_the_paper_mlp_takes_both_its_names(poses_csv, tmp_path, capsys, name):
    # compare calls it "mlp", train called it "paper": both names work in both
    out = tmp_path / "m.skcross"
    assert main(["train", "--data", str(poses_csv), "--model", name, "--out", str(out), *TINY]) == 0
    model, meta = load_model(out, kind="pipeline", return_metadata=True)
    assert meta["recipe"]["model"] == "mlp"
    assert list(model.named_steps) == list(skcross.make_model("mlp").named_steps)


def test_help_lists_every_model_name_plainly(capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "where this skcross has it" not in text
    for name in [*skcross.available_models(), "paper"]:
        assert f"{name} (" in text or f"called {name}" in text, name


@pytest.mark.parametrize(
    "relabel, labels, message",
    [
        (
            lambda label: label.mask(label.index % 7 == 0, "WALK"),
            [],
            "the --data column 'label' holds labels ['WALK'] outside --labels C,NC,LONG",
        ),
        (
            lambda label: label.str.lower(),
            [],
            "the --data column 'label' holds labels ['c', 'long', 'nc'] outside --labels",
        ),
        (
            lambda label: label,
            ["--labels", "C,NC"],
            "holds labels ['LONG'] outside --labels C,NC; map them",
        ),
        (lambda label: label, ["--labels", "C"], "--labels C: a classifier needs at least 2"),
        (lambda label: label, ["--labels", "C,NC,C"], "--labels C,NC,C names ['C'] twice"),
    ],
)
def test_labels_other_than_the_classes_are_refused_as_compare_refuses_them(
    poses_csv, tmp_path, capsys, relabel, labels, message
):
    data = tmp_path / "relabelled.csv"
    table = pd.read_csv(poses_csv)
    table.assign(label=relabel(table["label"])).to_csv(data, index=False)
    argv = ["--data", str(data), *labels]
    out = tmp_path / "m.skcross"
    line = _fails([*argv, "--model", "logreg", "--out", str(out)], capsys, message)
    assert not out.exists()
    # one rule for both commands: compare refuses the same data with the same words
    assert main(["compare", *argv, "--models", "logreg", "--quick"]) == 2
    assert line.partition("error: ")[2] in capsys.readouterr().err


def test_the_classes_of_labels_are_the_model_classes(poses_csv, tmp_path, capsys):
    data = tmp_path / "lower.csv"
    table = pd.read_csv(poses_csv)
    table.assign(label=table["label"].str.lower()).to_csv(data, index=False)
    out = tmp_path / "m.skcross"
    argv = ["--data", str(data), "--labels", "c,nc,long", "--model", "logreg", "--out", str(out)]
    assert main(["train", *argv]) == 0
    assert read_model_metadata(out)["classes"] == ["c", "long", "nc"]


def test_one_class_jaad_is_refused_naming_the_class_found(jaad_sample_dir, tmp_path, capsys):
    out = tmp_path / "jt.skcross"
    jaad = ["--jaad", str(jaad_sample_dir), "--openpose", str(jaad_sample_dir / "openpose")]
    line = _fails([*jaad, "--model", "logreg", "--out", str(out)], capsys, "found C: ")
    assert "no poses of class ['NC', 'LONG']" in line
    line = _fails([*jaad, "--labels", "C", "--model", "logreg", "--out", str(out)], capsys, "")
    assert "at least 2 distinct classes (the JAAD label column (--mapping paper) holds C: " in line
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["--model", "forest"],
            "--model: Unknown model 'forest'; known models are 'mlp', 'robust', 'svm', "
            "'logreg' (alias 'paper' of 'mlp')",
        ),
        (["--test-size", "0"], "--test-size must be in (0, 0.5]; got 0"),
        (["--test-size", "0.8"], "--test-size must be in (0, 0.5]; got 0.8"),
        (["--data", "missing.csv"], "--data missing.csv: no such file"),
        (["--jaad", "."], "--jaad needs --openpose DIR"),
        (["--openpose", "."], "--openpose needs --jaad ROOT"),
        (["--jaad", "no-such", "--openpose", "."], "--jaad no-such: no such folder"),
        (["--jaad", ".", "--openpose", "no-such"], "--openpose no-such: no such folder"),
        (["--jaad", ".", "--openpose", ".", "--layout", "body25"], "--layout is for --data"),
        (["--param", "max_epochs"], "--param 'max_epochs': expected NAME=VALUE"),
        (["--param", "depth=3"], "unexpected keyword argument 'depth'"),
    ],
)
def test_bad_arguments_are_one_line_errors_before_any_work(
    argv, message, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    _fails([*argv, "--out", "m.skcross"], capsys, message)
    assert not (tmp_path / "m.skcross").exists()


def test_bad_output_paths_are_refused_before_any_work(tmp_path, capsys):
    _fails(["--out", str(tmp_path)], capsys, "is a folder; give a file name")
    blocker = tmp_path / "file"
    blocker.write_text("")
    _fails(["--out", str(blocker / "m.skcross")], capsys, f"{blocker} is not a folder")


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t: t.drop(columns="label"), "has no label column 'label'"),
        (lambda t: t.drop(columns=["r_knee_x", "r_knee_y"]), "lacks the coco18 keypoint columns"),
        (lambda t: t.assign(ped_id=t.ped_id % 2), "needs at least 5 pedestrians; the data has 2"),
    ],
)
def test_bad_data_is_a_one_line_error_and_writes_nothing(
    poses_csv, tmp_path, capsys, change, message
):
    data = tmp_path / "bad.csv"
    change(pd.read_csv(poses_csv)).to_csv(data, index=False)
    out = tmp_path / "m.skcross"
    _fails(["--data", str(data), "--model", "logreg", "--out", str(out)], capsys, message)
    assert not out.exists()


def test_too_few_poses_per_class_for_the_split_is_one_line_saying_what_to_do(
    poses_csv, tmp_path, capsys
):
    table = pd.read_csv(poses_csv)
    # 6 pedestrians, one pose each, 2 per class
    six = pd.concat([t.drop_duplicates("ped_id").head(2) for _, t in table.groupby("label")])
    data = tmp_path / "six.csv"
    six.reset_index(drop=True).to_csv(data, index=False)
    out = tmp_path / "m.skcross"
    argv = ["--data", str(data), "--model", "logreg", "--out", str(out)]
    line = _fails(argv, capsys, "too little data for the held-out split")
    assert "5 folds, which needs at least 5 poses in some class" in line
    assert "C 2 (2 pedestrians)" in line and "raise test_size (0.5 makes 2 folds)" in line
    assert "n_splits" not in line and not out.exists()
    assert main(["train", *argv, "--test-size", "0.5"]) == 0 and out.exists()


def test_train_takes_the_pose_data_arguments_of_compare(tmp_path, capsys):
    # one function adds them to both commands: train takes --mapping too
    out = tmp_path / "m.skcross"
    argv = ["--openpose", str(tmp_path), "--mapping", "cross", "--out", str(out)]
    _fails(argv, capsys, "--openpose needs --jaad ROOT")


@pytest.mark.parametrize("command", ["train", "compare"])
def test_the_layout_of_a_table_is_read_from_its_columns(poses_csv, tmp_path, capsys, command):
    from skcross import convert_layout

    frame = pd.read_csv(poses_csv)
    poses = convert_layout(frame.drop(columns=["label", "ped_id"]), "coco18", "coco17")
    path = tmp_path / "coco17.csv"
    poses.assign(label=frame["label"], ped_id=frame["ped_id"]).to_csv(path, index=False)
    out = tmp_path / ("model.skcross" if command == "train" else "results")
    args = ["--model", "logreg"] if command == "train" else ["--models", "logreg", "--quick"]
    assert main([command, "--data", str(path), *args, "--out", str(out)]) == 0
    assert f"{path}: layout coco17 (from its columns; --layout sets it)" in capsys.readouterr().err
    if command == "train":
        assert read_model_metadata(out)["layout"] == "coco17"
        assert load_model(out).predict(poses.iloc[:3]).shape == (3,)


def test_each_model_drops_the_poses_its_own_rule_cannot_use(poses_csv, tmp_path, capsys):
    frame = pd.read_csv(poses_csv)
    no_neck = ["neck_x", "neck_y"]  # the robust pipeline centres it at its hips
    frame.loc[4, no_neck] = np.nan
    keep = {"neck", "r_shoulder", "l_shoulder", "l_knee"}  # 4 keypoints, no body segment
    for name in ("nose", "r_elbow", "r_wrist", "l_elbow", "l_wrist", "r_hip", "r_knee",
                 "r_ankle", "l_hip", "l_ankle", "r_eye", "l_eye", "r_ear", "l_ear"):  # fmt: skip
        if name not in keep:
            frame.loc[9, [f"{name}_x", f"{name}_y"]] = np.nan
    path = tmp_path / "poses.csv"
    frame.to_csv(path, index=False)
    for model, dropped in (("logreg", "at row(s) 4."), ("robust", "at row(s) 9.")):
        out = tmp_path / f"{model}.skcross"
        argv = ["train", "--data", str(path), "--model", model, "--out", str(out)]
        assert main([*argv, *(TINY if model == "robust" else [])]) == 0
        err = capsys.readouterr().err
        assert "1 pose(s) cannot be normalized" in err and dropped in err, (model, err)
        assert read_model_metadata(out)["data"]["n_poses"] == len(frame) - 1
