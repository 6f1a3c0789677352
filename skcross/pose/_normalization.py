"""PoseNormalizer: centre a pose at its neck and scale it by its height."""

from numbers import Integral

import numpy as np
from sklearn import clone
from sklearn.base import BaseEstimator, OneToOneFeatureMixin, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from .._version import _VersionedPickleMixin
from ._invalid import (
    InvalidPoseWarning,
    describe_invalid_poses,
    invalid_poses_reported_by_caller,
    report_invalid_poses,
)
from ._layouts import STABLE_KEYPOINTS
from ._rules import CENTERS, SCALES, normalize_xy
from ._validation import validate_fitted_input

__all__ = [
    "InvalidPoseWarning",
    "PoseNormalizer",
    "describe_invalid_poses",
    "invalid_poses_reported_by_caller",
    "normalize_poses",
    "normalize_rows",
    "report_invalid_poses",
]


def normalize_poses(X, *, neck_index=0, scale="yrange", center="neck", box_height=None):
    """Centre poses at the neck and divide x and y by ``max(y) - min(y)``.

    Parameters
    ----------
    X : ndarray of shape (n_samples, 2 * n_keypoints)
        ``x, y`` pairs per keypoint, NaN where a keypoint is missing.
    neck_index : int, default=0
        Position of the neck among the keypoints.
    scale : {"yrange", "body"}, default="yrange"
        See :class:`PoseNormalizer`.
    center : {"neck", "neck_or_hips"}, default="neck"
        See :class:`PoseNormalizer`.
    box_height : ndarray of shape (n_samples,), optional
        Each pose's detection box height; given, it is the scale
        (``scale="box"``).

    Returns
    -------
    X_norm : ndarray of shape (n_samples, 2 * n_keypoints)
        Normalized poses; rows of unusable poses are all NaN.
    invalid : ndarray of bool of shape (n_samples,)
        Unusable poses, which are not normalized (see :class:`PoseNormalizer`):
        no centre (neck), fewer than 4 keypoints present, flat, or a scale
        that is 0 or undefined.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import normalize_poses
    >>> poses = np.array([[10.0, 20.0, 10.0, 70.0], [np.nan, np.nan, 0.0, 5.0]])
    >>> X_norm, invalid = normalize_poses(poses)  # neck first, then one keypoint
    >>> X_norm[0].tolist(), invalid.tolist()
    ([0.0, 0.0, 0.0, 1.0], [False, True])
    """
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] % 2:
        raise ValueError(
            "normalize_poses takes x, y pairs, a 2-D array of shape (n_samples, "
            f"2 * n_keypoints); got shape {X.shape}. Raw estimator output (x, y, c "
            "per keypoint) goes through StablePoseSelector first."
        )
    X_norm, reason = normalize_rows(
        X, neck_index=neck_index, scale=scale, center=center, box_height=box_height
    )
    return X_norm, reason > 0


def normalize_rows(X, *, neck_index=0, scale="yrange", center="neck", box_height=None):
    """:func:`normalize_poses`, with why each pose is unusable
    (:func:`~skcross.pose._rules.unusable_reason`, 0 for a usable pose)."""
    xy = X.reshape(X.shape[0], -1, 2)
    if box_height is not None:
        scale = "box"
    out, reason = normalize_xy(xy, neck_index, scale=scale, center=center, box_height=box_height)
    return out.reshape(X.shape), reason


