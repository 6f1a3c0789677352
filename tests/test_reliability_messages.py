"""Bad input gets one clear error, and nothing is accepted that should not be (issue 22)."""

import json

import numpy as np
import pandas as pd
import pytest

from skcross import (
    PoseMLPClassifier,
    compile_pipeline,
    make_logreg_baseline,
    make_paper_pipeline,
    make_svm_baseline,
)
from skcross._parallel import capped_n_jobs
from skcross.cli import main
from skcross.datasets import make_crossing_poses, make_crossing_sequences, read_ultralytics
from skcross.metrics import tte_report

from helpers import tte_frames, write_poses_csv


@pytest.fixture(scope="module")
def poses():
    return make_crossing_poses(60, random_state=0, as_frame=True)


# -- labels a classifier cannot sort ---------------------------------------------------------


def _models():
    return [
        PoseMLPClassifier(hidden_layer_sizes=(4,), max_epochs=1),
        make_paper_pipeline(hidden_layer_sizes=(4,), max_epochs=1),
        make_logreg_baseline(),
        make_svm_baseline(),
    ]


@pytest.mark.parametrize(
    "bad, message",
    [(1, r"y mixes text and other labels \(.* at row 5, 1 at row 0\)"),
     (None, r"y has 5 missing value\(s\) \(NaN/None\) at row\(s\) 0, 1, 2, 3, 4;"),
     (pd.NA, r"y has 5 missing value\(s\)")],
)  # fmt: skip
def test_labels_that_cannot_be_sorted_are_one_clear_error(poses, bad, message):
    X = poses.data.to_numpy()
    y = np.array(poses.target, dtype=object)
    y[:5] = bad
    for model in _models():
        with pytest.raises(ValueError, match=message):
            model.fit(X[:, :36] if isinstance(model, PoseMLPClassifier) else X, y)


# -- object DataFrames holding pd.NA ----------------------------------------------------------


def test_object_frames_with_pd_na_read_as_missing(poses):
    pipe = make_paper_pipeline(hidden_layer_sizes=(4,), max_epochs=1, random_state=0)
    pipe.fit(poses.data, poses.target)
    fast = compile_pipeline(pipe)
    floats = poses.data.iloc[:6].copy()
    floats.iloc[2, 3] = np.nan
    floats.iloc[4, 0] = np.nan
    objects = floats.astype(object)
    objects.iloc[2, 3] = pd.NA
    objects.iloc[4, 0] = None
    nullable = floats.astype("Float64")
    expected = pipe.predict_proba(floats)
    for X in (objects, nullable):
        np.testing.assert_allclose(pipe.predict_proba(X), expected)
        np.testing.assert_allclose(fast.predict_proba(X), expected)
        np.testing.assert_allclose(fast.predict_proba(X.iloc[2]), expected[2:3])
    objects.iloc[1, 5] = "abc"
    column = objects.columns[5]
    for predict in (pipe.predict_proba, fast.predict_proba):
        with pytest.raises(ValueError, match=rf"column '{column}' holds values that are not "
                           r"numbers at row\(s\) 1 "):  # fmt: skip
            predict(objects)


# -- TTE reports, synthetic parameters --------------------------------------------------------


def test_a_tte_report_names_the_transitions_it_has():
    report = tte_report(None, tte_frames([2, 4]), by=["video", "ped_id"], predictions="pred")
    for call in (lambda: report.window(5), lambda: report.plot_sequence(99)):
        with pytest.raises(ValueError, match=r"No transition \d+: the report has 2 transitions "
                           r"\(rows 0 to 1"):  # fmt: skip
            call()


@pytest.mark.parametrize(
    "weights, message",
    [({"still": -1, "pacing": 1}, "finite numbers of at least 0; got {'still': -1}"),
     ({"still": float("nan")}, "finite numbers"), ({"still": 0}, "every behaviour weight 0"),
     ({"walk": 1}, "unknown behaviours")],
)  # fmt: skip
def test_nc_behaviours_are_checked_for_poses_and_sequences(weights, message):
    for make in (make_crossing_poses, make_crossing_sequences):
        with pytest.raises(ValueError, match=message):
            make(10, nc_behaviours=weights, random_state=0)


# -- --n-jobs: capped at the work and the cores, never an overflow ----------------------------


