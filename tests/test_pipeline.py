"""The paper pipeline, end to end on raw COCO-18 pixels."""

import json
import pickle

import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, cross_val_score

from skcross import (
    InvalidPoseWarning,
    compile_pipeline,
    convert_layout,
    get_layout,
    make_paper_pipeline,
    usable_mask,
)
from skcross.datasets import make_crossing_poses, read_alphapose, read_openpose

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
    # the default: one bad detection does not abort the batch; it is warned
    # about and flagged by usable_mask
    with pytest.warns(UserWarning, match=r"1 pose.*row\(s\) 0\b"):
        assert len(fitted.predict(X_test)) == len(X_test)
    assert usable_mask(fitted, X_test).tolist() == [False] + [True] * (len(X_test) - 1)
    strict = pickle.loads(pickle.dumps(fitted)).set_params(normalize__on_invalid="raise")
    with pytest.raises(ValueError, match=r"row\(s\) 0\b"):
        strict.predict(X_test)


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


def _write_openpose(folder, poses):
    for frame, pose in enumerate(poses):
        people = {"people": [{"pose_keypoints_2d": pose.tolist()}]}
        (folder / f"clip_{frame:012d}_keypoints.json").write_text(json.dumps(people))


def test_reader_tables_go_straight_into_predict(fitted, tmp_path):
    X, _ = make_toy_poses(n_per_class=5, seed=3)
    _write_openpose(tmp_path, X)
    table = read_openpose(tmp_path)  # video, frame, person, then the keypoints
    assert {"video", "frame", "person"} <= set(table.columns)
    expected = fitted.predict_proba(X[table.frame.to_numpy()])
    np.testing.assert_allclose(fitted.predict_proba(table), expected, atol=1e-12)
    np.testing.assert_allclose(compile_pipeline(fitted).predict_proba(table), expected, atol=1e-6)

    # AlphaPose (COCO-17, with a score column) into a COCO-18 model: the error
    # names the layout and the conversion, which then works
    coco17 = convert_layout(X, "coco18", "coco17")
    detections = [
        {"image_id": f"{i}.jpg", "category_id": 1, "score": 2.0, "keypoints": pose.tolist()}
        for i, pose in enumerate(coco17)
    ]
    path = tmp_path / "alphapose-results.json"
    path.write_text(json.dumps(detections))
    alpha = read_alphapose(path, video="clip")
    # a fitted model keeps its layout: the message says to convert, not to pass layout=
    fitted_on = r"look like layout 'coco17', but this was fitted on 'coco18' poses: convert them"
    with pytest.raises(ValueError, match=fitted_on + r" with skcross.convert_layout\(X, 'coco17'"):
        fitted.predict(alpha)
    converted = convert_layout(alpha, "coco17", "coco18")
    assert "score" in converted and "person" in converted
    assert len(fitted.predict(converted)) == len(alpha)
    np.testing.assert_array_equal(
        compile_pipeline(fitted).predict(converted), fitted.predict(converted)
    )


def test_pipeline_fitted_on_a_reader_table(tmp_path):
    X, y = make_toy_poses(n_per_class=8, seed=4)
    _write_openpose(tmp_path, X)
    table = read_openpose(tmp_path)
    labels = y[table.frame.to_numpy()]
    pipe = make_paper_pipeline(hidden_layer_sizes=(8,), max_epochs=2, random_state=0)
    pipe.fit(table, labels)
    assert "frame" not in pipe.feature_names_in_
    shuffled = table.sample(frac=1.0, axis=1, random_state=0)
    np.testing.assert_array_equal(pipe.predict_proba(shuffled), pipe.predict_proba(table))
    np.testing.assert_allclose(
        compile_pipeline(pipe).predict_proba(shuffled), pipe.predict_proba(table), atol=1e-6
    )


def _with_neck_and_shoulders_only(X, rows):
    """``X`` (COCO-18, x, y, c) with ``rows`` reduced to a neck and two
    shoulders 0.04 px apart in y: load_synthetic()'s top-down poses that made
    the paper MLP diverge (normalized by their y-range, x reached +-1000)."""
    cube = X.reshape(len(X), 18, 3).copy()
    neck, right, left = (
        get_layout("coco18").index(k) for k in ("neck", "r_shoulder", "l_shoulder")
    )
    others = [i for i in range(18) if i not in (neck, right, left)]
    cube[np.ix_(rows, others, [2])] = 0.0
    cube[rows, right, 1] = cube[rows, neck, 1] - 0.02
    cube[rows, left, 1] = cube[rows, neck, 1] + 0.02
    return cube.reshape(len(X), -1)


def test_poses_of_neck_and_shoulders_only_train_as_the_mean_pose_not_as_blown_up_values():
    X, y, _ = make_crossing_poses(150, random_state=0)
    rows = np.arange(0, 150, 5)
    X = _with_neck_and_shoulders_only(X, rows)
    pipe = make_paper_pipeline(hidden_layer_sizes=(16,), max_epochs=8, random_state=0)
    with pytest.warns(InvalidPoseWarning, match="30 with fewer than 4 keypoints present"):
        pipe.fit(X, y)
    with pytest.warns(InvalidPoseWarning):
        normalized = pipe[:2].transform(X)
        features = pipe[:-1].transform(X)
    assert np.isnan(normalized[rows]).all()  # not +-1000
    assert np.abs(features).max() < 5  # imputed as the mean pose
    # before, the loss grew to 1e24 in 8 epochs; log(3) = 1.1 is chance
    assert max(pipe.named_steps["mlp"].net_.history[:, "train_loss"]) < 2
    assert not usable_mask(pipe, X)[rows].any()


def test_usable_mask_of_a_pipeline_without_normalizer_is_the_paper_rule():
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import Pipeline

    from skcross import StablePoseSelector

    X, _, _ = make_crossing_poses(40, random_state=0)
    X[::3, 3:5] = np.nan  # no neck
    pipe = Pipeline([("select", StablePoseSelector()), ("clf", LogisticRegression())])
    mask = usable_mask(pipe, X)
    np.testing.assert_array_equal(mask, usable_mask("coco18", X))
    assert not mask[::3].any() and mask.sum() > 20
