"""compile_pipeline: a fitted paper pipeline as a lean numpy predictor.

A fitted :func:`make_paper_pipeline` runs four scikit-learn steps, each
validating its input, and a torch forward; for one pose that bookkeeping
costs far more than the arithmetic. :func:`compile_pipeline` reads out what
the fitted steps learned -- which columns hold the stable keypoints and their
confidences, the imputer's fill values, the network's weights -- into plain
float arrays, and :class:`CompiledPipeline` runs the same computation with a
handful of numpy calls.
"""

import warnings

import numpy as np
from sklearn.impute import SimpleImputer
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from ..estimators._mlp import PoseMLPClassifier
from ..pose._input import uses_keypoint_names
from ..pose._layouts import STABLE_KEYPOINTS, get_layout
from ..pose._normalization import InvalidPoseWarning, PoseNormalizer, describe_invalid_poses
from ..pose._selection import StablePoseSelector

__all__ = ["CompiledPipeline", "compile_pipeline", "paper_pipeline_parts"]

_INF = float("inf")
# layers larger than this are swept in alternating halves for one pose
_SWEPT_LAYER_BYTES = 2**20
_INF_MESSAGE = "Input X contains infinity; missing keypoints are NaN."


def paper_pipeline_parts(pipeline):
    """The pieces of a fitted paper pipeline as plain arrays.

    Shared by :func:`compile_pipeline` and the ONNX export so that both read
    a fitted pipeline the same way.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted ``select -> normalize -> impute -> mlp`` pipeline as built by
        :func:`make_paper_pipeline`.

    Returns
    -------
    parts : dict
        ``xy_columns`` (int64, ``(k, 2)``: input column of each gathered
        keypoint's x and y), ``confidence_columns`` (int64 ``(k,)``, -1 where
        a keypoint has no confidence column, or None when the input has no
        confidences), ``min_confidence`` (float or None), ``neck_from_pair``
        (bool: the first two gathered keypoints are averaged into the neck),
        ``on_invalid`` ("raise" or "nan"), ``fill_values`` (float64
        ``(18,)``), ``weights`` / ``biases`` (float32, torch's
        ``(out, in)`` layout), ``classes``, ``n_features_in``,
        ``feature_names_in`` (or None).

    Raises
    ------
    TypeError
        If the pipeline does not have the paper's four steps.
    ValueError
        If a step is configured in a way the compiled form cannot reproduce
        (imputer with an indicator or non-NaN missing marker, a neck other
        than the first keypoint, a network with dropout or other modules).
    """
    if not isinstance(pipeline, Pipeline) or len(pipeline.steps) != 4:
        raise TypeError(
            "Expected a fitted paper pipeline (select -> normalize -> impute -> "
            f"mlp, see make_paper_pipeline); got {pipeline!r}."
        )
    selector, normalizer, imputer, mlp = (step for _, step in pipeline.steps)
    for step, kind in (
        (selector, StablePoseSelector),
        (normalizer, PoseNormalizer),
        (imputer, SimpleImputer),
        (mlp, PoseMLPClassifier),
    ):
        if not isinstance(step, kind):
            raise TypeError(f"Expected a {kind.__name__} in the paper pipeline; got {step!r}.")
        check_is_fitted(step)
    if normalizer.neck_index != 0:
        raise ValueError(
            "Only neck_index=0 (the layout of StablePoseSelector's output) can be "
            f"compiled; got neck_index={normalizer.neck_index}."
        )
    if imputer.add_indicator or not _is_nan(imputer.missing_values):
        raise ValueError(
            "Only a SimpleImputer filling NaN without an indicator can be compiled; "
            f"got missing_values={imputer.missing_values!r}, "
            f"add_indicator={imputer.add_indicator}."
        )
    fill_values = np.asarray(imputer.statistics_, dtype=np.float64)
    if np.isnan(fill_values).any():  # such columns would be dropped
        raise ValueError(
            "The imputer has no fill value for some columns (all missing in fit "
            "and keep_empty_features=False); refit it with keep_empty_features=True."
        )

    layout = get_layout(selector.layout)
    gathered = (
        STABLE_KEYPOINTS if layout.neck_from is None else layout.neck_from + STABLE_KEYPOINTS[1:]
    )
    names = getattr(selector, "feature_names_in_", None)
    if uses_keypoint_names(names, layout):
        position = {name: i for i, name in enumerate(names)}
        xy_columns = [[position[f"{kp}_{a}"] for a in "xy"] for kp in gathered]
        conf = [position.get(f"{kp}_c", -1) for kp in gathered]
        confidence_columns = None if max(conf) < 0 else conf
    else:
        channels = selector.n_features_in_ // layout.n_keypoints
        index = [layout.index(kp) * channels for kp in gathered]
        xy_columns = [[i, i + 1] for i in index]
        confidence_columns = [i + 2 for i in index] if channels == 3 else None

    weights, biases = _linear_layers(mlp.net_.module_)
    return {
        "xy_columns": np.asarray(xy_columns, dtype=np.int64),
        "confidence_columns": (
            None if confidence_columns is None else np.asarray(confidence_columns, dtype=np.int64)
        ),
        "min_confidence": selector.min_confidence,
        "neck_from_pair": layout.neck_from is not None,
        "on_invalid": normalizer.on_invalid,
        "fill_values": fill_values,
        "weights": weights,
        "biases": biases,
        "classes": mlp.classes_.copy(),
        "n_features_in": selector.n_features_in_,
        "feature_names_in": None if names is None else np.asarray(names, dtype=object),
    }


