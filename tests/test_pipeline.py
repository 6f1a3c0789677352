"""The paper pipeline, end to end on raw COCO-18 pixels."""

import pickle

import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, cross_val_score

from skcross import make_paper_pipeline

from helpers import make_toy_poses

FAST = {"hidden_layer_sizes": (32, 32), "max_epochs": 40, "batch_size": 16, "random_state": 0}


@pytest.fixture(scope="module")
def toy():
    return make_toy_poses(n_per_class=60, seed=0)


@pytest.fixture(scope="module")
def fitted(toy):
    X, y = toy
    return make_paper_pipeline(**FAST).fit(X, y)


def test_steps_and_parameter_routing():
    pipe = make_paper_pipeline(layout="coco17", min_confidence=0.3, lr=0.1)
    assert list(pipe.named_steps) == ["select", "normalize", "impute", "mlp"]
    params = pipe.get_params()
    assert params["select__layout"] == "coco17"
    assert params["select__min_confidence"] == 0.3
    assert params["mlp__lr"] == 0.1 and params["mlp__momentum"] == 0.5
    assert params["impute__strategy"] == "mean"


def test_learns_separable_toy_problem(fitted):
    X_test, y_test = make_toy_poses(n_per_class=40, seed=1)
    assert (fitted.predict(X_test) == y_test).mean() >= 0.95
    assert fitted.classes_.tolist() == ["C", "LONG", "NC"]


def test_missing_knee_still_gets_prediction_missing_neck_is_reported(fitted):
    X_test, y_test = make_toy_poses(n_per_class=10, seed=2)
    X_test = X_test.copy()
    X_test[:, 3 * 9 + 2] = 0.0  # r_knee undetected in every pose
    assert (fitted.predict(X_test) == y_test).mean() >= 0.8
    X_test[0, 3 * 1 + 2] = 0.0  # no neck in pose 0
    with pytest.raises(ValueError, match=r"row\(s\) 0\b"):
        fitted.predict(X_test)
    lenient = pickle.loads(pickle.dumps(fitted)).set_params(normalize__on_invalid="nan")
    with pytest.warns(UserWarning, match="1 pose"):
        assert len(lenient.predict(X_test)) == len(X_test)


def test_pickle_round_trip(fitted, toy):
    X, _ = toy
    loaded = pickle.loads(pickle.dumps(fitted))
    np.testing.assert_array_equal(loaded.predict_proba(X), fitted.predict_proba(X))


def test_cross_val_score_and_grid_search(toy):
    X, y = toy
    small = FAST
    scores = cross_val_score(make_paper_pipeline(**small), X, y, cv=3)
    assert scores.shape == (3,) and scores.mean() > 0.8
    grid = GridSearchCV(
        make_paper_pipeline(**small),
        {"mlp__hidden_layer_sizes": [(8,), (32, 32)], "mlp__lr": [0.05, 0.2]},
        cv=2,
    ).fit(X, y)
    assert set(grid.best_params_) == {"mlp__hidden_layer_sizes", "mlp__lr"}
