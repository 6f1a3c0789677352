"""FangFeatures: values against a per-pose reference, names, NaN, degenerate poses."""

import math
import warnings
from itertools import combinations

import numpy as np
import pandas as pd
import pytest
from sklearn.pipeline import make_pipeline

from skcross import STABLE_KEYPOINTS, FangFeatures, PoseNormalizer, StablePoseSelector
from skcross.estimators._fang import _CHUNK_ROWS


def _reference(pose):
    """Fang features of one pose, written out plainly (law of cosines, arccos)."""
    points = pose.reshape(-1, 2)
    pairs = list(combinations(range(len(points)), 2))
    dx = [points[b, 0] - points[a, 0] for a, b in pairs]
    dy = [points[b, 1] - points[a, 1] for a, b in pairs]
    dist = [math.hypot(u, v) for u, v in zip(dx, dy, strict=True)]
    direction = [math.atan2(v, u) for u, v in zip(dx, dy, strict=True)]
    angles = []
    for triad in combinations(range(len(points)), 3):
        for vertex in triad:
            p, q = (points[k] for k in triad if k != vertex)
            side_p = np.linalg.norm(p - points[vertex])
            side_q = np.linalg.norm(q - points[vertex])
            opposite = np.linalg.norm(p - q)
            cos = (side_p**2 + side_q**2 - opposite**2) / (2 * side_p * side_q)
            angles.append(math.acos(min(1.0, max(-1.0, cos))))
    return np.array(dx + dy + dist + direction + angles)


def _poses(n, seed=0):
    return np.random.RandomState(seed).uniform(-0.6, 0.6, size=(n, 18))


def test_matches_per_pose_reference_across_chunks():
    X = _poses(_CHUNK_ROWS + 37)  # spans a chunk boundary
    out = FangFeatures().fit(X).transform(X)
    assert out.shape == (len(X), 396)
    expected = np.array([_reference(pose) for pose in X])
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)


def test_feature_names_are_readable_and_match_columns():
    X = _poses(3)
    fang = FangFeatures().fit(X)
    names = fang.get_feature_names_out()
    assert len(names) == 396 == len(set(names))
    out = fang.transform(X)
    column = dict(zip(names, out.T, strict=True))
    neck, r_hip = X[:, 0:2], X[:, 6:8]
    np.testing.assert_allclose(column["dist_neck_r_hip"], np.linalg.norm(r_hip - neck, axis=1))
    np.testing.assert_allclose(column["dx_neck_r_hip"], r_hip[:, 0] - neck[:, 0])
    hip, knee, ankle = X[:, 6:8], X[:, 10:12], X[:, 14:16]
    u, v = hip - knee, ankle - knee
    knee_angle = np.arccos((u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1))
    np.testing.assert_allclose(column["angle_r_hip_r_knee_r_ankle_at_r_knee"], knee_angle)


def test_names_follow_the_pipeline_columns():
    rng = np.random.RandomState(1)
    raw = rng.uniform(10, 200, size=(5, 36))
    pipe = make_pipeline(StablePoseSelector(), PoseNormalizer(), FangFeatures()).fit(raw)
    names = pipe.get_feature_names_out()
    assert names[0] == "dx_neck_r_shoulder"
    assert "angle_l_hip_l_knee_l_ankle_at_l_knee" in names
    frame = pd.DataFrame(_poses(4)[:, :6], columns=["a_x", "a_y", "b_x", "b_y", "c_x", "c_y"])
    names = FangFeatures().fit(frame).get_feature_names_out()
    assert names.tolist()[-3:] == ["angle_a_b_c_at_a", "angle_a_b_c_at_b", "angle_a_b_c_at_c"]
    unnamed = FangFeatures().fit(_poses(2)[:, :8]).get_feature_names_out()
    assert unnamed[0] == "dx_kp0_kp1" and len(unnamed) == 4 * 6 + 3 * 4


def test_missing_keypoint_spoils_exactly_its_features():
    X = _poses(len(STABLE_KEYPOINTS))
    for k in range(len(STABLE_KEYPOINTS)):
        X[k, 2 * k : 2 * k + 2] = np.nan  # pose k misses keypoint k
    out = FangFeatures().fit(X).transform(X)
    for k in range(len(STABLE_KEYPOINTS)):
        pair_uses = [k in pair for pair in combinations(range(9), 2)] * 4
        triad_uses = [k in triad for triad in combinations(range(9), 3) for _ in range(3)]
        np.testing.assert_array_equal(np.isnan(out[k]), pair_uses + triad_uses)


def test_degenerate_triangles_have_defined_values_without_warnings():
    # a, b coincide; a, c, d on one line with c between a and d
    pose = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fang = FangFeatures().fit(pose)
        out = dict(zip(fang.get_feature_names_out(), fang.transform(pose)[0], strict=True))
    assert all(np.isfinite(list(out.values())))
    assert out["dist_kp0_kp1"] == 0 and out["angle_kp0_kp1"] == 0
    assert out["angle_kp0_kp1_kp2_at_kp0"] == 0  # zero-length side
    assert out["angle_kp0_kp2_kp3_at_kp2"] == pytest.approx(np.pi)  # straight
    assert out["angle_kp0_kp2_kp3_at_kp3"] == 0


def test_angles_ignore_scale_and_distances_follow_it():
    X = _poses(6)
    fang = FangFeatures().fit(X)
    small, large = fang.transform(X), fang.transform(3 * X)
    np.testing.assert_allclose(large[:, 108:], small[:, 108:], atol=1e-12)
    np.testing.assert_allclose(large[:, :108], 3 * small[:, :108])


@pytest.mark.parametrize("width", [2, 3, 17])
def test_rejects_widths_without_keypoint_pairs(width):
    with pytest.raises(ValueError, match=f"got {width} columns"):
        FangFeatures().fit(np.zeros((3, width)))


def test_rejects_a_different_width_after_fit():
    fang = FangFeatures().fit(_poses(3))
    with pytest.raises(ValueError, match="features"):
        fang.transform(_poses(3)[:, :16])


def test_named_columns_that_are_not_pairs_get_neutral_names():
    from skcross import keypoint_columns

    cols = keypoint_columns("coco18", keypoints=STABLE_KEYPOINTS)
    df = pd.DataFrame(np.random.RandomState(0).rand(4, 18), columns=cols)
    assert FangFeatures().fit(df).get_feature_names_out()[0] == "dx_neck_r_shoulder"
    reversed_names = FangFeatures().fit(df[df.columns[::-1]]).get_feature_names_out()
    assert reversed_names[0] == "dx_kp0_kp1"
    unnamed = FangFeatures().fit(df.to_numpy()).get_feature_names_out()
    assert unnamed[0] == "dx_neck_r_shoulder"  # unnamed 18 columns: the selector's order


def test_rejects_raw_poses_with_confidences():
    from skcross import keypoint_columns

    raw = np.random.RandomState(0).uniform(0, 1, (3, 54))  # COCO-18 x, y, c
    with pytest.raises(ValueError, match=r"54 columns look like raw 'coco18' poses"):
        FangFeatures().fit(raw)
    frame = pd.DataFrame(raw[:, :27], columns=keypoint_columns("coco18", confidence=True)[:27])
    with pytest.raises(ValueError, match="confidence columns"):
        FangFeatures().fit(frame)
    assert FangFeatures().fit(raw[:, :36]).n_features_in_ == 36  # x, y pairs are fine
