"""StablePoseSelector: keep the paper's 9 stable keypoints."""

from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from .._persistence import _VersionedPickleMixin
from ._input import flatten_pose_array, keypoint_xy
from ._layouts import (
    STABLE_KEYPOINTS,
    KeypointLayout,
    available_layouts,
    get_layout,
    keypoint_columns,
)
from ._validation import validate_fitted_input

__all__ = ["StablePoseSelector"]


class StablePoseSelector(_VersionedPickleMixin, TransformerMixin, BaseEstimator):
    """Keep the 9 stable keypoints of a pose as 18 ``x, y`` columns.

    The paper (Sec. III-A) prunes a pose to the keypoints that stay visible
    when a pedestrian walks in front of the camera: neck, right and left
    shoulder, hip, knee and ankle. The output columns are, in this order::

        neck_x, neck_y, r_shoulder_x, r_shoulder_y, l_shoulder_x, l_shoulder_y,
        r_hip_x, r_hip_y, l_hip_x, l_hip_y, r_knee_x, r_knee_y,
        l_knee_x, l_knee_y, r_ankle_x, r_ankle_y, l_ankle_x, l_ankle_y

    Layouts without a neck (``"coco17"``) get the midpoint of the shoulders
    as neck, NaN when either shoulder is missing.

    Parameters
    ----------
    layout : {"coco18", "coco17", "body25", "halpe26"} or KeypointLayout, \
            default="coco18"
        Keypoint layout of the input (see :func:`skcross.get_layout`); a
        custom :class:`KeypointLayout` must name the stable keypoints (or give
        ``neck_from`` when it has no neck).
    min_confidence : float or None, default=None
        When the input carries confidences, keypoints whose confidence is
        below this become NaN. A confidence of 0 always means missing.

    Attributes
    ----------
    n_features_in_ : int
        Number of input columns seen in :meth:`fit` (a 3-D input
        ``(n, K, c)`` counts as ``K * c`` columns).
    feature_names_in_ : ndarray of str
        Input column names, when fitted on a DataFrame.

    See Also
    --------
    PoseNormalizer : Centre at the neck and scale by the pose height.

    Notes
    -----
    Input is a 2-D array ``(n, K*2)`` / ``(n, K*3)`` (``x, y[, c]`` per
    keypoint, in layout order), a 3-D array ``(n, K, 2|3)``, or a DataFrame
    with ``<keypoint>_x``, ``<keypoint>_y`` (and ``<keypoint>_c``) columns.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import StablePoseSelector
    >>> pose = np.arange(36, dtype=float).reshape(1, 36)  # one COCO-18 pose
    >>> selector = StablePoseSelector().fit(pose)
    >>> selector.transform(pose)[0, :4]  # neck is keypoint 1, r_shoulder 2
    array([2., 3., 4., 5.])
    >>> selector.get_feature_names_out()[:3].tolist()
    ['neck_x', 'neck_y', 'r_shoulder_x']
    """

    _parameter_constraints = {
        "layout": [StrOptions(set(available_layouts())), KeypointLayout],
        "min_confidence": [Interval(Real, 0, None, closed="left"), None],
    }

    def __init__(self, layout="coco18", min_confidence=None):
        self.layout = layout
        self.min_confidence = min_confidence

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check that ``X`` fits the layout.

        Parameters
        ----------
        X : array-like or DataFrame
            Poses, see the class notes for accepted shapes.
        y : None
            Ignored.

        Returns
        -------
        self : object
            Fitted selector.
        """
        self._select(X, reset=True)
        return self

    def transform(self, X):
        """Return the 9 stable keypoints as 18 columns.

        Parameters
        ----------
        X : array-like or DataFrame
            Poses in the layout seen by :meth:`fit`.

        Returns
        -------
        X_stable : ndarray of shape (n_samples, 18)
            ``x, y`` of each stable keypoint, NaN where missing.
        """
        check_is_fitted(self)
        return self._select(X, reset=False)

    def _select(self, X, *, reset):
        X = flatten_pose_array(X)
        if reset:
            X = validate_data(self, X, reset=True, dtype=np.float64, ensure_all_finite="allow-nan")
        else:
            X = validate_fitted_input(self, X, dtype=np.float64, allow_nan=True)
        layout = get_layout(self.layout)
        names = getattr(self, "feature_names_in_", None)
        needed = (layout.neck_from or ()) + STABLE_KEYPOINTS[1 if layout.neck_from else 0 :]
        absent = [kp for kp in needed if kp not in layout.keypoints]
        if absent:
            raise ValueError(
                f"Layout {layout.name!r} lacks the stable keypoints {absent}; a layout "
                "needs the shoulders, hips, knees and ankles, and a neck or neck_from."
            )
        if layout.neck_from is None:
            xy = keypoint_xy(
                X,
                layout,
                STABLE_KEYPOINTS,
                feature_names=names,
                min_confidence=self.min_confidence,
            )
        else:
            body = keypoint_xy(
                X,
                layout,
                layout.neck_from + STABLE_KEYPOINTS[1:],
                feature_names=names,
                min_confidence=self.min_confidence,
            )
            neck = body[:, :2].mean(axis=1, keepdims=True)  # NaN if either is
            xy = np.concatenate([neck, body[:, 2:]], axis=1)
        return xy.reshape(X.shape[0], 2 * len(STABLE_KEYPOINTS))

    def get_feature_names_out(self, input_features=None):
        """Return the names of the 18 output columns, ``neck_x, neck_y, ...``.

        Parameters
        ----------
        input_features : array-like of str or None
            Ignored; present for API consistency.

        Returns
        -------
        feature_names_out : ndarray of str
            ``<keypoint>_x, <keypoint>_y`` of the 9 stable keypoints.
        """
        check_is_fitted(self, "n_features_in_")
        names = keypoint_columns(self.layout, keypoints=STABLE_KEYPOINTS)
        return np.asarray(names, dtype=object)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        tags.requires_fit = True
        return tags
