"""Accuracy by what the pose estimator missed: the robustness report."""

import numpy as np
import pandas as pd
from sklearn.utils import column_or_1d

from .._docstrings import fill_doc
from ..pose._layouts import STABLE_KEYPOINTS
from ..pose._selection import StablePoseSelector
from ._tte_plots import _new_axes

__all__ = ["JOINT_GROUPS", "missing_stable_keypoints", "plot_robustness", "robustness_report"]

#: The rows of the report's ``"n_missing"`` breakdown: stable keypoints missing.
MISSING_BINS = ("0", "1", "2", "3", "4+")

_SIDE = {name: name[:2] for name in STABLE_KEYPOINTS if name[:2] in ("r_", "l_")}

#: Joint groups of the report's ``"group"`` breakdown (a pose can be in several).
JOINT_GROUPS = {
    "none": "all nine stable keypoints present",
    "lower body": "a knee or an ankle missing",
    "hips": "a hip missing",
    "upper body": "the neck or a shoulder missing",
    "one side": "keypoints missing on one side only (all r_ or all l_)",
}


@fill_doc
def missing_stable_keypoints(X, *, layout="coco18", min_confidence=None):
    """Which of the 9 stable keypoints each raw pose is missing.

    The rule is :class:`StablePoseSelector`'s: a keypoint is missing when its
    coordinates are NaN, its confidence is 0 or under ``min_confidence``
    (COCO-17's neck: when a shoulder is).

    Parameters
    ----------
    X : array-like or DataFrame
        Raw poses of ``layout``, as a pipeline's ``predict`` takes them.
    %(layout_min_confidence)s

    Returns
    -------
    missing : DataFrame of bool of shape (n_poses, 9)
        One column per stable keypoint, in ``STABLE_KEYPOINTS`` order.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.metrics import missing_stable_keypoints
    >>> pose = np.arange(36, dtype=float)[None]  # COCO-18, x and y only
    >>> pose[0, 20:22] = np.nan  # keypoint 10: the right ankle
    >>> missing_stable_keypoints(pose).sum(axis=1).tolist()
    [1]
    """
    selector = StablePoseSelector(layout=layout, min_confidence=min_confidence)
    xy = selector.fit_transform(X).reshape(-1, len(STABLE_KEYPOINTS), 2)
    return pd.DataFrame(np.isnan(xy).any(axis=2), columns=list(STABLE_KEYPOINTS))


def robustness_report(y_true, y_pred, X, *, layout="coco18", min_confidence=None):
    """Accuracy by number of missing stable keypoints and by missing joint group.

    Give held-out predictions -- out-of-fold by pedestrian, e.g. from
    :func:`~sklearn.model_selection.cross_val_predict` with
    :class:`~sklearn.model_selection.StratifiedGroupKFold`, or
    :meth:`ComparisonResult.robustness_report
    <skcross.model_selection.ComparisonResult.robustness_report>` -- so the
    figures say how a model does on pedestrians it has not seen.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_poses,)
        True and predicted states.
    X : array-like or DataFrame
        The raw poses the predictions were made on (see
        :func:`missing_stable_keypoints`).
    layout : str, default="coco18"
        Keypoint layout of ``X``.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing (as in the model).

    Returns
    -------
    report : DataFrame
        Tidy, one row per bin: ``breakdown`` (``"n_missing"``: stable
        keypoints missing, ``"0"``, ``"1"``, ``"2"``, ``"3"``, ``"4+"``;
        ``"group"``: the joint groups of :data:`JOINT_GROUPS`, which overlap),
        ``bin``, ``n`` (poses in it), ``share`` (of all poses) and
        ``accuracy`` (NaN for an empty bin).

    See Also
    --------
    plot_robustness : The report as bars.

    Examples
    --------
    >>> from sklearn.model_selection import StratifiedGroupKFold, cross_val_predict
    >>> from skcross import make_robust_pipeline
    >>> from skcross.datasets import make_crossing_poses
    >>> from skcross.metrics import robustness_report
    >>> X, y, groups = make_crossing_poses(300, estimator="topdown", layout="coco17",
    ...                                    random_state=0)
    >>> pipe = make_robust_pipeline("coco17", hidden_layer_sizes=(16,), max_epochs=3,
    ...                             random_state=0)
    >>> y_pred = cross_val_predict(pipe, X, y, groups=groups, cv=StratifiedGroupKFold(3))
    >>> report = robustness_report(y, y_pred, X, layout="coco17")
    >>> report.columns.tolist()
    ['breakdown', 'bin', 'n', 'share', 'accuracy']
    >>> int(report.loc[report["breakdown"] == "n_missing", "n"].sum())
    300
    """
    y_true = column_or_1d(np.asarray(y_true, dtype=object))
    y_pred = column_or_1d(np.asarray(y_pred, dtype=object))
    missing = missing_stable_keypoints(X, layout=layout, min_confidence=min_confidence)
    if not len(y_true) == len(y_pred) == len(missing):
        raise ValueError(
            f"y_true, y_pred and X must have one row per pose; got {len(y_true)}, "
            f"{len(y_pred)} and {len(missing)} rows."
        )
    correct = y_true == y_pred
    count = missing.sum(axis=1).to_numpy()
    bins = {"n_missing": {}, "group": {}}
    for label in MISSING_BINS:
        bins["n_missing"][label] = count >= 4 if label == "4+" else count == int(label)
    for group, mask in _joint_groups(missing).items():
        bins["group"][group] = mask
    rows = []
    for breakdown, masks in bins.items():
        for label, mask in masks.items():
            n = int(mask.sum())
            rows.append(
                {
                    "breakdown": breakdown,
                    "bin": label,
                    "n": n,
                    "share": n / len(mask) if len(mask) else np.nan,
                    "accuracy": float(correct[mask].mean()) if n else np.nan,
                }
            )
    return pd.DataFrame(rows)


