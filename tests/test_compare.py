"""compare_models: shared grouped outer folds, nested search, tidy results, bad input."""

import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest
from joblib import parallel_config
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.dummy import DummyClassifier
from sklearn.metrics import accuracy_score

from skcross import (
    InvalidPoseWarning,
    PoseNormalizer,
    default_param_grid,
    make_model,
    make_robust_pipeline,
    usable_mask,
)
from skcross.datasets import make_crossing_poses
from skcross.model_selection import ComparisonResult, PaperSplit, compare_models

from helpers import crossing_poses

TINY_MLP = {"mlp__hidden_layer_sizes": [(16, 16)], "mlp__max_epochs": [30]}
# the headline first: balanced accuracy and the recalls, then plain accuracy
SCORES = ["balanced_accuracy", "recall_C", "recall_NC", "recall_LONG", "accuracy"]


@pytest.fixture(scope="module")
def poses():
    return crossing_poses(n_pedestrians=24, poses_per_pedestrian=8)


@pytest.fixture(scope="module")
def result(poses):
    X, y, groups = poses
    return compare_models(
        None,
        X,
        y,
        groups=groups,
        cv=3,
        random_state=0,
        param_grids={"mlp": TINY_MLP, "robust": TINY_MLP, "svm": {"svm__C": [1.0, 10.0]}},
    )


def test_every_model_is_scored_on_every_fold_and_metric(result):
    assert isinstance(result, ComparisonResult)
    assert result.models == ("mlp", "robust", "svm", "logreg")
    assert list(result.scores.columns) == ["model", "fold", "metric", "value"]
    assert result.metrics == tuple(SCORES) + ("fit_time", "predict_time")
    assert len(result.scores) == 4 * 3 * 7
    counts = result.scores.groupby(["model", "metric"]).size()
    assert (counts == 3).all()


def test_all_models_share_the_same_grouped_outer_splits(result, poses):
    _, _, groups = poses
    pred = result.predictions
    by_model = {
        model: [set(rows["sample"]) for _, rows in part.groupby("fold")]
        for model, part in pred.groupby("model")
    }
    assert by_model["mlp"] == by_model["robust"] == by_model["svm"] == by_model["logreg"]
    folds = by_model["mlp"]
    assert sorted(set().union(*folds)) == list(range(len(groups)))  # a partition
    # no pedestrian on both sides: each one's poses are tested in one fold only
    fold_of = pred[pred["model"] == "mlp"].assign(ped=lambda d: groups[d["sample"]])
    assert (fold_of.groupby("ped")["fold"].nunique() == 1).all()


def test_scores_and_summaries_agree_with_the_predictions(result):
    pred, scores = result.predictions, result.scores
    for (model, fold), rows in pred.groupby(["model", "fold"]):
        here = (scores["model"] == model) & (scores["fold"] == fold)
        recorded = scores[here].set_index("metric")["value"]
        assert recorded["accuracy"] == pytest.approx(accuracy_score(rows["y_true"], rows["y_pred"]))
        long_rows = rows[rows["y_true"] == "LONG"]
        assert recorded["recall_LONG"] == pytest.approx((long_rows["y_pred"] == "LONG").mean())
    summary = result.summary()
    svm_acc = scores.query("model == 'svm' and metric == 'accuracy'")["value"]
    assert summary.loc["svm", ("accuracy", "mean")] == pytest.approx(svm_acc.mean())
    assert summary.loc["svm", ("accuracy", "std")] == pytest.approx(svm_acc.std())
    table = result.per_class_report("logreg")
    rows = pred[pred["model"] == "logreg"]
    assert table.iloc[-1]["Correct"] == (rows["y_true"] == rows["y_pred"]).sum()


def test_paired_differences_are_per_fold_score_differences(result):
    diffs = result.paired_differences()
    assert set(diffs["model"]) == {"robust", "svm", "logreg"}  # reference is the mlp
    wide = result.scores.pivot_table(index=["fold", "metric"], columns="model", values="value")
    got = diffs.set_index(["model", "fold", "metric"])["value"]
    for (fold, metric), row in wide.iterrows():
        assert got[("svm", fold, metric)] == pytest.approx(row["svm"] - row["mlp"])
    against_svm = result.paired_differences("svm")
    assert set(against_svm["model"]) == {"mlp", "robust", "logreg"}
    summary = result.difference_summary()
    acc = diffs.query("model == 'logreg' and metric == 'accuracy'")["value"]
    assert summary.loc[("logreg", "accuracy"), "better"] == (acc > 0).sum()
    assert summary.loc[("logreg", "accuracy"), "mean"] == pytest.approx(acc.mean())
    text = str(result)
    assert "Paired differences (model - mlp)" in text and "logreg" in text


def test_best_params_come_from_each_models_grid(result):
    best = result.best_params.set_index(["model", "fold"])
    assert all(
        p == {"mlp__hidden_layer_sizes": (16, 16), "mlp__max_epochs": 30}
        for p in best.loc["mlp", "params"]
    )
    assert best.loc["mlp", "inner_score"].isna().all()  # one candidate: no search
    assert all(p["svm__C"] in (1.0, 10.0) for p in best.loc["svm", "params"])
    logreg_grid = default_param_grid("logreg")["logreg__C"]
    assert all(p["logreg__C"] in logreg_grid for p in best.loc["logreg", "params"])
    assert best.loc["logreg", "inner_score"].between(0, 1).all()


class _RecordingClassifier(ClassifierMixin, BaseEstimator):
    """Predicts the majority class; remembers the row ids (column 0) of every fit."""

    fits = []

    def __init__(self, tag=0):
        self.tag = tag

    def fit(self, X, y):
        self.fits.append(set(np.asarray(X)[:, 0].astype(int)))
        self.classes_, counts = np.unique(y, return_counts=True)
        self.majority_ = self.classes_[np.argmax(counts)]
        return self

    def predict(self, X):
        return np.full(len(X), self.majority_, dtype=object)


def test_the_inner_search_never_sees_the_test_part(poses):
    _, y, groups = poses
    X = np.arange(len(y), dtype=float)[:, None]  # column 0 is the row id
    _RecordingClassifier.fits = []
    result = compare_models(
        {"rec": _RecordingClassifier()},
        X,
        y,
        groups=groups,
        cv=3,
        inner_cv=2,
        param_grids={"rec": {"tag": [0, 1]}},
        random_state=0,
    )
    fits = _RecordingClassifier.fits
    assert len(fits) == 3 * (2 * 2 + 1)  # per fold: 2 candidates x 2 inner folds + refit
    tests = [set(rows["sample"]) for _, rows in result.predictions.groupby("fold")]
    for fold, test in enumerate(tests):
        for seen in fits[5 * fold : 5 * fold + 5]:
            assert not seen & test
        assert fits[5 * fold + 4] == set(range(len(y))) - test  # refit on all training


def test_same_seed_reproduces_and_another_seed_changes_the_folds(poses):
    X, y, groups = poses
    models = {"mlp": None, "logreg": None}
    grids = {"mlp": {**TINY_MLP, "mlp__max_epochs": [5]}, "logreg": {"logreg__C": [1.0]}}
    runs = [
        compare_models(models, X, y, groups=groups, cv=3, param_grids=grids, random_state=seed)
        for seed in (1, 1, 2)
    ]
    scores = [run.scores[~run.scores["metric"].str.endswith("_time")] for run in runs]
    pd.testing.assert_frame_equal(scores[0], scores[1])
    pd.testing.assert_frame_equal(runs[0].predictions, runs[1].predictions)
    assert not runs[0].predictions["sample"].equals(runs[2].predictions["sample"])


def test_without_groups_folds_are_stratified(poses):
    X, y, _ = poses
    result = compare_models({"dummy": DummyClassifier()}, X, y, cv=4, random_state=0)
    per_fold = result.predictions.groupby("fold")["y_true"].value_counts().unstack()
    assert (per_fold.max() - per_fold.min()).max() <= 1


def test_paper_split_as_outer_cv(poses):
    X, y, groups = poses
    result = compare_models(
        {"dummy": DummyClassifier()}, X, y, groups=groups, cv=PaperSplit(test_size=48)
    )
    assert result.n_folds == 1
    assert result.predictions["sample"].tolist() == list(range(len(y) - 48, len(y)))


