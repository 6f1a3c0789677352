"""FangFeatures: Fang & Lopez's handcrafted pose features (the SVM baseline input)."""

from itertools import combinations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils.validation import _check_feature_names_in, check_is_fitted, validate_data

from .._version import _VersionedPickleMixin
from ..pose._layouts import (
    STABLE_KEYPOINTS,
    available_layouts,
    canonical_column,
    get_layout,
    keypoint_column,
    split_keypoint_column,
)

__all__ = ["FangFeatures"]

# rows per vectorized pass: keeps the (rows, 252) temporaries in cache
_CHUNK_ROWS = 256


class FangFeatures(_VersionedPickleMixin, TransformerMixin, BaseEstimator):
    """Pairwise and triangle features of a normalized pose (Fang & Lopez).

    The paper's SVM baseline (Sec. III-A) feeds Fang & Lopez's 396
    handcrafted features of the 9 stable keypoints to an SVM. From ``K``
    keypoints given as ``x, y`` columns this computes, in this order:

    - for each of the ``K (K - 1) / 2`` keypoint pairs ``(a, b)``, in
      :func:`itertools.combinations` order: ``dx_a_b = x_b - x_a``, then all
      ``dy_a_b``, all ``dist_a_b`` (Euclidean length) and all ``angle_a_b``
      (direction of the segment from ``a`` to ``b``, ``arctan2(dy, dx)`` in
      radians);
    - for each of the ``K (K - 1) (K - 2) / 6`` triads ``(a, b, c)``, the
      three inner angles of their triangle, ``angle_a_b_c_at_a``,
      ``..._at_b``, ``..._at_c`` (radians, in ``[0, pi]``).

    With the 9 stable keypoints that is ``4 * 36 + 3 * 84 = 396`` features.
    Feed it poses normalized by :class:`PoseNormalizer` (neck at the origin,
    unit height), as :func:`make_svm_baseline` does; angles do not depend on
    the scale, distances and offsets do.

    The input must be ``x, y`` pairs: a table with confidence columns
    (``<kp>_c``), or an unnamed array as wide as a registered layout's raw
    ``x, y, c`` rows (54 columns for COCO-18), is rejected.

    A missing keypoint (NaN) makes exactly the features that use it NaN.
    Degenerate triangles have defined values: an inner angle is computed as
    ``arctan2(|u x v|, u . v)`` from its two sides ``u`` and ``v``, so a
    straight angle is ``pi``, and an angle with a zero-length side (two
    coincident keypoints) is 0, as is the direction of a zero-length
    segment. No division happens, hence no warnings.

    Attributes
    ----------
    n_features_in_ : int
        Number of input columns, ``2 * K``.
    feature_names_in_ : ndarray of str
        Input column names, when fitted on a DataFrame.
    pairs_ : ndarray of shape (n_pairs, 2)
        Keypoint indices of each pair, in output order.
    triads_ : ndarray of shape (n_triads, 3)
        Keypoint indices of each triad, in output order.

    See Also
    --------
    make_svm_baseline : Selection, normalization, these features and an SVM.

    Notes
    -----
    Keypoint names for :meth:`get_feature_names_out` come from input column
    names of the form ``<kp>_x, <kp>_y`` (e.g. from
    :class:`StablePoseSelector` in a pipeline); unnamed 18-column input is
    taken to be the 9 :data:`STABLE_KEYPOINTS` in that order, any other width
    gets ``kp0, kp1, ...``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import FangFeatures
    >>> rng = np.random.RandomState(0)
    >>> poses = rng.uniform(-0.5, 0.5, size=(4, 18))
    >>> fang = FangFeatures().fit(poses)
    >>> fang.transform(poses).shape
    (4, 396)
    >>> names = fang.get_feature_names_out()
    >>> names[[0, 108, 144]].tolist()
    ['dx_neck_r_shoulder', 'angle_neck_r_shoulder', 'angle_neck_r_shoulder_l_shoulder_at_neck']

    Three keypoints forming a 3-4-5 right triangle:

    >>> triangle = np.array([[0.0, 0.0, 3.0, 0.0, 0.0, 4.0]])
    >>> FangFeatures().fit_transform(triangle)[0, 6:9]  # distances
    array([3., 4., 5.])
    >>> np.degrees(FangFeatures().fit_transform(triangle)[0, 12:]).round(2)
    array([90.  , 53.13, 36.87])
    """

    _parameter_constraints = {}

    def __init__(self):
        pass

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check the width of ``X`` and build the pair and triad indices.

        Parameters
        ----------
        X : array-like of shape (n_samples, 2 * K)
            ``x, y`` per keypoint, ``K >= 2``; NaN where missing.
        y : None
            Ignored.

        Returns
        -------
        self : object
            Fitted transformer.
        """
        _reject_raw_poses(X)
        X = validate_data(self, X, dtype=np.float64, ensure_all_finite="allow-nan")
        width = X.shape[1]
        if width % 2 or width < 4:
            raise ValueError(
                "FangFeatures expects x, y pairs of at least 2 keypoints (an even "
                f"number of columns >= 4, 18 for the 9 stable keypoints); got "
                f"{width} columns (n_features = {width})."
            )
        n_keypoints = width // 2
        self.pairs_ = np.array(list(combinations(range(n_keypoints), 2)), dtype=np.intp)
        self.triads_ = np.array(list(combinations(range(n_keypoints), 3)), dtype=np.intp).reshape(
            -1, 3
        )
        # Inner angles come from pair quantities: the cross product of two
        # sides is the same at all three vertices (twice the area), and the dot
        # product at vertex a is (|ab|^2 + |ac|^2 - |bc|^2) / 2.
        pair_index = {tuple(pair): k for k, pair in enumerate(self.pairs_.tolist())}
        a, b, c = (self.triads_[:, k] for k in range(3))
        ab, ac, bc = (
            np.array([pair_index[p] for p in zip(u, v, strict=True)], dtype=np.intp)
            for u, v in ((a, b), (a, c), (b, c))
        )
        self._sides = (ab, ac)
        # squared sides (adjacent, adjacent, opposite) for the angle at a, b, c
        self._law_of_cosines = tuple(
            np.stack(parts, axis=1).ravel() for parts in ((ab, ab, ac), (ac, bc, bc), (bc, ac, ab))
        )
        return self

    def transform(self, X):
        """Compute the features.

        Parameters
        ----------
        X : array-like of shape (n_samples, 2 * K)
            Normalized poses with the width seen in :meth:`fit`.

        Returns
        -------
        X_fang : ndarray of shape (n_samples, 4 * n_pairs + 3 * n_triads)
            Float64 features, NaN where they use a missing keypoint.
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64, ensure_all_finite="allow-nan")
        n_pairs = len(self.pairs_)
        out = np.empty((X.shape[0], 4 * n_pairs + 3 * len(self.triads_)))
        for start in range(0, X.shape[0], _CHUNK_ROWS):
            rows = slice(start, start + _CHUNK_ROWS)
            self._compute(X[rows, 0::2], X[rows, 1::2], out[rows], n_pairs)
        return out

    def _compute(self, x, y, out, n_pairs):
        x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)
        first, second = self.pairs_[:, 0], self.pairs_[:, 1]
        dx = np.subtract(x[:, second], x[:, first], out=out[:, :n_pairs])
        dy = np.subtract(y[:, second], y[:, first], out=out[:, n_pairs : 2 * n_pairs])
        squared = dx * dx + dy * dy
        np.sqrt(squared, out=out[:, 2 * n_pairs : 3 * n_pairs])
        np.arctan2(dy, dx, out=out[:, 3 * n_pairs : 4 * n_pairs])
        if not len(self.triads_):
            return
        ab, ac = self._sides
        # |u x v| = |u||v| sin(angle) and u . v = |u||v| cos(angle)
        cross = np.abs(dx[:, ab] * dy[:, ac] - dy[:, ab] * dx[:, ac])
        adjacent, other, opposite = self._law_of_cosines
        twice_dot = squared[:, adjacent] + squared[:, other] - squared[:, opposite]
        # a view: columns a, b, c of each triad are adjacent in ``out``
        angles = out[:, 4 * n_pairs :].reshape(len(out), -1, 3)
        np.arctan2(2.0 * cross[:, :, None], twice_dot.reshape(angles.shape), out=angles)

    def get_feature_names_out(self, input_features=None):
        """Return names such as ``dist_neck_r_hip`` and ``angle_r_hip_r_knee_r_ankle_at_r_knee``.

        Parameters
        ----------
        input_features : array-like of str or None
            Input column names; ``<kp>_x, <kp>_y`` pairs name the keypoints.

        Returns
        -------
        feature_names_out : ndarray of str
            ``dx_``, ``dy_``, ``dist_``, ``angle_`` per pair, then the three
            angles of each triad, in the order of :meth:`transform`'s columns.
        """
        check_is_fitted(self)
        named = input_features is not None or hasattr(self, "feature_names_in_")
        names = _keypoint_names(_check_feature_names_in(self, input_features), named)
        pairs = ["_".join(names[k] for k in pair) for pair in self.pairs_]
        out = [f"{kind}_{pair}" for kind in ("dx", "dy", "dist", "angle") for pair in pairs]
        for triad in self.triads_:
            label = "_".join(names[k] for k in triad)
            out += [f"angle_{label}_at_{names[k]}" for k in triad]
        return np.asarray(out, dtype=object)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags


def _reject_raw_poses(X):
    """Input must be ``x, y`` pairs, not raw poses with confidences.

    Named columns may not hold a confidence (``<kp>_c`` / ``<kp>_score``);
    an unnamed width of ``3 * K`` for a registered layout's ``K`` is a raw
    ``x, y, c`` table (54 columns for COCO-18), which would otherwise be read
    as ``3K / 2`` keypoints with confidences taken for coordinates.
    """
    columns = getattr(X, "columns", None)
    if columns is not None:
        confidences = [
            c for c in columns if split_keypoint_column(str(canonical_column(c)))[1] == "c"
        ]
        if confidences:
            raise ValueError(
                f"FangFeatures expects x, y pairs of normalized keypoints; the input has "
                f"confidence columns {confidences[:5]}. Pass raw poses through "
                "StablePoseSelector and PoseNormalizer first (see make_svm_baseline)."
            )
        return
    # an array-like is converted first: np.shape would call its __array_function__
    shape = X.shape if hasattr(X, "shape") else np.asarray(X).shape
    width = shape[1] if len(shape) == 2 else None
    raw = {3 * get_layout(name).n_keypoints: name for name in available_layouts()}
    if width in raw:
        raise ValueError(
            f"FangFeatures expects x, y pairs of normalized keypoints; {width} columns "
            f"look like raw {raw[width]!r} poses with confidences (x, y, c per keypoint). "
            "Pass raw poses through StablePoseSelector and PoseNormalizer first (see "
            "make_svm_baseline)."
        )


def _keypoint_names(columns, named):
    """Keypoint names from ``<kp>_x, <kp>_y`` column pairs, else a default.

    Unnamed 18-column input is taken to be :class:`StablePoseSelector` output;
    named columns that are not such pairs get neutral ``kp<k>`` names.
    """
    xs = [split_keypoint_column(str(c)) for c in columns[0::2]]
    if all(
        channel == "x" and str(y) == keypoint_column(keypoint, "y")
        for (keypoint, channel), y in zip(xs, columns[1::2], strict=True)
    ):
        return [keypoint for keypoint, _ in xs]
    if not named and len(xs) == len(STABLE_KEYPOINTS):
        return list(STABLE_KEYPOINTS)
    return [f"kp{k}" for k in range(len(xs))]
