"""StablePoseSelector: keep the paper's 9 stable keypoints."""

from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from .._classes import check_class_labels
from .._version import _VersionedPickleMixin
from ._coordinates import COORDINATES, check_coordinates
from ._input import flatten_pose_array, keypoint_xy, pose_frame
from ._layouts import (
    STABLE_KEYPOINTS,
    KeypointLayout,
    available_layouts,
    keypoint_columns,
    layout_columns,
)
from ._rules import BOX_COLUMNS, stable_xy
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
    box : bool, default=False
        Pass the detection box's height through, for
        ``PoseNormalizer(scale="box")``: the input must be a DataFrame with
        ``ytl`` and ``ybr`` columns (as ``load_jaad`` and most detectors
        give), and a 19th output column ``box_height = ybr - ytl`` follows the
        18 keypoint columns.
    coordinates : {"pixels", "normalized"}, default="pixels"
        The unit of the coordinates. ``"pixels"`` refuses poses whose
        present coordinates all lie in [0, 1] (they look normalized to the
        image or the box, which stretches x against y: bring them to pixels
        with :func:`skcross.to_pixels`); ``"normalized"`` takes 0..1
        coordinates that share one unit in x and y (a square crop) as they
        are. The rule is :func:`skcross.pose._coordinates.check_coordinates`.

    Attributes
    ----------
    n_features_in_ : int
        Number of input columns seen in :meth:`fit` (a 3-D input
        ``(n, K, c)`` counts as ``K * c`` columns).
    feature_names_in_ : ndarray of str
        Input column names, when fitted on a DataFrame.
    layout_columns_ : LayoutColumns
        ``layout`` resolved by :meth:`fit` (:class:`~skcross.pose._layouts.LayoutColumns`),
        what :meth:`transform` reads; a pickle or model file keeps ``layout`` alone.

    See Also
    --------
    PoseNormalizer : Centre at the neck and scale by the pose height.

    Notes
    -----
    Input is a 2-D array ``(n, K*2)`` / ``(n, K*3)`` (``x, y[, c]`` per
    keypoint, in layout order), a 3-D array ``(n, K, 2|3)`` (``K`` the
    layout's keypoint count), or a DataFrame with ``<keypoint>_x``,
    ``<keypoint>_y`` (and ``<keypoint>_c``) columns, read by name: columns
    in any order, metadata columns (``video``, ``frame``, ``person``, the
    box, ...) ignored, COCO-17 names as MMPose spells them
    (``left_shoulder_x``, ``left_shoulder_score``) accepted; the rule is
    written once in :mod:`skcross.pose._input`. When fitted on a DataFrame,
    ``n_features_in_`` and ``feature_names_in_`` count only its keypoint
    columns.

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
        "box": ["boolean"],
        "coordinates": [StrOptions(set(COORDINATES))],
    }

    def __init__(self, layout="coco18", min_confidence=None, box=False, coordinates="pixels"):
        self.layout = layout
        self.min_confidence = min_confidence
        self.box = box
        self.coordinates = coordinates

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check that ``X`` fits the layout.

        Parameters
        ----------
        X : array-like or DataFrame
            Poses, see the class notes for accepted shapes.
        y : array-like, optional
            Labels, only checked (as the first step of every skcross
            pipeline): none missing, all text or all numbers.

        Returns
        -------
        self : object
            Fitted selector.
        """
        if y is not None:
            check_class_labels(y)
        columns = layout_columns(self.layout)  # checks the layout has the stable keypoints
        self._select(X, columns, reset=True)
        self.layout_columns_ = columns
        return self

    def transform(self, X):
        """Return the 9 stable keypoints as 18 columns.

        Parameters
        ----------
        X : array-like or DataFrame
            Poses in the layout seen by :meth:`fit`.

        Returns
        -------
        X_stable : ndarray of shape (n_samples, 18) or (n_samples, 19)
            ``x, y`` of each stable keypoint, NaN where missing (then the box
            height with ``box=True``).
        """
        check_is_fitted(self)
        return self._select(X, self.layout_columns_, reset=False)

    def _select(self, X, columns, *, reset):
        X = flatten_pose_array(X, columns.layout)
        if reset:
            keep = BOX_COLUMNS if self.box else ()
            framed = pose_frame(X, columns, needed=columns.gathered, keep=keep)
            if self.box and framed is X:
                raise ValueError(
                    "box=True needs a DataFrame with keypoint columns and the box's "
                    f"{list(BOX_COLUMNS)} columns; got {type(X).__name__}."
                )
            X = validate_data(
                self, framed, reset=True, dtype=np.float64, ensure_all_finite="allow-nan"
            )
        else:
            names = getattr(self, "feature_names_in_", None)
            width = None if names is not None else self.n_features_in_
            X = pose_frame(X, columns, feature_names=names, n_features=width)
            X = validate_fitted_input(self, X, dtype=np.float64, allow_nan=True)
        names = getattr(self, "feature_names_in_", None)  # as fit's validate_data set them
        xy = keypoint_xy(
            X, columns, columns.gathered, feature_names=names, min_confidence=self.min_confidence
        )
        check_coordinates(xy, self.coordinates)
        xy = stable_xy(xy, columns.sources).reshape(X.shape[0], -1)
        if self.box:
            position = {name: i for i, name in enumerate(self.feature_names_in_)}
            top, bottom = (X[:, position[name]] for name in BOX_COLUMNS)
            xy = np.column_stack([xy, bottom - top])
        return xy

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
        names = keypoint_columns(self.layout_columns_.layout, keypoints=STABLE_KEYPOINTS)
        return np.asarray(names + (["box_height"] if self.box else []), dtype=object)

    def __getstate__(self):  # stored as before layout_columns_: the parameter alone
        return {k: v for k, v in super().__getstate__().items() if k != "layout_columns_"}

    def __setstate__(self, state):
        super().__setstate__(state)
        if hasattr(self, "n_features_in_"):  # fitted, by this version or an earlier one
            self.layout_columns_ = layout_columns(self.layout)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        tags.requires_fit = True
        return tags