def test_capped_n_jobs(monkeypatch, capsys):
    import joblib

    monkeypatch.setattr(joblib, "cpu_count", lambda: 2)
    assert capped_n_jobs(None, 10, command="x", tasks="videos") == 1
    assert capped_n_jobs(48, 3, command="predict", tasks="videos") == 2
    assert "skcross predict: --n-jobs 48: starting 2 worker(s) (3 videos, 2 cores)." in (
        capsys.readouterr().err
    )
    assert capped_n_jobs(10**20, 1, command="x", tasks="videos") == 1
    capsys.readouterr()
    assert capped_n_jobs(-1, 5, command="x", tasks="videos") == 2
    assert capsys.readouterr().err == ""  # -1 asks for every core: nothing to say
    assert capped_n_jobs(48, 3, command="x", tasks="videos", local=False) == 3
    assert capped_n_jobs(-1, 3, command="x", tasks="videos", local=False) == -1


def test_predict_with_a_huge_n_jobs_is_capped(tmp_path, capsys, monkeypatch):
    import joblib

    monkeypatch.setattr(joblib, "cpu_count", lambda: 1)
    folder = tmp_path / "openpose"
    folder.mkdir()
    pose = np.c_[np.arange(18.0), np.arange(18.0) * 5, np.full(18, 0.9)].ravel().tolist()
    for video in ("a", "b", "c"):
        (folder / f"{video}_000000000001_keypoints.json").write_text(
            json.dumps({"people": [{"pose_keypoints_2d": pose}]})
        )
    out = tmp_path / "s.csv"
    assert main(["predict", str(folder), "--out", str(out), "--n-jobs",
                 "99999999999999999999"]) == 0  # fmt: skip
    assert "--n-jobs 99999999999999999999: starting 1 worker(s) (2+ videos, 1 cores)" in (
        capsys.readouterr().err
    )
    assert pd.read_csv(out)["video"].nunique() == 3


# -- one rule for a blank pedestrian id --------------------------------------------------------


@pytest.mark.parametrize("command", ["train", "compare"])
@pytest.mark.parametrize("blank", ["", " "])
def test_a_blank_ped_id_is_refused_by_train_and_compare(tmp_path, capsys, command, blank):
    path = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=6, poses_per_pedestrian=3)
    table = pd.read_csv(path, dtype={"ped_id": str})
    table.loc[[2, 7], "ped_id"] = blank
    table.to_csv(path, index=False)
    out = tmp_path / ("m.skcross" if command == "train" else "out")
    assert main([command, "--data", str(path), "--models" if command == "compare" else "--model",
                 "logreg", "--out", str(out)]) == 2  # fmt: skip
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"{path} column 'ped_id'" in line and "row(s) 2, 7" in line, line
    assert not out.exists()


def test_train_model_and_compare_models_refuse_blank_groups(poses):
    from skcross.model_selection import compare_models
    from skcross.models import make_trainable_model, train_model

    groups = poses.groups.astype(str).to_numpy(dtype=object)
    groups[3] = ""
    with pytest.raises(ValueError, match=r"groups has 1 blank id\(s\) at row\(s\) 3;"):
        train_model(make_trainable_model("logreg"), poses.data, poses.target, groups)
    with pytest.raises(ValueError, match=r"groups has 1 blank id\(s\) at row\(s\) 3;"):
        compare_models(["logreg"], poses.data, poses.target, groups=groups, cv=2)


# -- readers name the row ----------------------------------------------------------------------


def test_ultralytics_csv_keypoints_that_are_not_numbers_name_the_row(tmp_path):
    box = {"x1": 1.0, "y1": 2.0, "x2": 30.0, "y2": 60.0}
    good = {"x": [5.0] * 17, "y": [6.0] * 17, "visible": [0.9] * 17}
    bad = {**good, "x": ["a"] * 17}
    rows = [{"name": "person", "class": 0, "confidence": 0.9, "box": str(box),
             "keypoints": str(points)} for points in (good, bad)]  # fmt: skip
    pd.DataFrame(rows).to_csv(tmp_path / "clip_000004.csv", index=False)
    with pytest.raises(ValueError, match=r"clip_000004.csv, row 1: 'box' and 'keypoints' must"):
        read_ultralytics(tmp_path)
