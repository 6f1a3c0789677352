"""The robustness report: accuracy by missing stable keypoints and joint group."""

import numpy as np
import pandas as pd
import pytest
from sklearn.linear_model import LogisticRegression

from skcross import get_layout
from skcross.metrics import (
    JOINT_GROUPS,
    missing_stable_keypoints,
    plot_robustness,
    robustness_report,
)
from skcross.model_selection import compare_models

from helpers import crossing_poses

COCO18 = get_layout("coco18")


def poses_missing(*keypoint_sets):
    """One complete COCO-18 pose (x, y, c) per entry, minus the named keypoints."""
    rows = []
    for names in keypoint_sets:
        pose = np.tile([100.0, 100.0, 0.9], (COCO18.n_keypoints, 1))
        pose[:, 1] += 20 * np.arange(COCO18.n_keypoints)  # tall enough to normalize
        for name in names:
            pose[COCO18.index(name), 2] = 0.0  # OpenPose's "not detected"
        rows.append(pose.ravel())
    return np.array(rows)


def test_missing_stable_keypoints_follows_the_selector_rule():
    X = poses_missing((), ("r_ankle",), ("l_hip", "l_knee"))
    X[0, 3 * COCO18.index("neck") + 2] = 0.2  # present, unless thresholded
    missing = missing_stable_keypoints(X)
    assert missing.columns[0] == "neck" and missing.shape == (3, 9)
    assert missing.sum(axis=1).tolist() == [0, 1, 2]
    assert missing_stable_keypoints(X, min_confidence=0.5).loc[0, "neck"]
    # COCO-17: the neck is missing when a shoulder is
    coco17 = get_layout("coco17")
    pose = np.tile([100.0, 100.0], (coco17.n_keypoints, 1))
    pose[:, 1] += 20 * np.arange(coco17.n_keypoints)
    pose[coco17.index("l_shoulder")] = np.nan
    missing = missing_stable_keypoints(pose.ravel()[None], layout="coco17")
    assert missing.loc[0, ["neck", "l_shoulder"]].all() and missing.sum(axis=1)[0] == 2


def test_report_counts_and_scores_every_bin():
    X = poses_missing(
        (),
        (),
        ("r_ankle",),
        ("r_knee", "r_ankle"),
        ("l_hip", "r_hip", "l_knee"),
        ("r_knee", "l_knee", "r_ankle", "l_ankle"),
        ("neck", "r_shoulder", "l_shoulder", "r_hip", "l_hip"),
    )
    y_true = ["C", "C", "NC", "NC", "LONG", "LONG", "C"]
    y_pred = ["C", "NC", "NC", "C", "LONG", "C", "C"]
    report = robustness_report(y_true, y_pred, X)
    assert report.columns.tolist() == ["breakdown", "bin", "n", "share", "accuracy"]
    by = report.set_index(["breakdown", "bin"])
    counts = by.loc["n_missing", "n"]
    assert counts.to_dict() == {"0": 2, "1": 1, "2": 1, "3": 1, "4+": 2}
    assert by.loc[("n_missing", "0"), "accuracy"] == 0.5
    assert by.loc[("n_missing", "2"), "accuracy"] == 0.0
    assert by.loc[("n_missing", "4+"), "accuracy"] == 0.5
    groups = by.loc["group"]
    assert groups.index.tolist() == list(JOINT_GROUPS)
    assert groups["n"].to_dict() == {
        "none": 2,
        "lower body": 4,
        "hips": 2,
        "upper body": 1,
        "one side": 2,  # the right ankle; the right knee and ankle
    }
    assert groups.loc["one side", "accuracy"] == 0.5
    assert by.loc[("n_missing", "1"), "share"] == pytest.approx(1 / 7)


def test_an_empty_bin_has_no_accuracy_and_mismatched_rows_are_an_error():
    X = poses_missing((), ())
    report = robustness_report(["C", "NC"], ["C", "NC"], X).set_index(["breakdown", "bin"])
    assert report.loc[("n_missing", "3"), "n"] == 0
    assert np.isnan(report.loc[("n_missing", "3"), "accuracy"])
    with pytest.raises(ValueError, match="one row per pose; got 3, 3 and 2 rows"):
        robustness_report(["C"] * 3, ["C"] * 3, X)


def test_plot_draws_one_bar_per_bin():
    X = poses_missing((), ("r_ankle",))
    report = robustness_report(["C", "NC"], ["C", "C"], X)
    ax = plot_robustness(report)
    heights = [patch.get_height() for patch in ax.patches]
    assert len(heights) == len(report)
    assert heights[:2] == [1.0, 0.0]  # 0 missing: right; 1 missing: wrong
    with pytest.raises(ValueError, match="needs the columns"):
        plot_robustness(pd.DataFrame({"bin": ["0"]}))


def test_comparison_result_reports_each_models_out_of_fold_predictions():
    X, y, groups = crossing_poses(n_pedestrians=12, poses_per_pedestrian=5)
    X = np.asarray(X, dtype=float).copy()
    X[::4, 3 * COCO18.index("r_ankle") + 2] = 0.0  # a quarter without a right ankle
    result = compare_models(
        {"linear": LogisticRegression(max_iter=200)}, X, y, groups=groups, cv=3, random_state=0
    )
    report = result.robustness_report("linear", X).set_index(["breakdown", "bin"])
    rows = result.predictions.sort_values("sample")
    expected = robustness_report(rows["y_true"], rows["y_pred"], X[rows["sample"]])
    np.testing.assert_array_equal(report["n"], expected["n"])
    assert report.loc[("n_missing", "1"), "n"] == len(X[::4])
    assert result.plot_robustness("linear", X).get_ylabel() == "accuracy"
