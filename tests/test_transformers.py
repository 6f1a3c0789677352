"""Behaviour of StablePoseSelector and PoseNormalizer on hand-built poses."""

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import NotFittedError

from skcross import (
    STABLE_KEYPOINTS,
    InvalidPoseWarning,
    PoseNormalizer,
    StablePoseSelector,
    get_layout,
    keypoint_columns,
    normalize_poses,
)
from skcross.pose._layouts import layout_columns

STABLE_NAMES = [
    "neck_x", "neck_y", "r_shoulder_x", "r_shoulder_y", "l_shoulder_x", "l_shoulder_y",
    "r_hip_x", "r_hip_y", "l_hip_x", "l_hip_y", "r_knee_x", "r_knee_y",
    "l_knee_x", "l_knee_y", "r_ankle_x", "r_ankle_y", "l_ankle_x", "l_ankle_y",
]  # fmt: skip


def _pose(layout, conf=None):
    """One pose where keypoint i sits at (10 * i, 100 + i), optional confidences."""
    n = get_layout(layout).n_keypoints
    cube = np.stack([10.0 * np.arange(n), 100.0 + np.arange(n)], axis=1)
    if conf is not None:
        cube = np.column_stack([cube, np.broadcast_to(conf, n)])
    return cube.reshape(1, -1)


@pytest.mark.parametrize("layout", ["coco18", "body25", "halpe26"])
def test_selector_picks_stable_keypoints_by_layout(layout):
    lay = get_layout(layout)
    out = StablePoseSelector(layout=layout).fit_transform(_pose(layout))
    expected = []
    for name in STABLE_NAMES[::2]:
        i = lay.index(name[:-2])
        expected += [10.0 * i, 100.0 + i]
    np.testing.assert_array_equal(out[0], expected)


def test_selector_coco17_neck_is_mid_shoulders():
    X = _pose("coco17", conf=0.9)
    out = StablePoseSelector(layout="coco17").fit_transform(X)
    # coco17: l_shoulder is 5, r_shoulder is 6
    np.testing.assert_array_equal(out[0, :2], [55.0, 105.5])
    np.testing.assert_array_equal(out[0, 2:6], [60.0, 106.0, 50.0, 105.0])
    X[0, 6 * 3 + 2] = 0.0  # r_shoulder undetected -> no neck
    out = StablePoseSelector(layout="coco17").fit_transform(X)
    assert np.isnan(out[0, :4]).all() and not np.isnan(out[0, 4:]).any()


def test_selector_accepts_3d_dataframe_and_list_alike():
    flat = _pose("coco18", conf=1.0)
    expected = StablePoseSelector().fit_transform(flat)
    cube = flat.reshape(1, 18, 3)
    np.testing.assert_array_equal(StablePoseSelector().fit_transform(cube), expected)
    np.testing.assert_array_equal(StablePoseSelector().fit_transform(flat.tolist()), expected)
    df = pd.DataFrame(flat, columns=keypoint_columns("coco18", confidence=True))
    shuffled = df[df.columns[::-1]]
    selector = StablePoseSelector().fit(shuffled)
    np.testing.assert_array_equal(selector.transform(shuffled), expected)
    assert list(selector.get_feature_names_out()) == STABLE_NAMES


def test_selector_min_confidence_and_zero_confidence():
    X = _pose("coco18", conf=0.4)
    X[0, 1 * 3 + 2] = 0.9  # neck confident
    out = StablePoseSelector(min_confidence=0.5).fit_transform(X)
    assert not np.isnan(out[0, :2]).any() and np.isnan(out[0, 2:]).all()
    X[0, 1 * 3 + 2] = 0.0
    assert np.isnan(StablePoseSelector().fit_transform(X)[0, :2]).all()


def test_selector_width_errors_say_expected_and_got():
    with pytest.raises(ValueError, match="must have 36 columns .* or 54 columns .*got 40"):
        StablePoseSelector().fit(np.zeros((2, 40)))
    selector = StablePoseSelector().fit(np.zeros((2, 36)))
    with pytest.raises(ValueError, match="36 features"):
        selector.transform(np.zeros((2, 54)))
    with pytest.raises(ValueError, match="layout.*'coco18'"):
        StablePoseSelector(layout="mpii").fit(np.zeros((2, 36)))
    with pytest.raises(NotFittedError):
        StablePoseSelector().transform(np.zeros((2, 36)))


def test_selector_pandas_output():
    df = StablePoseSelector().set_output(transform="pandas").fit_transform(_pose("coco18"))
    assert list(df.columns) == STABLE_NAMES


