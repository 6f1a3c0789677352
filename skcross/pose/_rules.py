"""The pose rules, written once.

Every backend -- the estimators (:class:`StablePoseSelector`,
:class:`PoseNormalizer`), the numpy predictor (:func:`compile_pipeline`, batch
and one-pose paths) and the ONNX graph (:func:`export_onnx`) -- takes from
here:

- **which keypoints** make the 9 stable ones and where each comes from:
  :meth:`KeypointLayout.stable_sources` (COCO-17's neck is the mid-shoulder);
  :func:`gathered_keypoints` and :func:`source_positions` lay them out;
- **when a keypoint is missing**: its coordinate is NaN, or its confidence is
  0 or below (how OpenPose marks an undetected keypoint), NaN, or below
  ``min_confidence`` (:func:`presence_threshold`, :func:`missing_mask`);
- **the midpoint** of two source keypoints (:func:`stable_xy`): NaN when
  either is missing;
- **normalization** (:func:`pose_height`, :func:`normalize_xy`): centre at
  the neck, divide by ``max(y) - min(y)`` over the present keypoints; a pose
  is *not normalizable* when its neck is missing or its height is not a
  positive finite number;
- **imputation** (:func:`impute`): missing values, and every value of a pose
  that is not normalizable, take the fitted fill value of their column.

The one-pose path of :class:`CompiledPipeline` repeats these rules with
Python floats for speed; it reads its constants from here and is held to the
batch path by the shared edge-case table of the tests (``tests/pose_cases.py``).
"""

import numpy as np

from ._layouts import get_layout

__all__ = [
    "gathered_keypoints",
    "impute",
    "is_normalizable",
    "missing_mask",
    "normalize_xy",
    "pose_height",
    "presence_threshold",
    "source_positions",
    "stable_xy",
]


def presence_threshold(min_confidence):
    """``(strict, threshold)``: a keypoint is present when its confidence
    ``c > 0`` (``strict``) or ``c >= threshold``.

    Missing means "confidence <= 0, below ``min_confidence``, or NaN"; one
    comparison decides it (NaN compares False): ``c > 0`` when
    ``min_confidence`` is None or <= 0, else ``c >= min_confidence`` (which
    implies ``c > 0``).
    """
    if min_confidence is None or min_confidence <= 0:
        return True, 0.0
    return False, float(min_confidence)


def missing_mask(confidence, min_confidence=None):
    """Where a keypoint is missing by its confidence.

    Parameters
    ----------
    confidence : array-like of float
        Confidences (any shape); NaN counts as missing.
    min_confidence : float or None, default=None
        Confidences below this are missing too.

    Returns
    -------
    missing : ndarray of bool
        Same shape as ``confidence``.
    """
    confidence = np.asarray(confidence, dtype=np.float64)
    strict, threshold = presence_threshold(min_confidence)
    with np.errstate(invalid="ignore"):
        present = confidence > 0 if strict else confidence >= threshold
    return ~present


def gathered_keypoints(layout):
    """Layout keypoints that the 9 stable keypoints are made from, in order.

    ``("neck", "r_shoulder", ...)`` for COCO-18; COCO-17 starts with the two
    shoulders its neck is the midpoint of.
    """
    names = []
    for _, sources in get_layout(layout).stable_sources():
        names += [name for name in sources if name not in names]
    return tuple(names)


def source_positions(layout):
    """For each stable keypoint, the positions of its sources in :func:`gathered_keypoints`."""
    gathered = gathered_keypoints(layout)
    return tuple(
        tuple(gathered.index(name) for name in sources)
        for _, sources in get_layout(layout).stable_sources()
    )


def stable_xy(gathered_xy, positions):
    """The 9 stable keypoints from the gathered ones.

    Parameters
    ----------
    gathered_xy : ndarray of shape (n, n_gathered, 2)
        Coordinates of :func:`gathered_keypoints`, NaN where missing.
    positions : tuple of tuple of int
        :func:`source_positions`.

    Returns
    -------
    xy : ndarray of shape (n, 9, 2)
        A keypoint with two sources is their midpoint, NaN if either is.
    """
    if all(len(p) == 1 for p in positions) and [p[0] for p in positions] == list(
        range(gathered_xy.shape[1])
    ):
        return gathered_xy
    columns = []
    for p in positions:
        if len(p) == 1:
            columns.append(gathered_xy[:, p[0]])
        else:
            a, b = p
            columns.append(0.5 * (gathered_xy[:, a] + gathered_xy[:, b]))
    return np.stack(columns, axis=1)


def pose_height(ys):
    """``max(y) - min(y)`` over the present (non-NaN) ``ys`` of each row.

    ``-inf`` for a row without any y (never NaN, never a warning).
    """
    y_max = np.fmax.reduce(ys, axis=1, initial=-np.inf)
    y_min = np.fmin.reduce(ys, axis=1, initial=np.inf)
    return y_max - y_min


def is_normalizable(neck, height):
    """A pose can be normalized when its neck is present and its height is
    a positive finite number."""
    return ~np.isnan(neck).any(axis=1) & (height > 0) & (height < np.inf)


def normalize_xy(xy, neck_index=0):
    """Centre poses at the neck and divide x and y by the pose height.

    Parameters
    ----------
    xy : ndarray of shape (n, k, 2)
        Coordinates, NaN where a keypoint is missing.
    neck_index : int, default=0
        Position of the neck among the ``k`` keypoints.

    Returns
    -------
    xy_norm : ndarray of shape (n, k, 2)
        Normalized coordinates; rows that cannot be normalized are all NaN.
    valid : ndarray of bool of shape (n,)
        Rows that could be normalized (:func:`is_normalizable`).
    """
    neck = xy[:, neck_index, :]
    height = pose_height(xy[:, :, 1])
    valid = is_normalizable(neck, height)
    safe_height = np.where(valid, height, 1.0)
    out = xy - neck[:, None, :]
    out /= safe_height[:, None, None]
    out[~valid] = np.nan
    return out, valid


def impute(features, fill_values):
    """Replace NaN ``features`` by the ``fill_values`` of their column."""
    missing = np.isnan(features)
    if not missing.any():
        return features
    return np.where(missing, fill_values, features)