def _joint_groups(missing):
    """Boolean masks per joint group of :data:`JOINT_GROUPS`."""
    m = missing.to_numpy()
    col = {name: i for i, name in enumerate(missing.columns)}

    def any_of(*names):
        return m[:, [col[n] for n in names]].any(axis=1)

    sided = [name for name in missing.columns if name in _SIDE]
    right = m[:, [col[n] for n in sided if _SIDE[n] == "r_"]].any(axis=1)
    left = m[:, [col[n] for n in sided if _SIDE[n] == "l_"]].any(axis=1)
    return {
        "none": ~m.any(axis=1),
        "lower body": any_of("r_knee", "l_knee", "r_ankle", "l_ankle"),
        "hips": any_of("r_hip", "l_hip"),
        "upper body": any_of("neck", "r_shoulder", "l_shoulder"),
        "one side": (right ^ left) & ~m[:, col["neck"]],
    }


@fill_doc
def plot_robustness(report, *, ax=None, title=None):
    """Plot a :func:`robustness_report` as bars: accuracy per bin, with its pose count.

    Parameters
    ----------
    report : DataFrame
        As returned by :func:`robustness_report`.
    %(ax)s
    title : str, optional
        Axes title.

    %(returns_ax)s

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.metrics import plot_robustness, robustness_report
    >>> X = np.tile(np.arange(36, dtype=float), (4, 1))
    >>> X[2:, 20:22] = np.nan  # two poses without a right ankle
    >>> report = robustness_report(["C", "C", "NC", "NC"], ["C", "C", "C", "NC"], X)
    >>> plot_robustness(report).get_ylabel()
    'accuracy'
    """
    expected = {"breakdown", "bin", "n", "accuracy"}
    if not expected <= set(report.columns):
        raise ValueError(
            f"report needs the columns {sorted(expected)} of robustness_report; "
            f"got {list(report.columns)}."
        )
    ax = _new_axes(ax, (8.0, 3.6))
    positions, labels, colors, accuracy, start = [], [], [], [], 0
    for i, (_, part) in enumerate(report.groupby("breakdown", sort=False)):
        positions += list(range(start, start + len(part)))
        labels += [f"{b}\n(n={n})" for b, n in zip(part["bin"], part["n"], strict=True)]
        colors += [f"C{i}"] * len(part)
        accuracy += part["accuracy"].fillna(0).tolist()  # an empty bin: no bar
        start += len(part) + 1  # a gap between the breakdowns
    ax.bar(positions, accuracy, color=colors)
    ax.set_xticks(positions, labels, fontsize="x-small")
    ax.set_ylim(0, 1)
    ax.set_ylabel("accuracy")
    ax.set_xlabel("stable keypoints missing  |  joint group missing")
    ax.set_title(title or "Accuracy by missing keypoints")
    return ax