def test_normalizer_hand_computed_pose():
    # neck (100, 50); keypoints span y from 40 to 240 -> n = 200
    pose = np.array([[100.0, 50.0, 80.0, 40.0, 120.0, 240.0, 110.0, 140.0, np.nan, np.nan]])
    out = PoseNormalizer().fit_transform(pose)
    expected = [[0.0, 0.0, -0.1, -0.05, 0.1, 0.95, 0.05, 0.45, np.nan, np.nan]]
    np.testing.assert_allclose(out, expected)


def test_normalizer_is_scale_and_translation_invariant():
    rng = np.random.RandomState(0)
    X = rng.uniform(0, 500, size=(20, 18))
    moved = X.copy()
    moved[:, 0::2] = 3 * X[:, 0::2] + 17
    moved[:, 1::2] = 3 * X[:, 1::2] - 5
    normalizer = PoseNormalizer().fit(X)
    np.testing.assert_allclose(normalizer.transform(X), normalizer.transform(moved))
    ys = normalizer.transform(X)[:, 1::2]
    np.testing.assert_allclose(ys.max(axis=1) - ys.min(axis=1), 1.0)


def test_normalizer_invalid_rows_raise_with_indices_or_become_nan():
    X = np.array(
        [
            [0.0, 0.0, 1.0, 2.0],  # fine
            [np.nan, 0.0, 1.0, 2.0],  # no neck
            [0.0, 5.0, 1.0, 5.0],  # height 0
            [0.0, 5.0, np.nan, np.nan],  # one keypoint only
        ]
    )
    with pytest.raises(ValueError, match=r"3 pose\(s\) cannot be normalized .* row\(s\) 1, 2, 3"):
        PoseNormalizer().fit(X).transform(X)
    with pytest.warns(InvalidPoseWarning, match=r"3 pose\(s\).*row\(s\) 1, 2, 3"):
        out = PoseNormalizer(on_invalid="nan").fit_transform(X)
    assert np.isfinite(out[0]).all() and np.isnan(out[1:]).all()


def test_normalizer_shape_errors():
    with pytest.raises(ValueError, match="even number of columns.*got 3"):
        PoseNormalizer().fit(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="neck_index=5 is out of range for 2 keypoints"):
        PoseNormalizer(neck_index=5).fit(np.zeros((2, 4)))


def test_normalizer_keeps_feature_names():
    df = pd.DataFrame(np.ones((1, 4)) * [0, 0, 1, 2], columns=STABLE_NAMES[:4])
    normalizer = PoseNormalizer().fit(df)
    assert list(normalizer.get_feature_names_out()) == STABLE_NAMES[:4]


def test_the_selector_reads_the_layout_it_was_fitted_on():
    coco18, body25 = _pose("coco18"), _pose("body25")
    selector = StablePoseSelector().fit(coco18)
    assert selector.layout_columns_ is layout_columns("coco18")
    expected = selector.transform(coco18)
    selector.set_params(layout="body25")  # not refitted: transform keeps what fit resolved
    np.testing.assert_array_equal(selector.transform(coco18), expected)
    assert selector.fit(body25).layout_columns_ is layout_columns("body25")  # a refit: the new one
    np.testing.assert_array_equal(
        selector.transform(body25), StablePoseSelector(layout="body25").fit_transform(body25)
    )


def test_selector_accepts_a_custom_layout():
    from skcross import STABLE_KEYPOINTS, KeypointLayout

    custom = KeypointLayout("stable-only", STABLE_KEYPOINTS[::-1])
    X = _pose("coco18")
    stable = StablePoseSelector().fit_transform(X)
    reordered = stable.reshape(1, 9, 2)[:, ::-1].reshape(1, 18)
    out = StablePoseSelector(layout=custom).fit_transform(reordered)
    np.testing.assert_array_equal(out, stable)
    headless = KeypointLayout("headless", ("r_shoulder", "l_shoulder"))
    with pytest.raises(
        ValueError, match=r"'headless' lacks the stable keypoints \['neck', 'r_hip'"
    ):
        StablePoseSelector(layout=headless).fit(np.zeros((1, 4)))


def _stable_only():
    from skcross import KeypointLayout

    return KeypointLayout("stable", STABLE_KEYPOINTS)


def _standing(scale=1.0):
    """Stable keypoints of an upright body (neck at y=0), ``scale`` px per unit."""
    body = {
        "neck": (0, 0), "r_shoulder": (-20, 2), "l_shoulder": (20, -2), "r_hip": (-12, 30),
        "l_hip": (12, 30), "r_knee": (-12, 55), "l_knee": (12, 55), "r_ankle": (-12, 80),
        "l_ankle": (12, 80),
    }  # fmt: skip
    return scale * np.array([body[kp] for kp in STABLE_KEYPOINTS], dtype=float).reshape(1, 18)