def _is_nan(value):
    return isinstance(value, float) and np.isnan(value)


def _linear_layers(module):
    """Weights and biases of a PoseMLP, checked to be Linear/ReLU only."""
    from torch import nn

    # dropout is the identity at inference: drop it before checking the layers
    layers = [m for m in module.layers if not isinstance(m, nn.Dropout)]
    linears = layers[::2]
    kinds_ok = all(isinstance(m, nn.Linear) for m in linears) and all(
        isinstance(m, nn.ReLU) for m in layers[1::2]
    )
    if not kinds_ok or len(layers) % 2 == 0:
        raise ValueError(
            "Only a PoseMLP of Linear and ReLU (and Dropout) layers can be compiled; "
            f"got {module!r}."
        )
    weights = [m.weight.detach().cpu().numpy().astype(np.float32) for m in linears]
    biases = [m.bias.detach().cpu().numpy().astype(np.float32) for m in linears]
    return weights, biases


def _column_halves(weights):
    """``(start, stop, block)`` column halves of a weight matrix over 1 MiB, else None."""
    if weights.nbytes <= _SWEPT_LAYER_BYTES:
        return None
    middle = weights.shape[1] // 2
    return [
        (0, middle, np.ascontiguousarray(weights[:, :middle])),
        (middle, weights.shape[1], np.ascontiguousarray(weights[:, middle:])),
    ]


def compile_pipeline(pipeline):
    """Turn a fitted paper pipeline into a lean numpy predictor.

    The result computes exactly what ``pipeline.predict_proba`` computes
    (selection, missing-keypoint handling, neck-centred height scaling,
    imputation, the MLP and a softmax) from a snapshot of the fitted state,
    without scikit-learn's per-call validation or torch's dispatch. Use it
    where latency counts (one pose per pedestrian per frame); it agrees with
    the pipeline's probabilities to float32 rounding (about ``1e-6``).

    Parameters
    ----------
    pipeline : Pipeline
        A fitted pipeline from :func:`make_paper_pipeline`.

    Returns
    -------
    CompiledPipeline
        A snapshot: refitting ``pipeline`` later does not change it.

    See Also
    --------
    skcross.export_onnx : The same computation as an ONNX graph.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import compile_pipeline, make_paper_pipeline
    >>> rng = np.random.RandomState(0)
    >>> X = rng.uniform(0, 100, (60, 36))
    >>> y = np.array(["C", "NC", "LONG"] * 20)
    >>> pipe = make_paper_pipeline(hidden_layer_sizes=(8, 8), max_epochs=2,
    ...                            random_state=0).fit(X, y)
    >>> fast = compile_pipeline(pipe)
    >>> bool((fast.predict(X) == pipe.predict(X)).all())
    True
    >>> float(np.abs(fast.predict_proba(X) - pipe.predict_proba(X)).max()) < 1e-5
    True
    >>> fast(X[0]).tolist()  # one pose, as a flat row
    ['LONG']
    """
    return CompiledPipeline(paper_pipeline_parts(pipeline))


