"""The pose rules, written once.

Every backend -- the estimators (:class:`StablePoseSelector`,
:class:`PoseNormalizer`), the numpy predictor (:func:`compile_pipeline`, batch
and one-pose paths) and the ONNX graph (:func:`export_onnx`) -- takes from
here:

- **which keypoints** make the 9 stable ones and where each comes from:
  :meth:`KeypointLayout.stable_sources` (COCO-17's neck is the mid-shoulder),
  laid out once per layout by :func:`~skcross.pose._layouts.layout_columns`;
- **when a keypoint is missing**: its coordinate is NaN, or its confidence is
  0 or below (how OpenPose marks an undetected keypoint), NaN, or below
  ``min_confidence`` (:func:`presence_threshold`, :func:`missing_mask`), or,
  when it has no confidence, it lies at exactly ``(0, 0)``: OpenPose, MMPose
  and PIE's crops write ``(0, 0)`` for "not found", and without a confidence
  nothing says otherwise (:func:`missing_keypoints`);
- **the midpoint** of two source keypoints (:func:`stable_xy`): NaN when
  either is missing;
- **normalization** (:func:`normalize_xy`): centre at the neck (or, with
  ``center="neck_or_hips"``, at a neck estimated from the hips), divide by
  the scale: the paper's ``max(y) - min(y)`` over the present keypoints
  (``"yrange"``) or the body height estimated from the segments present
  (``"body"``, :func:`body_scale`) or the box height (``"box"``);
- **usable** poses (:func:`unusable_reason`), the only ones normalized: the
  centre is present, at least :data:`MIN_STABLE_KEYPOINTS` keypoints are
  present, the pose is not flat (``max(y) - min(y)`` above 0 and at least
  :data:`MIN_HEIGHT_RATIO` of ``max(x) - min(x)``) and the scale is a
  positive finite number. Any other pose has too little to go on (dividing
  a neck and two shoulders by their 1 px y-range gives values of 1000): it
  is never trained on as a pose and gets no answer of its own, so
  :func:`normalize_xy` returns it all NaN, with the first rule it breaks
  (:data:`UNUSABLE_REASONS`);
- **imputation** (:func:`impute`): missing values, and every value of a pose
  that is not usable, take the fitted fill value of their column.

The one-pose path of :class:`CompiledPipeline` repeats these rules with
Python floats for speed; it reads its constants from here and is held to the
batch path by the shared edge-case table of the tests (``tests/helpers/pose_cases.py``).
"""

import numpy as np

