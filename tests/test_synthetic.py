"""The synthetic pose generator: API, determinism, and the physics it models."""

import numpy as np
import pandas as pd
import pytest
from sklearn.impute import SimpleImputer
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline

from skcross import (
    PoseNormalizer,
    StablePoseSelector,
    get_layout,
    keypoint_columns,
    make_paper_pipeline,
)
from skcross.datasets import PAPER_CLASS_COUNTS, load_synthetic, make_crossing_poses


@pytest.mark.parametrize("layout", ["coco18", "coco17", "body25", "halpe26"])
@pytest.mark.parametrize("with_confidence", [True, False])
def test_shapes_follow_the_layout(layout, with_confidence):
    X, y, groups = make_crossing_poses(
        90, layout=layout, with_confidence=with_confidence, random_state=0
    )
    k = get_layout(layout).n_keypoints
    assert X.shape == (90, k * (3 if with_confidence else 2))
    assert y.shape == groups.shape == (90,)
    assert set(y) == {"C", "NC", "LONG"}


def test_seeded_runs_reproduce_and_seeds_differ():
    a = make_crossing_poses(200, random_state=3)
    b = make_crossing_poses(200, random_state=3)
    c = make_crossing_poses(200, random_state=4)
    for u, v in zip(a, b, strict=True):
        np.testing.assert_array_equal(u, v)
    assert not np.allclose(np.nan_to_num(a[0]), np.nan_to_num(c[0]))


def test_class_counts_exact_dict_and_weights():
    _, y, _ = make_crossing_poses({"C": 7, "NC": 0, "LONG": 5}, random_state=0)
    assert (y == "C").sum() == 7 and (y == "LONG").sum() == 5 and (y == "NC").sum() == 0
    _, y, _ = make_crossing_poses(100, weights={"C": 1, "NC": 1, "LONG": 2}, random_state=0)
    assert [(y == c).sum() for c in ("C", "NC", "LONG")] == [25, 25, 50]
    with pytest.raises(ValueError, match="unknown labels.*'X'"):
        make_crossing_poses({"X": 3})
    for bad in ({"C": 0, "NC": 0, "LONG": 0}, {"C": -5, "NC": 3}, {"C": 2.5}):
        with pytest.raises(ValueError, match="non-negative integers, not all 0"):
            make_crossing_poses(bad)


def test_unknown_layout_lists_the_choices():
    with pytest.raises(ValueError, match="coco18"):
        make_crossing_poses(10, layout="mpii")


def test_missing_keypoints_are_nan_with_zero_confidence():
    X, _, _ = make_crossing_poses(400, random_state=0)
    cube = X.reshape(len(X), -1, 3)
    missing = np.isnan(cube[:, :, 0])
    assert missing.any(), "the error model must drop some keypoints"
    np.testing.assert_array_equal(missing, np.isnan(cube[:, :, 1]))
    np.testing.assert_array_equal(missing, cube[:, :, 2] == 0)
    present = cube[:, :, 2][~missing]
    assert present.min() >= 0.1 and present.max() <= 1.0


def test_load_synthetic_is_the_papers_mix_with_pure_groups():
    X, y, groups = load_synthetic()
    assert X.shape == (12756, 54)
    assert {c: int((y == c).sum()) for c in PAPER_CLASS_COUNTS} == PAPER_CLASS_COUNTS
    per_group = pd.Series(y).groupby(groups).nunique()
    assert (per_group == 1).all()
    assert 400 < per_group.size < 900  # about 20 frames per pedestrian
    X2, _, _ = load_synthetic()
    np.testing.assert_array_equal(X, X2)


def test_as_frame_bunch():
    bunch = make_crossing_poses(120, as_frame=True, random_state=0)
    names = keypoint_columns("coco18", confidence=True)
    assert list(bunch.data.columns) == names == bunch.feature_names
    assert bunch.target.name == "label" and bunch.groups.name == "ped_id"
    assert list(bunch.frame.columns) == ["ped_id", "label"] + names
    assert len(bunch.metadata) == 120
    assert set(bunch.metadata.behaviour[bunch.target == "NC"]) <= {
        "still", "pacing", "ready", "shifting"
    }  # fmt: skip
    assert (bunch.metadata.behaviour[bunch.target != "NC"] == "walking").all()
    assert "Layout: coco18" in bunch.DESCR
    X, y, groups = make_crossing_poses(120, random_state=0)
    np.testing.assert_array_equal(bunch.data.to_numpy(), X)
    np.testing.assert_array_equal(bunch.target.to_numpy(), y)


def test_headings_follow_the_labels():
    kw = dict(poses_per_pedestrian=2, random_state=1)
    meta = make_crossing_poses(600, as_frame=True, **kw).metadata
    y = make_crossing_poses(600, **kw)[1]
    # off-axis angle: 0 along the camera axis, 90 lateral
    off_axis = np.abs((meta.heading_deg + 90) % 180 - 90)
    assert (off_axis[y == "C"] >= 60).all()
    assert (off_axis[y == "LONG"] <= 30).all()  # oblique, but along the road
    assert off_axis[y == "NC"].std() > 20  # standing faces any direction


def test_crossing_poses_are_seen_from_the_side():
    b = make_crossing_poses(600, noise=0.0, as_frame=True, random_state=2)
    d = b.data
    height = d.l_ankle_y.combine(d.r_ankle_y, max) - d.neck_y
    shoulders = (d.r_shoulder_x - d.l_shoulder_x).abs() / height
    hips = (d.r_hip_x - d.l_hip_x).abs() / height
    c, lon = b.target == "C", b.target == "LONG"
    assert shoulders[c].median() < 0.5 * shoulders[lon].median()
    assert hips[c].median() < 0.5 * hips[lon].median()
    # seen from the front or back, the right shoulder is on the image's left
    # when facing the camera: both orders occur for LONG (toward and away)
    right_left = (d.r_shoulder_x < d.l_shoulder_x)[lon]
    assert 0.25 < right_left.mean() < 0.75


def test_the_states_are_learnable_from_the_stable_keypoints():
    # 3,000 poses (about 150 pedestrians, 50 of them held out): with 1,500 the
    # score of one split of ~25 test pedestrians moves by 0.05 with the data
    X, y, groups = make_crossing_poses(3000, random_state=0)
    train = groups % 3 != 0  # unseen pedestrians for testing
    clf = make_pipeline(
        StablePoseSelector(),
        PoseNormalizer(on_invalid="nan"),
        SimpleImputer(),
        KNeighborsClassifier(n_neighbors=15),
    ).fit(X[train], y[train])
    assert (clf.predict(X[~train]) == y[~train]).mean() > 0.62  # chance is 1/3


def test_paper_pipeline_learns_it():
    X, y, groups = make_crossing_poses(1500, random_state=0)
    train = groups % 3 != 0  # unseen pedestrians for testing
    pipe = make_paper_pipeline(
        hidden_layer_sizes=(64, 64),
        batch_size=16,
        max_epochs=30,
        validation_fraction=None,
        random_state=0,
    ).fit(X[train], y[train])
    assert (pipe.predict(X[~train]) == y[~train]).mean() > 0.55  # chance is 1/3