class CompiledPipeline:
    """A fitted paper pipeline reduced to arrays and a numpy forward pass.

    Built by :func:`compile_pipeline`; calling it is :meth:`predict`.

    Besides the pipeline's inputs (2-D ``(n, K*2|K*3)``, 3-D
    ``(n, K, 2|3)``, DataFrames) it takes one pose as a 1-D row
    ``(K*2|K*3,)`` or a ``(K, 2|3)`` array; outputs always have one row per
    pose.

    Parameters
    ----------
    parts : object
        The fitted pipeline's arrays and settings, as :func:`compile_pipeline`
        gathers them; build instances with :func:`compile_pipeline`.

    Attributes
    ----------
    classes_ : ndarray
        Class labels, as in the pipeline.
    n_features_in_ : int
        Input columns the pipeline was fitted on.
    feature_names_in_ : ndarray of str or None
        Input column names when fitted on a DataFrame.

    Examples
    --------
    >>> from skcross import compile_pipeline, make_paper_pipeline
    >>> from skcross.datasets import make_crossing_poses
    >>> X, y, _ = make_crossing_poses(60, random_state=0)
    >>> pipe = make_paper_pipeline(hidden_layer_sizes=(8,), max_epochs=1,
    ...                            random_state=0).fit(X, y)
    >>> fast = compile_pipeline(pipe)
    >>> fast.classes_.tolist(), fast.n_features_in_
    (['C', 'LONG', 'NC'], 54)
    >>> fast.predict_proba(X[:2]).shape, fast.transform(X[:2]).shape
    ((2, 3), (2, 18))
    """

    def __init__(self, parts):
        self.classes_ = parts["classes"]
        self.n_features_in_ = int(parts["n_features_in"])
        self.feature_names_in_ = parts["feature_names_in"]
        xy_columns = parts["xy_columns"]
        self._n_gathered = k = xy_columns.shape[0]
        conf = parts["confidence_columns"]
        # one gather per call: x, y of each keypoint, then its confidence
        if conf is None:
            self._columns = xy_columns.ravel()
        else:
            self._columns = np.concatenate([xy_columns.ravel(), np.where(conf < 0, 0, conf)])
        self._has_confidence = conf is not None
        # keypoints without a confidence column (by-name input) count as present
        self._no_conf_column = None if conf is None or (conf >= 0).all() else conf < 0
        # "present" is conf > 0 and conf >= min_confidence: a single comparison
        threshold = parts["min_confidence"]
        self._strict = threshold is None or threshold <= 0
        self._threshold = 0.0 if self._strict else float(threshold)
        self._neck_from_pair = parts["neck_from_pair"]
        self._on_invalid = parts["on_invalid"]
        self._fill_values = parts["fill_values"]
        # (in, out) C-contiguous: x @ W.T on torch's layout is 2x slower for batches
        self._weights_t = [np.ascontiguousarray(w.T) for w in parts["weights"]]
        self._biases = parts["biases"]
        self._halves = [_column_halves(w) for w in self._weights_t]
        self._sweep_forward = True
        self._n_xy = 2 * k
        # the same, as Python lists, for the one-pose path
        self._x_list = xy_columns[:, 0].tolist()
        self._y_list = xy_columns[:, 1].tolist()
        self._conf_list = None if conf is None else conf.tolist()
        self._fill_list = self._fill_values.tolist()

    def __call__(self, X):
        """Same as :meth:`predict`."""
        return self.predict(X)

    def predict(self, X):
        """Predicted label of each pose.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        y_pred : ndarray of shape (n_poses,)
            Labels from ``classes_``.
        """
        return self.classes_[self._logits(X).argmax(axis=1)]

    def predict_proba(self, X):
        """Class probabilities of each pose, in the order of ``classes_``.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        proba : ndarray of shape (n_poses, n_classes)
            Float64 probabilities; rows sum to 1.
        """
        logits = self._logits(X).astype(np.float64)
        logits -= logits.max(axis=1, keepdims=True)
        np.exp(logits, out=logits)
        logits /= logits.sum(axis=1, keepdims=True)
        return logits

    def transform(self, X):
        """Return the MLP's input: selected, normalized and imputed poses.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        X_features : ndarray of shape (n_poses, 18)
            Float64, as the pipeline's ``impute`` step outputs.
        """
        return self._features(self._rows(X), np.float64)

    def _logits(self, X):
        h = self._features(self._rows(X), np.float32)
        one_pose = h.shape[0] == 1
        if one_pose:
            self._sweep_forward = forward = not self._sweep_forward
        last = len(self._weights_t) - 1
        for i, (w_t, b) in enumerate(zip(self._weights_t, self._biases, strict=True)):
            halves = self._halves[i]
            if one_pose and halves is not None:
                # One pose reads every weight once, so a large layer costs its
                # memory traffic. Sweeping its two column halves in alternating
                # order lets back-to-back calls (every pedestrian of a frame)
                # start with the half the previous call left in cache. The
                # 768 x 768 float32 layer (2.4 MB) just exceeds a 2 MB L2.
                out = np.empty((1, w_t.shape[1]), dtype=np.float32)
                for start, stop, part in halves if forward else halves[::-1]:
                    np.matmul(h, part, out=out[:, start:stop])
                h = out
            else:
                h = h @ w_t
            h += b
            if i < last:
                np.maximum(h, 0, out=h)
        return h

    def _rows(self, X):
        """Validated float64 rows ``(n, n_features_in_)``."""
        width = self.n_features_in_
        if type(X) is not np.ndarray or X.ndim != 2 or X.shape[1] != width:
            X = self._reshape(X)
        elif X.dtype != np.float64:
            X = X.astype(np.float64)
        if X.shape[0] == 0:
            raise ValueError("Expected at least one pose; got 0 rows.")
        return X

    def _reshape(self, X):
        if hasattr(X, "iloc"):
            names = self.feature_names_in_
            if names is not None:
                absent = [name for name in names if name not in X.columns]
                if absent:
                    raise ValueError(
                        f"The DataFrame lacks the fitted columns {absent[:10]}"
                        f"{' ...' if len(absent) > 10 else ''}."
                    )
                X = X.loc[:, list(names)]
            # nullable dtypes (pd.NA) become NaN, as scikit-learn's validation does
            X = X.to_numpy(dtype=np.float64, na_value=np.nan)
        X = np.asarray(X, dtype=np.float64)
        width = self.n_features_in_
        if X.ndim == 1 and X.shape[0] == width:
            X = X.reshape(1, width)
        elif X.ndim == 3 or (X.ndim == 2 and X.shape[1] in (2, 3)):
            X = X.reshape(-1 if X.ndim == 3 else 1, X.shape[-2] * X.shape[-1])
        if X.ndim != 2 or X.shape[1] != width:
            raise ValueError(
                f"Expected poses with {width} values each (as in fit), as (n, "
                f"{width}) rows, one ({width},) row, or (n, K, 2|3) keypoints; got "
                f"an array of shape {np.shape(X)}."
            )
        return X

    def _features(self, X, dtype):
        """Selected, normalized, imputed poses as ``dtype``; rejects infinity."""
        if X.shape[0] == 1:
            row = X[0].tolist()
            if _INF in row or -_INF in row:
                raise ValueError(_INF_MESSAGE)
            return np.array([self._features_one(row)], dtype=dtype)
        if np.isinf(X).any():
            raise ValueError(_INF_MESSAGE)
        n, n_xy = X.shape[0], self._n_xy
        gathered = X[:, self._columns]
        xy = gathered[:, :n_xy]
        if self._has_confidence:
            conf = gathered[:, n_xy:]  # NaN compares False: missing
            present = conf > 0 if self._strict else conf >= self._threshold
            if self._no_conf_column is not None:
                present |= self._no_conf_column
            xy.reshape(n, -1, 2)[~present] = np.nan
        if self._neck_from_pair:  # mid-shoulder neck: NaN if either is
            neck = 0.5 * (xy[:, 0:2] + xy[:, 2:4])
            xy = np.concatenate([neck, xy[:, 4:]], axis=1)
        else:
            neck = xy[:, 0:2].copy()
        ys = xy[:, 1::2]
        height = np.fmax.reduce(ys, axis=1) - np.fmin.reduce(ys, axis=1)
        valid = height > 0  # NaN height (no y at all) compares False
        valid &= neck[:, 0] == neck[:, 0]
        valid &= neck[:, 1] == neck[:, 1]
        if not valid.all():
            self._handle_invalid(~valid)
            height[~valid] = 1.0
        features = xy.reshape(n, -1, 2) - neck[:, None, :]
        features /= height[:, None, None]
        features = features.reshape(n, -1)
        if not valid.all():
            features[~valid] = np.nan
        missing = np.isnan(features)
        if missing.any():
            features = np.where(missing, self._fill_values, features)
        return features.astype(dtype, copy=False)

    def _features_one(self, row):
        """One pose with Python floats: the same IEEE operations as the array
        path, without the dozen numpy calls that would cost more than the
        arithmetic (and evict the weights from cache)."""
        nan = float("nan")
        xs = [row[i] for i in self._x_list]
        ys = [row[i] for i in self._y_list]
        if self._conf_list is not None:
            strict, threshold = self._strict, self._threshold
            for j, column in enumerate(self._conf_list):
                if column < 0:  # no confidence column: present
                    continue
                c = row[column]  # NaN compares False: missing
                if not (c > 0 if strict else c >= threshold):
                    xs[j] = ys[j] = nan
        if self._neck_from_pair:  # mid-shoulder neck: NaN if either is
            xs[0:2] = [0.5 * (xs[0] + xs[1])]
            ys[0:2] = [0.5 * (ys[0] + ys[1])]
        neck_x, neck_y = xs[0], ys[0]
        present = [y for y in ys if y == y]
        height = max(present) - min(present) if present else nan
        if not height > 0 or neck_x != neck_x or neck_y != neck_y:
            self._handle_invalid(np.ones(1, dtype=bool))
            return list(self._fill_list)
        features = []
        for x, y in zip(xs, ys, strict=True):
            features.append((x - neck_x) / height)
            features.append((y - neck_y) / height)
        fill = self._fill_list
        return [v if v == v else fill[i] for i, v in enumerate(features)]

    def _handle_invalid(self, invalid):
        what = describe_invalid_poses(invalid)
        if self._on_invalid == "raise":
            raise ValueError(
                f"{what} Drop them, or build the pipeline with "
                "normalize__on_invalid='nan' to impute them instead."
            )
        warnings.warn(f"{what} They are imputed as NaN rows.", InvalidPoseWarning, stacklevel=3)

    def __repr__(self):
        widths = [w.shape[1] for w in self._weights_t]
        return (
            f"CompiledPipeline(n_features_in={self.n_features_in_}, "
            f"layers={[self._weights_t[0].shape[0]] + widths}, "
            f"classes={self.classes_.tolist()})"
        )