__all__ = [
    "ANKLE_HEIGHT",
    "BODY_SEGMENTS",
    "BOX_COLUMNS",
    "CENTERS",
    "HIPS",
    "HIP_HEIGHT",
    "KNEE_HEIGHT",
    "MIN_HEIGHT_RATIO",
    "MIN_STABLE_KEYPOINTS",
    "NECK_TO_ANKLE",
    "SCALES",
    "SHOULDER_HEIGHT",
    "TORSO_OFFSET",
    "UNUSABLE_REASONS",
    "body_scale",
    "impute",
    "missing_keypoints",
    "missing_mask",
    "normalize_xy",
    "pose_height",
    "presence_threshold",
    "stable_xy",
    "unusable_reason",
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


def missing_keypoints(xy, confidence=None, min_confidence=None):
    """Where a keypoint is missing: the missing-keypoint rule, written once.

    A keypoint is missing when its confidence says so (:func:`missing_mask`),
    or when it has no confidence and lies at exactly ``(0, 0)``, how OpenPose
    and MMPose write a keypoint they did not find. A keypoint with a
    confidence above the threshold at ``(0, 0)`` is present: its confidence
    says otherwise. (A NaN coordinate is missing anyway: it stays NaN.)

    Parameters
    ----------
    xy : ndarray of shape (..., k, 2)
        Coordinates.
    confidence : ndarray of shape (..., k) or None, default=None
        Confidences; None when the poses have none, ``+inf`` for a keypoint
        without one (a pose table lacking its ``<kp>_c`` column).
    min_confidence : float or None, default=None
        Confidences below this are missing too.

    Returns
    -------
    missing : ndarray of bool of shape (..., k)

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.pose._rules import missing_keypoints
    >>> xy = np.array([[[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]]])
    >>> missing_keypoints(xy).tolist()
    [[True, False, True]]
    >>> missing_keypoints(xy, np.array([[0.9, 0.0, np.inf]])).tolist()
    [[False, True, True]]
    """
    xy = np.asarray(xy, dtype=np.float64)
    at_origin = (xy[..., 0] == 0) & (xy[..., 1] == 0)
    if confidence is None:
        return at_origin
    confidence = np.asarray(confidence, dtype=np.float64)
    return missing_mask(confidence, min_confidence) | (at_origin & (confidence == np.inf))


def stable_xy(gathered_xy, positions):
    """The 9 stable keypoints from the gathered ones.

    Parameters
    ----------
    gathered_xy : ndarray of shape (n, n_gathered, 2)
        Coordinates of the gathered keypoints
        (:attr:`~skcross.pose._layouts.LayoutColumns.gathered`), NaN where missing.
    positions : tuple of tuple of int
        :attr:`~skcross.pose._layouts.LayoutColumns.sources`.

    Returns
    -------
    xy : ndarray of shape (n, 9, 2)
        A keypoint with two sources is their midpoint, NaN if either is.
    """
    columns = []
    for p in positions:
        if len(p) == 1:
            columns.append(gathered_xy[:, p[0]])
        else:
            a, b = p
            columns.append(0.5 * (gathered_xy[:, a] + gathered_xy[:, b]))
    return np.stack(columns, axis=1)


#: Scales a pose can be divided by (:class:`PoseNormalizer`'s ``scale``).
SCALES = ("yrange", "body", "box")
#: The box columns the "box" scale reads (its height is ``ybr - ytl``).
BOX_COLUMNS = ("ytl", "ybr")
#: Where a pose can be centred (:class:`PoseNormalizer`'s ``center``).
CENTERS = ("neck", "neck_or_hips")

#: A pose flatter than this (``max(y) - min(y)`` below this fraction of
#: ``max(x) - min(x)``) is not usable: dividing by its height blows its
#: coordinates up (a 0.001 px tall pose gave normalized values of 1e5).
MIN_HEIGHT_RATIO = 0.01
#: A pose is usable only when at least this many of its keypoints are present
#: (all of them, for a pose of fewer keypoints): a neck and two shoulders
#: alone say nothing of the gait, and their y-range, the paper's scale, can
#: be a pixel.
MIN_STABLE_KEYPOINTS = 4
#: Why a pose is not usable, in the order the rules are checked:
#: :func:`unusable_reason` gives the 1-based position of the first one broken.
UNUSABLE_REASONS = (
    "without a centre (neck missing; with center='neck_or_hips', a hip too)",
    f"with fewer than {MIN_STABLE_KEYPOINTS} keypoints present",
    f"flat (max(y) - min(y) is 0 or under {MIN_HEIGHT_RATIO:.0%} of max(x) - min(x))",
    "without a scale (0, negative or undefined)",
)

# Keypoint heights as fractions of stature H where pose estimators mark them:
# shoulders 0.818 H and ankles 0.039 H (Drillis, Contini & Bluestein (1964),
# "Body segment parameters", Artificial Limbs 8:44-66, as tabulated in D. A.
# Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., 2009,
# Fig. 4.1), hips 0.506 H and knees 0.270 H: the standing heights with which
# the synthetic generator's walking and standing poses reproduce the medians
# of real OpenPose poses (PIE set 05: hips 0.413 and knees 0.713 of the
# neck-to-ankle span below the neck), lower than Drillis & Contini's hip
# joint (0.530 H) and knee (0.285 H). The generator's skeleton
# (skcross.datasets._simulator._skeleton) builds its legs from these.
SHOULDER_HEIGHT, HIP_HEIGHT, KNEE_HEIGHT, ANKLE_HEIGHT = 0.818, 0.506, 0.270, 0.039
#: (keypoint, keypoint, length / H) of the body segments the "body" scale
#: reads, by position among the 9 stable keypoints: shoulder-hip, hip-knee,
#: knee-ankle, right then left.
BODY_SEGMENTS = (
    (1, 3, SHOULDER_HEIGHT - HIP_HEIGHT),
    (2, 4, SHOULDER_HEIGHT - HIP_HEIGHT),
    (3, 5, HIP_HEIGHT - KNEE_HEIGHT),
    (4, 6, HIP_HEIGHT - KNEE_HEIGHT),
    (5, 7, KNEE_HEIGHT - ANKLE_HEIGHT),
    (6, 8, KNEE_HEIGHT - ANKLE_HEIGHT),
)
#: The neck-to-ankle span as a fraction of H: the paper's y-range of a
#: complete upright pose, which the "body" scale estimates.
NECK_TO_ANKLE = SHOULDER_HEIGHT - ANKLE_HEIGHT
#: Neck above mid-hip, as a fraction of the neck-to-ankle span ("neck_or_hips").
TORSO_OFFSET = (SHOULDER_HEIGHT - HIP_HEIGHT) / NECK_TO_ANKLE
#: Positions of the hips among the 9 stable keypoints.
HIPS = (3, 4)


def _range(values):
    """``max - min`` over the present (non-NaN) values of each row; -inf if none."""
    return np.fmax.reduce(values, axis=1, initial=-np.inf) - np.fmin.reduce(
        values, axis=1, initial=np.inf
    )


def pose_height(ys):
    """``max(y) - min(y)`` over the present (non-NaN) ``ys`` of each row.

    ``-inf`` for a row without any y (never NaN, never a warning).
    """
    return _range(ys)


def body_scale(xy):
    """The "body" scale: the neck-to-ankle span estimated from the segments present.

    Each present segment of :data:`BODY_SEGMENTS` (both ends present) of
    length ``L`` and stature fraction ``r`` says ``H = L / r``; the estimate
    is ``NECK_TO_ANKLE * sum(L) / sum(r)`` (so a complete upright pose gets
    the mean of its two shoulder-hip-knee-ankle chains). NaN without any
    segment. Summed in :data:`BODY_SEGMENTS` order (the one-pose path and the
    ONNX graph add in the same order, for the same bits).
    """
    total = np.zeros(len(xy))
    ratios = np.zeros(len(xy))
    for a, b, ratio in BODY_SEGMENTS:
        d = xy[:, a] - xy[:, b]
        length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        here = ~np.isnan(length)
        total += np.where(here, length, 0.0)
        ratios += np.where(here, ratio, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ratios > 0, total / ratios, np.nan) * NECK_TO_ANKLE


def unusable_reason(xy, center, scale):
    """Why each pose is not usable: the rule of :mod:`skcross.pose._rules`.

    Parameters
    ----------
    xy : ndarray of shape (n, k, 2)
        Coordinates, NaN where a keypoint is missing.
    center : ndarray of shape (n, 2)
        The centre each pose would be moved to.
    scale : ndarray of shape (n,)
        What each pose would be divided by.

    Returns
    -------
    reason : ndarray of int8 of shape (n,)
        0 for a usable pose, else the 1-based position in
        :data:`UNUSABLE_REASONS` of the first rule it breaks: no centre, fewer
        than ``min(MIN_STABLE_KEYPOINTS, k)`` keypoints with both coordinates
        present, flat (``max(y) - min(y)`` not above 0 or under
        :data:`MIN_HEIGHT_RATIO` of ``max(x) - min(x)``, over the present
        values), a scale that is not a positive finite number.
    """
    height, width = _range(xy[:, :, 1]), _range(xy[:, :, 0])
    n_present = (~np.isnan(xy).any(axis=2)).sum(axis=1)
    rules = (
        ~np.isnan(center).any(axis=1),
        n_present >= min(MIN_STABLE_KEYPOINTS, xy.shape[1]),
        (height > 0) & (height >= MIN_HEIGHT_RATIO * width),
        (scale > 0) & (scale < np.inf),
    )
    reason = np.zeros(len(xy), dtype=np.int8)
    for code in range(len(rules), 0, -1):  # the first broken rule wins
        reason[~rules[code - 1]] = code
    return reason


def normalize_xy(xy, neck_index=0, *, scale="yrange", center="neck", box_height=None):
    """Centre usable poses and divide x and y by their scale.

    Parameters
    ----------
    xy : ndarray of shape (n, k, 2)
        Coordinates, NaN where a keypoint is missing.
    neck_index : int, default=0
        Position of the neck among the ``k`` keypoints.
    scale : {"yrange", "body", "box"}, default="yrange"
        ``"yrange"``: the paper's ``max(y) - min(y)`` over the present
        keypoints; ``"body"``: :func:`body_scale` (the 9 stable keypoints in
        :data:`~skcross.STABLE_KEYPOINTS` order); ``"box"``: ``box_height``.
    center : {"neck", "neck_or_hips"}, default="neck"
        ``"neck"``: the neck; ``"neck_or_hips"``: the neck, or when it is
        missing and both hips are present, the mid-hip moved up by
        :data:`TORSO_OFFSET` times the scale (stable keypoint order).
    box_height : ndarray of shape (n,), optional
        The detection box's height ``ybr - ytl``, for ``scale="box"``.

    Returns
    -------
    xy_norm : ndarray of shape (n, k, 2)
        Normalized coordinates; rows of unusable poses are all NaN.
    reason : ndarray of int8 of shape (n,)
        0 where the pose is usable (and normalized), else why not
        (:func:`unusable_reason`).
    """
    if scale == "box":
        size = np.asarray(box_height, dtype=np.float64)
    else:
        size = _range(xy[:, :, 1]) if scale == "yrange" else body_scale(xy)
    neck = xy[:, neck_index, :]
    if center == "neck_or_hips":
        a, b = (xy[:, i] for i in HIPS)
        estimate = 0.5 * (a + b)
        estimate[:, 1] -= TORSO_OFFSET * size
        neck = np.where(np.isnan(neck).any(axis=1, keepdims=True), estimate, neck)
    reason = unusable_reason(xy, neck, size)
    valid = reason == 0
    safe_size = np.where(valid, size, 1.0)
    out = xy - neck[:, None, :]
    out /= safe_size[:, None, None]
    out[~valid] = np.nan
    return out, reason


def impute(features, fill_values):
    """Replace NaN ``features`` by the ``fill_values`` of their column."""
    missing = np.isnan(features)
    if not missing.any():
        return features
    return np.where(missing, fill_values, features)
