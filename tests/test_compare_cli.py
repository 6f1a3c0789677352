"""``skcross compare``: the main job on a pose CSV, its outputs and its errors."""

import pandas as pd
import pytest

from skcross.cli import main

from helpers import heavy_modules_after, write_poses_csv

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def poses_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "poses.csv"
    return write_poses_csv(path, n_pedestrians=15, poses_per_pedestrian=6)


def test_quick_run_on_a_csv_prints_tables_and_writes_results(poses_csv, tmp_path, capsys):
    out = tmp_path / "results"
    code = main(["compare", "--data", str(poses_csv), "--quick", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    for model in ("mlp", "robust", "svm", "logreg"):
        assert f"Table I - {model} (out-of-fold predictions over 3 folds)" in captured.out
        assert f"Robustness - {model}: accuracy by missing stable keypoints" in captured.out
        assert (out / f"robustness_{model}.png").read_bytes()[:8] == PNG_MAGIC
        robustness = pd.read_csv(out / f"robustness_{model}.csv")
        assert robustness.query("breakdown == 'n_missing'")["n"].sum() == 90
        assert (out / f"confusion_{model}.png").read_bytes()[:8] == PNG_MAGIC
        table = pd.read_csv(out / f"per_class_{model}.csv")
        assert table["Class"].tolist() == ["C", "NC", "LONG", "ALL"]
        assert table["Total"].tolist() == [30, 30, 30, 90]
    assert "Paired differences (model - mlp)" in captured.out
    assert "fold 3/3" in captured.err  # the progress lines
    scores = pd.read_csv(out / "scores.csv")
    assert set(scores["model"]) == {"mlp", "robust", "svm", "logreg"}
    assert scores["fold"].nunique() == 3
    assert (out / "fold_scores_accuracy.png").read_bytes()[:8] == PNG_MAGIC
    best = pd.read_csv(out / "best_params.csv")
    assert best.query("model == 'svm'")["params"].eq("{'svm__C': 10.0}").all()
    summary = pd.read_csv(out / "summary.csv", index_col="model")
    assert summary.loc["logreg", "accuracy_mean"] == pytest.approx(
        scores.query("model == 'logreg' and metric == 'accuracy'")["value"].mean()
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["--models", "mlp,forest"], "Unknown model 'forest'; known models are"),
        (["--models", "logreg", "--folds", "20"], "20 folds need at least 20 pedestrians"),
        (["--models", "logreg", "--label-column", "state"], "no label column 'state'"),
    ],
)
def test_bad_input_exits_2_with_the_reason(poses_csv, capsys, args, message):
    assert main(["compare", "--data", str(poses_csv), *args]) == 2
    assert message in capsys.readouterr().err


def test_a_csv_without_a_stable_keypoint_says_which_columns(poses_csv, tmp_path, capsys):
    path = tmp_path / "no_knee.csv"
    pd.read_csv(poses_csv).drop(columns="r_knee_x").to_csv(path, index=False)
    assert main(["compare", "--data", str(path), "--layout", "coco17"]) == 2
    assert "lacks the coco17 keypoint columns ['r_knee_x']" in capsys.readouterr().err


def test_openpose_needs_jaad(tmp_path, capsys):
    assert main(["compare", "--openpose", str(tmp_path)]) == 2
    assert "--openpose needs --jaad" in capsys.readouterr().err


def test_a_csv_without_pedestrians_warns_that_folds_are_not_grouped(poses_csv, tmp_path, capsys):
    path = tmp_path / "no_groups.csv"
    pd.read_csv(poses_csv).drop(columns="ped_id").to_csv(path, index=False)
    assert main(["compare", "--data", str(path), "--models", "logreg", "--quick"]) == 0
    assert "no pedestrian column 'ped_id'" in capsys.readouterr().err


def test_a_named_pedestrian_column_that_is_not_there_is_an_error(poses_csv, capsys):
    # the default (ped_id) only warns when absent; a column the user names is a typo
    code = main(["compare", "--data", str(poses_csv), "--group-column", "nope", "--quick"])
    assert code == 2
    err = capsys.readouterr().err
    assert "no column 'nope' (--group-column)" in err and "ped_id" in err


