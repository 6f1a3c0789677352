"""Turn any accepted pose input into a ``(n, k, 2)`` coordinate array.

Accepted input, everywhere in skcross:

- a 2-D array ``(n, K*2)`` laid out ``x0, y0, x1, y1, ...`` or ``(n, K*3)``
  with a confidence after each pair, ``K`` being the layout's keypoint count;
- a 3-D array ``(n, K, 2)`` or ``(n, K, 3)``;
- a pandas DataFrame whose columns are named ``<keypoint>_x``,
  ``<keypoint>_y`` and optionally ``<keypoint>_c`` (any order, extra keypoint
  columns are ignored).

A keypoint is missing when a coordinate is NaN, when its confidence is 0 (how
OpenPose marks an undetected keypoint), or when its confidence is below
``min_confidence``; missing keypoints come out as NaN coordinates.
"""

import numpy as np

from ._layouts import get_layout

__all__ = ["flatten_pose_array", "keypoint_xy", "uses_keypoint_names"]


def flatten_pose_array(X):
    """Reshape a 3-D ``(n, K, 2|3)`` array to 2-D ``(n, K*2|K*3)``.

    Anything that is not a 3-D array (DataFrames, lists, 2-D arrays) is
    returned unchanged, so that scikit-learn's validation sees it as is.
    """
    if hasattr(X, "iloc") or np.ndim(X) != 3:
        return X
    arr = np.asarray(X)
    if arr.shape[2] not in (2, 3):
        raise ValueError(
            "A 3-D pose array must have shape (n_samples, n_keypoints, 2) or "
            f"(n_samples, n_keypoints, 3); got shape {arr.shape}."
        )
    return arr.reshape(arr.shape[0], -1)


def uses_keypoint_names(feature_names, layout):
    """Whether ``feature_names`` name keypoints of ``layout`` (``<kp>_x`` ...)."""
    if feature_names is None:
        return False
    wanted = {f"{kp}_{axis}" for kp in get_layout(layout).keypoints for axis in "xy"}
    return any(name in wanted for name in feature_names)


def keypoint_xy(X, layout, keypoints=None, *, feature_names=None, min_confidence=None):
    """Coordinates of ``keypoints`` from validated 2-D pose data.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_columns)
        Validated float data (after :func:`flatten_pose_array` and
        scikit-learn validation).
    layout : str or KeypointLayout
        Layout of the positional columns.
    keypoints : sequence of str, optional
        Keypoints to return, in this order; default all of the layout.
    feature_names : array of str, optional
        Column names; when they name keypoints (``<kp>_x``, ``<kp>_y``,
        ``<kp>_c``) columns are taken by name, otherwise by position.
    min_confidence : float, optional
        Confidences below this turn the keypoint into NaN.

    Returns
    -------
    xy : ndarray of shape (n_samples, n_keypoints, 2)
        float64 coordinates, NaN where a keypoint is missing.
    """
    layout = get_layout(layout)
    keypoints = layout.keypoints if keypoints is None else tuple(keypoints)
    if uses_keypoint_names(feature_names, layout):
        xy, conf = _by_name(X, layout, keypoints, list(feature_names))
    else:
        xy, conf = _by_position(X, layout, keypoints)
    xy = np.array(xy, dtype=np.float64, copy=True)
    if conf is not None:
        missing = conf <= 0
        if min_confidence is not None:
            missing |= conf < min_confidence
        missing |= np.isnan(conf)
        xy[missing] = np.nan
    return xy


def _by_position(X, layout, keypoints):
    n_kp = layout.n_keypoints
    width = X.shape[1]
    if width not in layout.widths():
        raise ValueError(
            f"Pose data for layout {layout.name!r} ({n_kp} keypoints) must have "
            f"{2 * n_kp} columns (x, y per keypoint) or {3 * n_kp} columns "
            f"(x, y, confidence per keypoint); got {width} columns "
            f"(n_features = {width})."
        )
    channels = width // n_kp
    cube = X.reshape(X.shape[0], n_kp, channels)
    idx = [layout.index(kp) for kp in keypoints]
    conf = cube[:, idx, 2] if channels == 3 else None
    return cube[:, idx, :2], conf


def _by_name(X, layout, keypoints, names):
    position = {name: i for i, name in enumerate(names)}
    needed = [f"{kp}_{axis}" for kp in keypoints for axis in "xy"]
    absent = [name for name in needed if name not in position]
    if absent:
        raise ValueError(
            f"Pose DataFrame for layout {layout.name!r} lacks the columns "
            f"{absent}; it needs '<keypoint>_x' and '<keypoint>_y' for "
            f"{list(keypoints)}."
        )
    cols = [position[name] for name in needed]
    xy = X[:, cols].reshape(X.shape[0], len(keypoints), 2)
    conf_names = [f"{kp}_c" for kp in keypoints]
    present = [name in position for name in conf_names]
    if not any(present):
        return xy, None
    conf = np.full((X.shape[0], len(keypoints)), np.inf)
    for j, (name, here) in enumerate(zip(conf_names, present, strict=True)):
        if here:
            conf[:, j] = X[:, position[name]]
    return xy, conf