def test_near_zero_height_pose_is_not_usable():
    from skcross import usable_mask

    pose = _standing()
    pose[0, 1::2] = 10.0
    pose[0, -1] = 10.001  # 0.001 px tall, 40 px wide: would normalize to values of 1e4
    with pytest.raises(ValueError, match=r"1 flat \(max\(y\) - min\(y\) is 0 or under 1%"):
        PoseNormalizer().fit(pose).transform(pose)
    with pytest.warns(InvalidPoseWarning, match="1 flat"):
        assert np.isnan(PoseNormalizer(on_invalid="nan").fit_transform(pose)).all()
    assert not usable_mask(_stable_only(), pose)[0]
    pose[0, -1] = 11.0  # 1 px tall: 2.5 % of the width
    assert usable_mask(_stable_only(), pose)[0]
    assert np.isfinite(PoseNormalizer().fit_transform(pose)).all()


def test_unusable_reasons_are_why_transform_leaves_a_pose_out_fitted_or_not():
    from sklearn.utils._param_validation import InvalidParameterError

    poses = np.vstack([_standing(), _standing(), _standing(), _neck_and_level_shoulders()])
    poses[1, :2] = np.nan  # no neck
    poses[2, 1::2] = 10.0  # flat
    unfitted = PoseNormalizer(on_invalid="nan")
    reasons = unfitted.unusable_reasons(poses)
    assert reasons.tolist() == [0, 1, 3, 2] and not hasattr(unfitted, "n_features_in_")
    with pytest.warns(InvalidPoseWarning):
        out = unfitted.fit(poses).transform(poses)
    np.testing.assert_array_equal(np.isnan(out).all(axis=1), reasons > 0)
    np.testing.assert_array_equal(unfitted.unusable_reasons(poses), reasons)
    # the box scale reads the last column, the box height: 0 is no scale
    boxed = PoseNormalizer(scale="box").unusable_reasons(np.c_[_standing(), [0.0]])
    assert boxed.tolist() == [4]
    with pytest.raises(InvalidParameterError, match="scale"):
        PoseNormalizer(scale="height").unusable_reasons(poses)
    with pytest.raises(ValueError, match="x, y pairs"):
        PoseNormalizer().unusable_reasons(poses[:, :-1])


def _neck_and_level_shoulders():
    """A top-down COCO-17 pose with only its shoulders: the neck their
    midpoint, 0.04 px of y-range between them, 80 px apart."""
    pose = np.full((1, 18), np.nan)
    pose[0, :6] = [300.0, 100.0, 260.0, 99.98, 340.0, 100.02]
    return pose


def test_neck_and_two_shoulders_are_not_normalized():
    from skcross import usable_mask

    pose = _neck_and_level_shoulders()
    # the paper's scale is their 0.04 px y-range: x would reach +-1000
    with pytest.raises(ValueError, match="1 with fewer than 4 keypoints present -- at row"):
        PoseNormalizer().fit(pose).transform(pose)
    with pytest.warns(InvalidPoseWarning, match="1 with fewer than 4 keypoints"):
        out = PoseNormalizer(on_invalid="nan").fit_transform(pose)
    assert np.isnan(out).all()
    assert not usable_mask(_stable_only(), pose)[0]
    # one more keypoint (a hip) makes it usable, and normalized
    pose[0, 6:8] = [276.0, 210.0]
    assert usable_mask(_stable_only(), pose)[0]
    assert np.nanmax(np.abs(PoseNormalizer().fit_transform(pose))) < 1


def test_the_error_says_why_each_pose_is_unusable():
    poses = np.vstack([_standing()] * 5)
    poses[1, :2] = np.nan  # no neck
    poses[2, 6:] = np.nan  # neck and shoulders only
    poses[3, 1::2] = 10.0  # flat
    message = (
        r"3 pose\(s\) cannot be normalized -- 1 without a centre \(neck missing.*\); "
        r"1 with fewer than 4 keypoints present; 1 flat .* -- at row\(s\) 1, 2, 3\."
    )
    with pytest.raises(ValueError, match=message):
        PoseNormalizer().fit(poses).transform(poses)
    box = np.c_[poses, [200.0, 200.0, 200.0, 200.0, 0.0]]  # the last box has no height
    with pytest.raises(ValueError, match=r"; 1 without a scale .* at row\(s\) 1, 2, 3, 4\."):
        PoseNormalizer(scale="box").fit(box).transform(box)


def test_body_scale_keeps_the_size_when_ankles_are_missing():
    pose = _standing(scale=3.0)
    no_ankles = pose.copy()
    no_ankles[0, 14:] = np.nan
    body = PoseNormalizer(scale="body").fit(pose)
    # complete: the mean of the two shoulder-hip-knee-ankle chains
    chain = (np.hypot(8, 28) + np.hypot(8, 32)) / 2 + 25 + 25
    np.testing.assert_allclose(body.transform(pose)[0, 17], 3 * 80 / (3 * chain))
    full, partial = body.transform(pose), body.transform(no_ankles)
    np.testing.assert_allclose(partial[0, :14], full[0, :14], rtol=0.05)
    yrange = PoseNormalizer().fit(pose)
    # the paper's scale shrinks to neck-to-knee: the same body gets bigger
    assert yrange.transform(no_ankles)[0, 13] > 1.3 * yrange.transform(pose)[0, 13]