class PoseNormalizer(_VersionedPickleMixin, OneToOneFeatureMixin, TransformerMixin, BaseEstimator):
    """Centre each pose at its neck and divide x and y by its height.

    Implements the paper's normalization (Sec. III-A): the neck becomes
    ``(0, 0)``, then x and y are divided by ``n = max(y) - min(y)`` over the
    pose's keypoints. Missing keypoints (NaN) stay NaN and do not enter the
    max/min.

    Only a *usable* pose is normalized (the rule of
    :mod:`skcross.pose._rules`, the same as :func:`skcross.usable_mask`'s):
    its neck is present, at least 4 of its keypoints are present (all of
    them, for a pose of fewer), it is not flat (``max(y) - min(y)`` above 0
    and at least 1 % of ``max(x) - min(x)``) and ``n`` is a positive finite
    number. Any other pose has too little to go on: a neck and two
    shoulders alone would be divided by their y-range, a pixel or so, and
    reach values of 1000; a 0.001 px tall pose, values of 1e5. It is not
    normalized, so never trained on as a pose. With ``on_invalid="raise"``
    (default) :meth:`transform` raises a ``ValueError`` saying why and
    naming the rows; with
    ``on_invalid="nan"`` they come out as all-NaN rows and an
    :class:`InvalidPoseWarning` says how many, why and which (an imputer or
    the caller decides what to do with them). It never emits inf.

    Parameters
    ----------
    neck_index : int, default=0
        Position of the neck among the keypoints (0 for the output of
        :class:`StablePoseSelector`).
    on_invalid : {"raise", "nan"}, default="raise"
        What to do with unusable poses.
    scale : {"yrange", "body", "box"}, default="yrange"
        What ``n`` is. ``"box"``: the detection box's height, the last input
        column (``box_height``, from ``StablePoseSelector(box=True)``, which
        reads the ``ytl`` and ``ybr`` columns of the pose table); the output
        drops it. ``"yrange"``: the paper's ``max(y) - min(y)``.
        ``"body"``: the neck-to-ankle span estimated from whichever body
        segments are present (shoulder-hip, hip-knee, knee-ankle of each
        side), with the segment lengths as fractions of stature where pose
        estimators mark the keypoints (shoulder-hip 0.312, hip-knee 0.236,
        knee-ankle 0.231, neck-to-ankle 0.779: Drillis, Contini & Bluestein
        (1964) for the shoulders and ankles, real OpenPose poses for the
        hips and knees; see ``skcross.pose._rules``): the same body gets the same
        size when its ankles are missing, where the y-range shrinks to
        neck-to-knee. Needs the 9 stable keypoints (18 columns, in
        :data:`STABLE_KEYPOINTS` order).
    center : {"neck", "neck_or_hips"}, default="neck"
        ``"neck"``: the paper's. ``"neck_or_hips"``: when the neck is missing
        and both hips are present, centre at the mid-hip moved up by
        0.312 / 0.779 of ``n`` (the torso's share of the neck-to-ankle span,
        from the same keypoint heights); the neck columns stay NaN. Needs the 9 stable
        keypoints.

    Attributes
    ----------
    n_features_in_ : int
        Number of input columns (``2 * n_keypoints``).
    feature_names_in_ : ndarray of str
        Input column names, when fitted on a DataFrame.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import PoseNormalizer
    >>> pose = np.array([[10.0, 20.0, 12.0, 60.0]])  # neck (10, 20), hip (12, 60)
    >>> PoseNormalizer().fit_transform(pose)
    array([[0.  , 0.  , 0.05, 1.  ]])
    """

    _parameter_constraints = {
        "neck_index": [Interval(Integral, 0, None, closed="left")],
        "on_invalid": [StrOptions({"raise", "nan"})],
        "scale": [StrOptions(set(SCALES))],
        "center": [StrOptions(set(CENTERS))],
    }

    def __init__(self, neck_index=0, on_invalid="raise", scale="yrange", center="neck"):
        self.neck_index = neck_index
        self.on_invalid = on_invalid
        self.scale = scale
        self.center = center

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check the shape of ``X``; the normalization learns nothing.

        Parameters
        ----------
        X : array-like of shape (n_samples, 2 * n_keypoints)
            ``x, y`` pairs per keypoint.
        y : None
            Ignored.

        Returns
        -------
        self : object
            Fitted normalizer.
        """
        self._check_pairs(validate_data(self, X, ensure_all_finite="allow-nan"))
        return self

    def transform(self, X):
        """Normalize each pose.

        Parameters
        ----------
        X : array-like of shape (n_samples, 2 * n_keypoints)
            ``x, y`` pairs per keypoint, NaN where missing.

        Returns
        -------
        X_norm : ndarray of shape (n_samples, 2 * n_keypoints)
            Normalized poses.

        Raises
        ------
        ValueError
            With ``on_invalid="raise"``, when some poses are unusable; the
            message says why and gives their row indices.
        """
        check_is_fitted(self)
        X_norm, reason = self._normalize(
            validate_fitted_input(self, X, dtype=np.float64, allow_nan=True)
        )
        report_invalid_poses(reason, self.on_invalid)
        return X_norm

    def unusable_reasons(self, X):
        """Why each pose is unusable by this normalizer's rule (0: usable).

        The codes of :func:`skcross.usable_mask`
        (:data:`skcross.pose._rules.UNUSABLE_REASONS`, 1-based, the first rule
        broken); :meth:`transform` normalizes exactly the poses with code 0.
        The rule reads only the parameters, so the normalizer need not be
        fitted.

        Parameters
        ----------
        X : array-like of shape (n_samples, 2 * n_keypoints)
            ``x, y`` pairs per keypoint, NaN where missing (then the box
            height for ``scale="box"``), as :meth:`transform` takes them.

        Returns
        -------
        reasons : ndarray of int8 of shape (n_samples,)
            0 for a usable pose, else why it is not.

        Examples
        --------
        >>> import numpy as np
        >>> from skcross import PoseNormalizer
        >>> poses = np.array([[10.0, 20.0, 12.0, 60.0], [np.nan, np.nan, 12.0, 60.0]])
        >>> PoseNormalizer().unusable_reasons(poses).tolist()  # 1: no neck
        [0, 1]
        """
        if not hasattr(self, "n_features_in_"):  # checked as fit checks it, on a clone
            return clone(self).fit(X).unusable_reasons(X)
        return self._normalize(validate_fitted_input(self, X, dtype=np.float64, allow_nan=True))[1]

    def _normalize(self, X):
        """:func:`normalize_rows` by the parameters: normalized rows and reasons."""
        if self.scale == "box":  # the selector's last column: the box height
            return normalize_rows(
                X[:, :-1], neck_index=self.neck_index, center=self.center, box_height=X[:, -1]
            )
        return normalize_rows(X, neck_index=self.neck_index, scale=self.scale, center=self.center)

    def get_feature_names_out(self, input_features=None):
        """Output column names: the input's, without ``box_height`` for ``scale="box"``.

        Parameters
        ----------
        input_features : array-like of str or None
            Input column names.

        Returns
        -------
        feature_names_out : ndarray of str
            One name per output column.
        """
        names = super().get_feature_names_out(input_features)
        return names[:-1] if self.scale == "box" else names

    def _check_pairs(self, X):
        width = X.shape[1] - (self.scale == "box")
        if self.scale == "box" and width != 2 * len(STABLE_KEYPOINTS):
            raise ValueError(
                "scale='box' needs the 9 stable keypoints and the box height (19 columns, "
                f"the output of StablePoseSelector(box=True)); got {X.shape[1]} columns."
            )
        if width % 2:
            raise ValueError(
                "PoseNormalizer expects x, y pairs (an even number of columns); "
                f"got {width} columns (n_features = {width})."
            )
        if self.neck_index >= width // 2:
            raise ValueError(
                f"neck_index={self.neck_index} is out of range for "
                f"{width // 2} keypoints ({width} columns)."
            )
        needs_stable = [
            f"{name}={getattr(self, name)!r}"
            for name, default in (("scale", "yrange"), ("center", "neck"))
            if getattr(self, name) != default
        ]
        if needs_stable and (width != 2 * len(STABLE_KEYPOINTS) or self.neck_index != 0):
            raise ValueError(
                f"{', '.join(needs_stable)} needs the 9 stable keypoints in "
                "STABLE_KEYPOINTS order (18 columns, neck_index=0, the output of "
                f"StablePoseSelector); got {width} columns, neck_index={self.neck_index}."
            )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags
