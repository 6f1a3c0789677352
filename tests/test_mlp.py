"""Behaviour of PoseMLPClassifier beyond scikit-learn's common checks."""

import pickle

import joblib
import numpy as np
import pandas as pd
import pytest
import torch
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV

from skcross import PoseMLP, PoseMLPClassifier


def _data(n=150, seed=0):
    rng = np.random.RandomState(seed)
    centers = {"C": [2, 0, 0, 0], "NC": [0, 2, 0, 0], "LONG": [0, 0, 2, 0]}
    y = np.array(list(centers) * (n // 3))
    X = np.array([centers[label] for label in y]) + rng.normal(0, 0.5, (len(y), 4))
    return X, y


def _small(**params):
    params = {"hidden_layer_sizes": (16, 16), "max_epochs": 15, "random_state": 0, **params}
    return PoseMLPClassifier(**params)


def test_paper_defaults_and_parameter_count():
    clf = PoseMLPClassifier()
    assert clf.hidden_layer_sizes == (768, 768)
    assert (clf.lr, clf.momentum, clf.batch_size, clf.max_epochs) == (0.2, 0.5, 128, 50)
    assert (clf.lr_factor, clf.lr_patience) == (0.5, 3)
    module = PoseMLP(n_features=18, n_classes=3, hidden_layer_sizes=(768, 768))
    n_params = sum(p.numel() for p in module.parameters())
    assert n_params == 607_491  # 2,373 KiB of float32: the paper's 2,378 KB pickle
    linear = [m for m in module.modules() if isinstance(m, torch.nn.Linear)]
    assert [m.in_features for m in linear] == [18, 768, 768]


def test_string_labels_in_and_out_and_probabilities():
    X, y = _data()
    clf = _small().fit(X, y)
    assert clf.classes_.tolist() == ["C", "LONG", "NC"]
    pred = clf.predict(X)
    assert set(pred) <= {"C", "NC", "LONG"} and pred.dtype == y.dtype
    assert (pred == y).mean() > 0.9
    proba = clf.predict_proba(X)
    assert proba.shape == (len(X), 3) and proba.dtype == np.float64
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(clf.classes_[proba.argmax(1)], pred)


def test_lists_float64_and_dataframes():
    X, y = _data()
    clf = _small().fit(X.tolist(), y.tolist())
    assert clf.n_features_in_ == 4 and not hasattr(clf, "feature_names_in_")
    df = pd.DataFrame(X, columns=["a", "b", "c", "d"])
    clf_df = _small().fit(df, pd.Series(y))
    np.testing.assert_array_equal(clf_df.feature_names_in_, ["a", "b", "c", "d"])
    np.testing.assert_array_equal(clf_df.predict(df), clf.predict(X))
    with pytest.raises(ValueError, match="expecting 4 features"):
        clf.predict(X[:, :3])


def test_same_seed_same_predictions_and_global_rng_untouched():
    X, y = _data()
    state = torch.get_rng_state()
    a = _small(dropout=0.2).fit(X, y).predict_proba(X)
    assert torch.equal(state, torch.get_rng_state())
    b = _small(dropout=0.2).fit(X, y).predict_proba(X)
    np.testing.assert_array_equal(a, b)
    c = _small(dropout=0.2).set_params(random_state=1).fit(X, y).predict_proba(X)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("dump", ["pickle", "joblib"])
def test_pickle_round_trip(dump, tmp_path):
    X, y = _data()
    clf = _small().fit(X, y)
    if dump == "pickle":
        loaded = pickle.loads(pickle.dumps(clf))
    else:
        joblib.dump(clf, tmp_path / "clf.joblib")
        loaded = joblib.load(tmp_path / "clf.joblib")
    np.testing.assert_array_equal(loaded.predict_proba(X), clf.predict_proba(X))
    np.testing.assert_array_equal(loaded.predict(X), clf.predict(X))


def test_history_scheduler_and_validation_split():
    X, y = _data(300)
    clf = _small(max_epochs=12, lr=5.0, lr_patience=0, validation_fraction=0.2).fit(X, y)
    history = clf.net_.history
    assert len(history) == 12
    assert "valid_loss" in history[-1] and "train_loss" in history[-1]
    # stratified 20 % hold-out: 60 of 300, 20 per class
    batches = history[0]["batches"]
    assert sum(b.get("valid_batch_size", 0) for b in batches) == 60
    assert sum(b.get("train_batch_size", 0) for b in batches) == 240
    lrs = [group["lr"] for group in clf.net_.optimizer_.param_groups]
    assert lrs[0] < 5.0  # the plateau scheduler cut the learning rate


def test_no_validation_split_follows_train_loss():
    X, y = _data()
    clf = _small(validation_fraction=0.0, max_epochs=3).fit(X, y)
    assert "valid_loss" not in clf.net_.history[-1]


def test_clone_and_grid_search():
    X, y = _data()
    grid = GridSearchCV(
        _small(max_epochs=5),
        {"hidden_layer_sizes": [(8,), (16, 16)], "lr": [0.05, 0.2]},
        cv=2,
    ).fit(X, y)
    assert set(grid.best_params_) == {"hidden_layer_sizes", "lr"}
    assert grid.best_estimator_.predict(X[:3]).dtype == y.dtype
    cloned = clone(grid.best_estimator_)
    assert not hasattr(cloned, "net_")


def test_verbose_shows_progress(capsys):
    X, y = _data(60)
    _small(max_epochs=2, verbose=1).fit(X, y)
    captured = capsys.readouterr()
    assert "train_loss" in captured.out
    callbacks = dict(_small(max_epochs=1, verbose=1).fit(X, y).net_.callbacks_)
    assert "progress_bar" in callbacks and "lr_scheduler" in callbacks


def test_bad_parameters():
    X, y = _data(30)
    with pytest.raises(ValueError, match="hidden_layer_sizes must be a non-empty tuple"):
        PoseMLPClassifier(hidden_layer_sizes=()).fit(X, y)
    with pytest.raises(ValueError, match="'lr' parameter"):
        PoseMLPClassifier(lr=-1).fit(X, y)
    with pytest.raises(ValueError, match="Unknown label type"):
        _small().fit(X, np.linspace(0, 1, len(X)))
    with pytest.raises(ValueError, match="Input X contains NaN"):
        _small().fit(np.full_like(X, np.nan), y)


def test_split_falls_back_to_shuffled_when_training_side_cannot_hold_every_class():
    X = np.random.RandomState(0).rand(6, 4)
    y = np.array(["C", "NC", "LONG"] * 2)
    clf = PoseMLPClassifier((4,), max_epochs=1, validation_fraction=0.7, random_state=0)
    batches = clf.fit(X, y).net_.history[0]["batches"]
    assert sum(b.get("train_batch_size", 0) for b in batches) == 1
    assert sum(b.get("valid_batch_size", 0) for b in batches) == 5


def test_predict_reads_only_fitted_state():
    X, y = _data()
    clf = _small(max_epochs=2).fit(X, y)
    proba = clf.predict_proba(X)
    clf.set_params(device="meta")  # not where the module lives: must not matter
    np.testing.assert_array_equal(clf.predict_proba(X), proba)
    np.testing.assert_array_equal(clf.predict(X), clf.classes_[proba.argmax(1)])