def test_custom_scoring_replaces_the_default_metrics(poses):
    X, y, groups = poses
    result = compare_models(
        ["logreg"], X, y, groups=groups, cv=3, random_state=0, scoring=["accuracy", "f1_macro"]
    )
    assert result.metrics == ("accuracy", "f1_macro", "fit_time", "predict_time")


def test_a_test_part_without_a_class_gets_nan_recall_and_a_warning():
    X, y, groups = crossing_poses(n_pedestrians=12, poses_per_pedestrian=4)
    keep = (y != "LONG") | np.isin(groups, ["ped_2", "ped_5", "ped_8"])  # 3 LONG peds
    X, y, groups = X[keep], y[keep], groups[keep]
    with pytest.warns(UserWarning, match="test part has no poses of class"):
        result = compare_models(
            {"dummy": DummyClassifier()}, X, y, groups=groups, cv=4, random_state=0
        )
    recall = result.scores.query("metric == 'recall_LONG'")["value"]
    assert recall.isna().sum() == 1
    assert np.isfinite(result.summary().loc["dummy", ("recall_LONG", "mean")])


def test_models_are_given_by_name_pair_or_dict(poses):
    X, y, groups = poses
    dummy = DummyClassifier(strategy="most_frequent")
    result = compare_models(["logreg", ("dummy", dummy)], X, y, groups=groups, cv=3, random_state=0)
    assert result.models == ("logreg", "dummy") and result.reference == "logreg"
    assert make_model("svm").get_params()["svm__kernel"] == "rbf"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            {"models": ["mlp", "xgboost"]},
            "Unknown model 'xgboost'; known models are 'mlp', 'robust', 'svm', 'logreg'",
        ),
        (
            {"models": ["svm"], "param_grids": {"svm": {"svm__gama": [1]}}},
            r"model 'svm' sets \['svm__gama'\], which it does not have; its parameters include",
        ),
        ({"models": ["svm"], "param_grids": {"logreg": {}}}, "not being compared"),
        ({"models": ["logreg"], "cv": 30}, "30 folds need at least 30 pedestrians"),
        ({"models": ["logreg"], "reference": "mlp"}, "reference='mlp' is not among"),
    ],
)
def test_bad_arguments_say_what_and_what_works(poses, kwargs, message):
    X, y, groups = poses
    models = kwargs.pop("models")
    with pytest.raises(ValueError, match=message):
        compare_models(models, X, y, groups=groups, **kwargs)


def test_a_missing_or_unknown_class_is_an_error(poses):
    X, y, groups = poses
    no_long = y != "LONG"
    message = r"y has no poses of class \['LONG'\].*found C: 64, NC: 64"
    with pytest.raises(ValueError, match=message):
        compare_models(["logreg"], X[no_long], y[no_long], groups=groups[no_long])
    y_other = y.copy()
    y_other[:5] = "walking"
    with pytest.raises(ValueError, match=r"y holds labels \['walking'\] outside labels="):
        compare_models(["logreg"], X, y_other, groups=groups)


def test_a_class_of_one_pedestrian_is_refused_saying_how_many_it_has():
    X, y, groups = crossing_poses(n_pedestrians=9, poses_per_pedestrian=3)
    keep = (y != "LONG") | (groups == "ped_2")  # one LONG pedestrian only
    with pytest.raises(ValueError, match=r"LONG has 1 pedestrian \('ped_2', 3 poses\)"):
        compare_models(["logreg"], X[keep], y[keep], groups=groups[keep], cv=3)


def test_a_training_part_without_a_class_is_an_error():
    X, y, groups = crossing_poses(n_pedestrians=9, poses_per_pedestrian=3)
    test = np.isin(groups, np.unique(groups[y == "LONG"]))  # every LONG pedestrian tested
    cv = [(np.flatnonzero(~test), np.flatnonzero(test))]
    with pytest.raises(ValueError, match=r"training part has no poses of class \['LONG'\]"):
        compare_models(["logreg"], X, y, groups=groups, cv=cv)