def test_center_falls_back_to_the_hips():
    pose = _standing(scale=2.0)
    pose[0, :2] = np.nan  # no neck
    with pytest.raises(ValueError, match="cannot be normalized"):
        PoseNormalizer().fit(pose).transform(pose)
    out = PoseNormalizer(center="neck_or_hips").fit(pose).transform(pose)
    assert np.isnan(out[0, :2]).all()  # the neck stays missing
    height = 2 * (80 - -2)  # y-range of the remaining keypoints
    neck_y = 2 * 30 - (0.818 - 0.506) / (0.818 - 0.039) * height  # hips at 0.506 H
    np.testing.assert_allclose(out[0, 7], (2 * 30 - neck_y) / height)  # r_hip y
    np.testing.assert_allclose(out[0, 6], -2 * 12 / height)  # r_hip x: mid-hip x is 0


def test_scale_and_center_need_the_stable_keypoints():
    with pytest.raises(ValueError, match=r"scale='body' needs the 9 stable keypoints"):
        PoseNormalizer(scale="body").fit(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"center='neck_or_hips' needs"):
        PoseNormalizer(center="neck_or_hips", neck_index=1).fit(np.zeros((2, 18)))
    with pytest.raises(ValueError, match="scale"):
        PoseNormalizer(scale="area").fit(np.zeros((2, 18)))


def test_box_scale_reads_the_detection_box():
    flat = _pose("coco18", conf=0.9)
    df = pd.DataFrame(flat, columns=keypoint_columns("coco18", confidence=True))
    df = df.assign(video="v", xtl=0.0, ytl=50.0, xbr=99.0, ybr=250.0)
    selector = StablePoseSelector(box=True).fit(df)
    stable = selector.transform(df)
    assert stable.shape == (1, 19) and stable[0, -1] == 200.0
    assert list(selector.get_feature_names_out()[-2:]) == ["l_ankle_y", "box_height"]
    normalizer = PoseNormalizer(scale="box").fit(stable)
    out = normalizer.transform(stable)
    plain = StablePoseSelector().fit_transform(df)
    np.testing.assert_allclose(out[0], (plain[0] - np.tile(plain[0, :2], 9)) / 200.0)
    assert normalizer.get_feature_names_out(selector.get_feature_names_out()).tolist() == (
        STABLE_NAMES
    )
    with pytest.raises(ValueError, match=r"box=True needs a DataFrame"):
        StablePoseSelector(box=True).fit(flat)
    with pytest.raises(ValueError, match=r"lacks the columns \['ybr'\]"):
        StablePoseSelector(box=True).fit(df.drop(columns="ybr"))
    with pytest.raises(ValueError, match="19 columns"):
        PoseNormalizer(scale="box").fit(plain)


@pytest.mark.parametrize("shape", [(2, 9, 3), (2, 27)])
def test_normalize_poses_wants_xy_pairs_and_says_so(shape):
    with pytest.raises(ValueError, match=r"x, y pairs.*got shape .*StablePoseSelector first"):
        normalize_poses(np.full(shape, np.nan))


def test_normalize_poses_takes_nested_lists():
    X_norm, invalid = normalize_poses([[10.0, 20.0, 10.0, 70.0]])
    assert X_norm.tolist() == [[0.0, 0.0, 0.0, 1.0]] and invalid.tolist() == [False]


def test_an_unusable_pose_warning_points_at_the_callers_line():
    # under scikit-learn's wrappers (set_output, Pipeline) no fixed stacklevel
    # reaches the user's call; the warning must not point inside a library
    from skcross import compile_pipeline, make_robust_pipeline
    from skcross.datasets import make_crossing_poses

    X, y, _ = make_crossing_poses(120, random_state=0)
    X[3] = np.nan  # nothing to go on
    pipe = make_robust_pipeline(hidden_layer_sizes=(8,), max_epochs=1, random_state=0)
    calls = [
        lambda: PoseNormalizer(on_invalid="nan").fit_transform(np.full((2, 18), np.nan)),
        lambda: pipe.fit(X, y),
        lambda: compile_pipeline(pipe).predict(X[:5]),
    ]
    for call in calls:
        with pytest.warns(InvalidPoseWarning) as record:
            call()
        assert {w.filename for w in record if w.category is InvalidPoseWarning} == {__file__}
