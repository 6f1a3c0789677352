"""PoseMLPClassifier's class_weight / sample_weight and its pose augmentations."""

import numpy as np
import pytest
import torch
from sklearn.metrics import recall_score
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_score
from sklearn.utils.class_weight import compute_sample_weight

from skcross import PoseMLPClassifier, make_robust_pipeline
from skcross.datasets import make_crossing_poses
from skcross.estimators._mlp import _Augment, _KeypointDropout, _mirror_columns, _PoseJitter
from skcross.pose._layouts import STABLE_KEYPOINTS


def _imbalanced(seed=0):
    """Two overlapping classes, 9 to 1: unweighted, the net leans to the majority."""
    rng = np.random.RandomState(seed)
    X = np.r_[rng.normal(0.0, 1.0, (540, 4)), rng.normal(1.0, 1.0, (60, 4))]
    y = np.array(["C"] * 540 + ["NC"] * 60)
    return X, y


def _small(**params):
    params = {"hidden_layer_sizes": (16,), "max_epochs": 15, "random_state": 0, **params}
    return PoseMLPClassifier(**params)


def test_balanced_class_weight_lifts_the_minority_recall():
    X, y = _imbalanced()
    plain = _small().fit(X, y)
    balanced = _small(class_weight="balanced").fit(X, y)
    recall = {
        name: recall_score(y, model.predict(X), pos_label="NC")
        for name, model in (("plain", plain), ("balanced", balanced))
    }
    assert recall["plain"] < 0.5 and recall["balanced"] > 0.8


def test_class_weight_is_sample_weight_by_class():
    X, y = _imbalanced()
    by_class = _small(class_weight="balanced").fit(X, y)
    by_pose = _small().fit(X, y, sample_weight=compute_sample_weight("balanced", y))
    np.testing.assert_array_equal(by_class.predict_proba(X), by_pose.predict_proba(X))
    as_dict = _small(class_weight={"C": 1.0, "NC": 9.0}).fit(X, y)
    np.testing.assert_array_equal(as_dict.predict_proba(X), by_class.predict_proba(X))


def test_unit_weights_train_as_no_weights():
    X, y = _imbalanced()
    plain = _small(max_epochs=3).fit(X, y)
    ones = _small(max_epochs=3).fit(X, y, sample_weight=np.ones(len(y)))
    np.testing.assert_array_equal(plain.predict_proba(X), ones.predict_proba(X))
    # the weights are scaled to a mean of 1: a constant factor changes nothing
    tens = _small(max_epochs=3).fit(X, y, sample_weight=np.full(len(y), 10.0))
    np.testing.assert_allclose(tens.predict_proba(X), ones.predict_proba(X), atol=1e-6)


def test_a_class_of_weight_zero_is_not_learned():
    rng = np.random.RandomState(1)
    centers = {"C": [2, 0], "NC": [0, 2], "LONG": [-2, -2]}
    y = np.array(list(centers) * 60)
    X = np.array([centers[c] for c in y]) + rng.normal(0, 0.3, (len(y), 2))
    weights = np.where(y == "LONG", 0.0, 1.0)
    clf = _small(max_epochs=20).fit(X, y, sample_weight=weights)
    assert "LONG" in clf.classes_  # still a class: its poses were seen, weighing nothing
    assert np.mean(clf.predict(X[y == "LONG"]) == "LONG") < 0.2
    assert np.mean(clf.predict(X[y != "LONG"]) == y[y != "LONG"]) > 0.9


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        (-np.ones(600), r"600 negative weight\(s\), at row\(s\) 0, 1, 2"),
        (np.r_[np.ones(599), np.nan], r"1 NaN or infinite weight\(s\), at row\(s\) 599"),
        (np.r_[np.inf, np.ones(599)], r"1 NaN or infinite weight\(s\), at row\(s\) 0"),
        (np.zeros(600), "sample_weight is zero for every pose"),
        (np.ones(5), r"one weight per pose, shape \(600,\); got shape \(5,\)"),
    ],
)
def test_bad_weights_are_refused(weights, message):
    X, y = _imbalanced()
    with pytest.raises(ValueError, match=message):
        _small(max_epochs=1).fit(X, y, sample_weight=weights)


def test_class_weights_that_weigh_nothing_or_name_no_class_are_refused():
    X, y = _imbalanced()
    with pytest.raises(ValueError, match=r"class_weight names label\(s\) \['LONG'\]"):
        _small(max_epochs=1, class_weight={"LONG": 2.0}).fit(X, y)
    with pytest.raises(ValueError, match="sample_weight times class_weight is zero"):
        _small(max_epochs=1, class_weight={"C": 0.0, "NC": 0.0}).fit(X, y)


def test_weights_in_pipelines_cross_validation_and_grid_search():
    X, y, groups = make_crossing_poses(240, random_state=0)
    weights = compute_sample_weight("balanced", y)
    pipe = make_robust_pipeline(hidden_layer_sizes=(8,), max_epochs=2, random_state=0)
    fitted = pipe.fit(X, y, mlp__sample_weight=weights)
    assert fitted.predict(X[:3]).shape == (3,)
    scores = cross_val_score(
        pipe,
        X,
        y,
        groups=groups,
        cv=GroupKFold(2),
        scoring="balanced_accuracy",
        params={"mlp__sample_weight": weights},
    )
    assert scores.shape == (2,) and np.isfinite(scores).all()
    grid = GridSearchCV(pipe, {"mlp__class_weight": [None, "balanced"]}, cv=GroupKFold(2))
    grid.fit(X, y, groups=groups, mlp__sample_weight=weights)
    assert grid.best_params_["mlp__class_weight"] in (None, "balanced")
    with pytest.raises(ValueError, match="negative weight"):
        pipe.fit(X, y, mlp__sample_weight=-weights)


def _stable_pose(n=3, seed=0):
    return torch.from_numpy(np.random.RandomState(seed).normal(0, 1, (n, 18)).astype(np.float32))


def test_mirror_swaps_right_and_left_and_flips_x():
    order = _mirror_columns()
    names = [f"{kp}_{axis}" for kp in STABLE_KEYPOINTS for axis in "xy"]
    mirrored = [names[i] for i in order]
    assert mirrored[:4] == ["neck_x", "neck_y", "l_shoulder_x", "l_shoulder_y"]
    assert mirrored[-2:] == ["r_ankle_x", "r_ankle_y"]
    X = _stable_pose()
    X[0, 6] = float("nan")  # a missing r_hip stays missing, as the l_hip
    flip = _PoseJitter(1.0, 0.0, 0.0, torch.Generator().manual_seed(0))
    once = flip(X)
    assert torch.isnan(once[0, 8]) and not torch.isnan(once[0, 6])
    np.testing.assert_array_equal(once[:, 0::2].nan_to_num(), -X[:, order][:, 0::2].nan_to_num())
    np.testing.assert_array_equal(once[:, 1::2].nan_to_num(), X[:, order][:, 1::2].nan_to_num())
    np.testing.assert_array_equal(flip(once).nan_to_num(), X.nan_to_num())  # twice: as it was


def test_scale_and_noise_vary_the_pose_reproducibly():
    X = _stable_pose(200)
    scaled = _PoseJitter(0.0, 0.2, 0.0, torch.Generator().manual_seed(0))(X)
    ratio = (scaled / X).numpy()
    np.testing.assert_allclose(ratio, ratio[:, :1].repeat(18, axis=1), rtol=1e-5)
    assert 0.1 < np.log(ratio[:, 0]).std() < 0.3
    noisy = _PoseJitter(0.0, 0.0, 0.05, torch.Generator().manual_seed(0))(X)
    assert 0.04 < float((noisy - X).std()) < 0.06
    again = _PoseJitter(0.0, 0.0, 0.05, torch.Generator().manual_seed(0))(X)
    np.testing.assert_array_equal(noisy, again)


def test_fit_trains_on_augmented_batches_and_needs_stable_keypoints_for_mirror():
    X, y, _ = make_crossing_poses(120, random_state=0)
    X = np.nan_to_num(np.asarray(X, dtype=float)[:, :18])
    clf = _small(mirror=0.5, scale_jitter=0.1, keypoint_noise=0.02, keypoint_dropout=0.1,
                 missing_indicator=True, max_epochs=2).fit(X, y)  # fmt: skip
    augment = clf.net_.iterator_train__augment
    assert isinstance(augment, _Augment)
    assert [type(step) for step in augment.steps] == [_PoseJitter, _KeypointDropout]
    plain = _small(max_epochs=2).fit(X, y)
    assert plain.net_.iterator_train__augment is None
    same = _small(mirror=0.5, scale_jitter=0.1, keypoint_noise=0.02, keypoint_dropout=0.1,
                  missing_indicator=True, max_epochs=2).fit(X, y)  # fmt: skip
    np.testing.assert_array_equal(same.predict_proba(X), clf.predict_proba(X))
    with pytest.raises(ValueError, match="mirror swaps the right and left stable keypoints"):
        _small(mirror=0.5, max_epochs=1).fit(X[:, :4], y)