def test_a_pose_without_neck_is_named_by_its_table_row(poses_csv, tmp_path, capsys):
    path = tmp_path / "no_neck.csv"
    frame = pd.read_csv(poses_csv)
    frame.loc[7, ["neck_x", "neck_y"]] = float("nan")
    frame.to_csv(path, index=False)
    args = ["compare", "--data", str(path), "--models", "logreg", "--unusable", "refuse"]
    assert main(args) == 2
    assert "1 pose(s) cannot be normalized" in (err := capsys.readouterr().err)
    assert "at row(s) 7. Rows count from 0, header excluded" in err
    assert "--unusable drop" in err


@pytest.mark.parametrize("command", ["compare", "train"])
def test_unusable_drop_drops_the_unusable_poses_and_says_so(poses_csv, tmp_path, capsys, command):
    path = tmp_path / "no_neck.csv"
    frame = pd.read_csv(poses_csv)
    frame.loc[[3, 7], ["neck_x", "neck_y"]] = float("nan")
    frame.to_csv(path, index=False)
    model = "--models" if command == "compare" else "--model"
    args = [command, "--data", str(path), model, "logreg"]  # --unusable drop: the default
    out = tmp_path / "out"
    extra = ["--quick"] if command == "compare" else []
    assert main([*args, *extra, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "2 pose(s) cannot be normalized -- 2 without a centre" in err
    assert f"at row(s) 3, 7. Dropped them: {len(frame) - 2} poses left" in err


def test_unusable_drop_refuses_a_table_with_no_usable_pose(poses_csv, tmp_path, capsys):
    path = tmp_path / "no_necks.csv"
    frame = pd.read_csv(poses_csv)
    frame[["neck_x", "neck_y"]] = float("nan")
    frame.to_csv(path, index=False)
    args = ["compare", "--data", str(path), "--models", "logreg", "--unusable", "drop"]
    assert main(args) == 2
    assert "No usable pose is left; nothing to compare." in capsys.readouterr().err


@pytest.mark.parametrize("command", ["compare", "train", "tte"])
def test_help_imports_no_torch(command):
    # --help should answer at once: the builders import the MLP (torch) only to build one
    code = (
        "from skcross.cli import main\n"
        f"try:\n    main([{command!r}, '--help'])\n"
        "except SystemExit:\n    pass"
    )
    assert heavy_modules_after(code) == "[]"


@pytest.mark.parametrize("names, compared", [("paper,svm", ["mlp", "svm"]), ("mlp", ["mlp"])])
def test_models_take_train_s_names_too(poses_csv, monkeypatch, capsys, names, compared):
    # "paper" is skcross train's name of "mlp": one table of names for both commands
    import skcross.cli._compare as compare_cli

    seen = []

    def compare_models(models, *args, **kwargs):
        seen.append(models)
        raise ValueError("stop here")

    monkeypatch.setattr(compare_cli, "compare_models", compare_models)
    assert main(["compare", "--data", str(poses_csv), "--models", names, "--quick"]) == 2
    assert "stop here" in capsys.readouterr().err
    assert seen == [compared]


def test_models_help_lists_the_aliases(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    assert "alias 'paper' of 'mlp'" in " ".join(capsys.readouterr().out.split())


def test_fewer_than_2_labels_are_refused_naming_the_classes_found(poses_csv, capsys):
    argv = ["compare", "--data", str(poses_csv), "--labels", "C", "--models", "logreg"]
    assert main([*argv, "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("skcross compare: error: --labels C: a classifier needs at least 2")
    assert "(the --data column 'label' holds C: " in err


def test_the_synthetic_data_loses_its_unusable_poses_as_a_table_does(capsys):
    # one rule for every source: --quick's realistic poses include some with
    # fewer than 4 stable keypoints, dropped and counted like a table's
    assert main(["compare", "--quick", "--models", "logreg", "--folds", "2"]) == 0
    err = capsys.readouterr().err
    line = next(text for text in err.splitlines() if "cannot be normalized" in text)
    dropped = int(line.split(": ")[2].split(" pose(s)")[0])
    assert dropped > 0
    assert f"Dropped them: {6000 - dropped} poses left" in line
    assert f"estimator='mixed'), {6000 - dropped} poses; 2 outer folds" in err