def test_too_few_pedestrians_for_the_inner_folds_is_an_error():
    X, y, groups = crossing_poses(n_pedestrians=9, poses_per_pedestrian=3)
    message = "needs 7 inner folds, but outer fold 0's training part holds only 6 pedestrians"
    with pytest.raises(ValueError, match=message):
        compare_models(["logreg"], X, y, groups=groups, cv=3, inner_cv=7)


def test_threaded_fits_reproduce_the_sequential_run(poses):
    # torch seeds from a process-wide RNG: concurrent MLP fits must not mix draws
    X, y, groups = poses
    grids = {"mlp": {"mlp__hidden_layer_sizes": [(8, 8)], "mlp__max_epochs": [3]}}
    run = dict(groups=groups, cv=4, param_grids=grids, random_state=0)
    sequential = compare_models(["mlp"], X, y, **run)
    with parallel_config("threading", n_jobs=2):
        threaded = compare_models(["mlp"], X, y, **run)
    pd.testing.assert_frame_equal(threaded.predictions, sequential.predictions)


def test_mlp_fits_in_concurrent_threads_match_sequential_fits(poses):
    X, y, _ = poses

    def proba(seed):
        mlp = make_model("mlp", hidden_layer_sizes=(8, 8), max_epochs=3, random_state=seed)
        return mlp.fit(X, y).predict_proba(X)

    seeds = [1, 2]
    expected = [proba(seed) for seed in seeds]
    with ThreadPoolExecutor(2) as pool:
        for _ in range(30):  # unguarded, some rounds mix the two fits' seeds
            for got, want in zip(pool.map(proba, seeds), expected, strict=True):
                np.testing.assert_array_equal(got, want)


def test_missing_labels_or_pedestrians_are_named(poses):
    X, y, groups = poses
    y = np.asarray(y, dtype=object).copy()
    y[5] = np.nan
    with pytest.raises(ValueError, match=r"y has 1 missing value\(s\) .* row\(s\) 5;"):
        compare_models(["logreg"], X, y, groups=groups, cv=3, random_state=0)
    groups = np.asarray(groups, dtype=object).copy()
    groups[[2, 9]] = None
    with pytest.raises(ValueError, match=r"groups has 2 missing value\(s\) .* row\(s\) 2, 9;"):
        compare_models(["logreg"], X, poses[1], groups=groups, cv=3, random_state=0)


def test_unusable_poses_are_warned_about_once_per_model_not_on_every_fold():
    X, y, groups = make_crossing_poses(300, estimator="mixed", random_state=0)
    robust = make_robust_pipeline(hidden_layer_sizes=(16,), max_epochs=2)
    unusable = np.flatnonzero(~usable_mask(robust, X))
    assert unusable.size  # the mixed estimators lose poses
    # the same normalizer rule, but a grid over it: its candidates may differ, so
    # that model keeps its own warnings
    searched = make_robust_pipeline(hidden_layer_sizes=(16,), max_epochs=2)
    grids = {"searched": {"normalize__center": ["neck_or_hips"], "mlp__max_epochs": [1, 2]}}
    with warnings.catch_warnings(record=True) as caught, parallel_config("threading", n_jobs=2):
        warnings.simplefilter("always")
        compare_models(
            {"robust": robust, "searched": searched},
            X,
            y,
            groups=groups,
            cv=3,
            param_grids=grids,
            random_state=0,
        )
    messages = [str(w.message) for w in caught if w.category is InvalidPoseWarning]
    once = [message for message in messages if message.startswith("Model 'robust': ")]
    assert len(once) == 1
    assert f"{unusable.size} pose(s) cannot be normalized" in once[0]
    assert f"at row(s) {', '.join(map(str, unusable[:5]))}" in once[0]  # the rows of X
    # the searched model's fits and predictions (inner folds too) warn themselves
    assert len(messages) - 1 > 3 * 2
    # and the quiet folds leave nothing behind: the caller's normalizers warn again
    with pytest.warns(InvalidPoseWarning):
        PoseNormalizer(on_invalid="nan").fit_transform(np.full((1, 4), np.nan))
