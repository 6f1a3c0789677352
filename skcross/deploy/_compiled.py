"""compile_pipeline: a fitted paper pipeline as a lean numpy predictor.

A fitted :func:`make_paper_pipeline` runs four scikit-learn steps, each
validating its input, and a torch forward; for one pose that bookkeeping
costs far more than the arithmetic. :func:`compile_pipeline` reads out what
the fitted steps learned -- which columns hold the stable keypoints and their
confidences, the imputer's fill values, the network's weights -- into plain
float arrays, and :class:`CompiledPipeline` runs the same computation with a
handful of numpy calls.
"""

import math
from dataclasses import dataclass
from operator import itemgetter

import numpy as np

from .._classes import labels_of
from ..pose._coordinates import NORMALIZED_RANGE, check_coordinates, coordinates_error
from ..pose._input import (
    check_confidence_width,
    check_keypoint_count,
    locate_keypoints,
    pose_frame,
)
from ..pose._invalid import report_invalid_poses
from ..pose._layouts import STABLE_KEYPOINTS, get_layout, layout_columns
from ..pose._rules import (
    BODY_SEGMENTS,
    BOX_COLUMNS,
    HIPS,
    MIN_HEIGHT_RATIO,
    MIN_STABLE_KEYPOINTS,
    NECK_TO_ANKLE,
    TORSO_OFFSET,
    impute,
    missing_keypoints,
    normalize_xy,
    presence_threshold,
    stable_xy,
)

__all__ = [
    "CompiledPipeline",
    "PipelineParts",
    "compile_pipeline",
    "paper_pipeline_parts",
    "parts_from_record",
    "parts_record",
]

_LOW, _HIGH = NORMALIZED_RANGE  # coordinates.check_coordinates, for the one-pose path

_INF = float("inf")
_NAN = float("nan")
_NAN_PAIR = (_NAN, _NAN)
_INF_MESSAGE = "Input X contains infinity; missing keypoints are NaN."


@dataclass(frozen=True, eq=False)
class PipelineParts:
    """What a fitted paper pipeline learned, as plain values.

    Read once by :func:`paper_pipeline_parts`, shared by
    :class:`CompiledPipeline` and :func:`export_onnx` so both read a fitted
    pipeline the same way; the rules they apply to it are
    :mod:`skcross.pose._rules`.

    Attributes
    ----------
    layout : KeypointLayout
        The input's keypoint layout.
    xy_columns : ndarray of int64, shape (n_gathered, 2)
        Input column of the x and y of each gathered keypoint
        (:attr:`~skcross.pose._layouts.LayoutColumns.gathered`).
    confidence_columns : ndarray of int64, shape (n_gathered,), or None
        Input column of each gathered keypoint's confidence, -1 where it has
        none (by-name input); None when the input has no confidences.
    min_confidence : float or None
        The selector's threshold.
    sources : tuple of tuple of int
        For each stable keypoint, the gathered keypoints it is (the midpoint
        of), :attr:`~skcross.pose._layouts.LayoutColumns.sources`.
    on_invalid : {"raise", "nan"}
        The normalizer's choice for unusable poses.
    scale, center : str
        The normalizer's ``scale`` and ``center``.
    box_columns : tuple of int or None
        Input columns of the box's ``ytl`` and ``ybr`` (``scale="box"``).
    fill_values : ndarray of float64, shape (18,), or None
        The imputer's statistics; None for a pipeline without an impute step.
    missing_indicator : bool
        The MLP appends one 0/1 indicator per keypoint (1 where its x or y is
        NaN) and reads that keypoint's x and y as 0, before its first Linear
        layer.
    input_mean, input_scale : ndarray of float32, shape (18,), or None
        A standardizing MLP's statistics (``standardize=True``): its input is
        ``(x - input_mean) / input_scale``, in float32 as the torch module
        computes it, before the missing values are read; None otherwise.
    weights, biases : tuple of ndarray of float32
        The MLP's Linear layers, in torch's ``(out, in)`` layout.
    classes : ndarray
        Class labels.
    n_features_in : int
        Input width the pipeline was fitted on.
    feature_names_in : ndarray of str or None
        Input column names when fitted on a DataFrame.
    coordinates : {"pixels", "normalized"}
        The selector's unit (:func:`~skcross.pose._coordinates.check_coordinates`).
    """

    layout: object
    xy_columns: np.ndarray
    confidence_columns: np.ndarray
    min_confidence: float
    sources: tuple
    on_invalid: str
    scale: str
    center: str
    box_columns: tuple
    fill_values: np.ndarray
    missing_indicator: bool
    input_mean: np.ndarray
    input_scale: np.ndarray
    weights: tuple
    biases: tuple
    classes: np.ndarray
    n_features_in: int
    feature_names_in: np.ndarray = None
    coordinates: str = "pixels"


def paper_pipeline_parts(pipeline):
    """The pieces of a fitted paper pipeline as plain arrays.

    Parameters
    ----------
    pipeline : Pipeline or CompiledPipeline
        A fitted ``select -> normalize -> impute -> mlp`` pipeline as built by
        :func:`make_paper_pipeline`, or ``select -> normalize -> mlp`` whose
        MLP has ``missing_indicator=True``; or a :class:`CompiledPipeline`
        (``load_model()``), whose parts are read out already.

    Returns
    -------
    PipelineParts

    Raises
    ------
    TypeError
        If the pipeline does not have the paper's four steps.
    ValueError
        If a step is configured in a way the compiled form cannot reproduce
        (imputer with an indicator or non-NaN missing marker, a neck other
        than the first keypoint, a network with dropout or other modules).
    """
    if isinstance(pipeline, CompiledPipeline):
        return pipeline._parts
    # imported here, not with the module: a CompiledPipeline read from a model
    # file (load_model()) runs without scikit-learn or torch
    from sklearn.impute import SimpleImputer
    from sklearn.pipeline import Pipeline
    from sklearn.utils.validation import check_is_fitted

    from ..estimators._mlp import PoseMLPClassifier
    from ..pose._normalization import PoseNormalizer
    from ..pose._selection import StablePoseSelector

    if not isinstance(pipeline, Pipeline) or len(pipeline.steps) not in (3, 4):
        raise TypeError(
            "Expected a fitted paper pipeline (select -> normalize -> [impute ->] "
            f"mlp, see make_paper_pipeline); got {pipeline!r}."
        )
    steps = [step for _, step in pipeline.steps]
    selector, normalizer, mlp = steps[0], steps[1], steps[-1]
    imputer = steps[2] if len(steps) == 4 else None
    for step, kind in (
        (selector, StablePoseSelector),
        (normalizer, PoseNormalizer),
        (imputer, SimpleImputer),
        (mlp, PoseMLPClassifier),
    ):
        if step is None:
            continue
        if not isinstance(step, kind):
            raise TypeError(f"Expected a {kind.__name__} in the paper pipeline; got {step!r}.")
        check_is_fitted(step)
    if normalizer.neck_index != 0:
        raise ValueError(
            "Only neck_index=0 (the layout of StablePoseSelector's output) can be "
            f"compiled; got neck_index={normalizer.neck_index}."
        )
    # read as the fitted MLP's parameter once it has one; absent means False
    missing_indicator = bool(getattr(mlp, "missing_indicator", False))
    if imputer is None:
        fill_values = None
        if not missing_indicator:
            raise ValueError(
                "A pipeline without an impute step can be compiled only when its MLP "
                "reads missing values itself (missing_indicator=True); otherwise NaN "
                "features would reach the network."
            )
    else:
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

    columns = selector.layout_columns_  # the layout as the selector's fit resolved it
    names = getattr(selector, "feature_names_in_", None)
    xy_columns, confidence_columns = locate_keypoints(
        columns, columns.gathered, selector.n_features_in_, names
    )

    weights, biases = _linear_layers(mlp.net_.module_)
    if not all(np.isfinite(a).all() for a in weights + biases):
        # with finite inputs (imputed or indicator-coded, never flat) this is the
        # only way to NaN probabilities, which argmax would turn into classes_[0]
        raise ValueError(
            "The MLP has non-finite weights (did training diverge?); it cannot be compiled."
        )
    n_stable = len(STABLE_KEYPOINTS)
    n_inputs = 2 * n_stable + (n_stable if missing_indicator else 0)
    if weights[0].shape[1] != n_inputs:
        raise ValueError(
            f"The MLP's first layer reads {weights[0].shape[1]} inputs; the compiled form "
            f"feeds it {n_inputs} ({2 * n_stable} normalized coordinates"
            f"{f' and {n_stable} missing indicators' if missing_indicator else ''})."
        )
    return PipelineParts(
        layout=columns.layout,
        xy_columns=xy_columns,
        confidence_columns=confidence_columns,
        min_confidence=selector.min_confidence,
        sources=columns.sources,
        on_invalid=normalizer.on_invalid,
        scale=normalizer.scale,
        center=normalizer.center,
        box_columns=(
            tuple(int(list(names).index(c)) for c in BOX_COLUMNS) if selector.box else None
        ),
        fill_values=fill_values,
        missing_indicator=missing_indicator,
        input_mean=_buffer(mlp.net_.module_, "input_mean"),
        input_scale=_buffer(mlp.net_.module_, "input_scale"),
        weights=tuple(weights),
        biases=tuple(biases),
        classes=mlp.classes_.copy(),
        n_features_in=selector.n_features_in_,
        feature_names_in=None if names is None else np.asarray(names, dtype=object),
        coordinates=getattr(selector, "coordinates", "pixels"),
    )


#: The ``format`` of a :class:`PipelineParts` record, and its version.
PARTS_FORMAT = "skcross-compiled-pipeline"
PARTS_VERSION = 1
# the PipelineParts fields stored as arrays (None: absent), the rest are JSON
_ARRAY_FIELDS = ("xy_columns", "confidence_columns", "fill_values", "input_mean", "input_scale")


def parts_record(parts):
    """A :class:`PipelineParts` as plain data: a JSON-serializable description
    and a ``{name: ndarray}`` of its arrays (numeric, never object), which
    :func:`parts_from_record` turns back into the parts.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import make_paper_pipeline
    >>> from skcross.deploy._compiled import (
    ...     CompiledPipeline, paper_pipeline_parts, parts_from_record, parts_record)
    >>> rng = np.random.RandomState(0)
    >>> X, y = rng.uniform(0, 100, (30, 36)), np.array(["C", "NC", "LONG"] * 10)
    >>> pipe = make_paper_pipeline(hidden_layer_sizes=(4,), max_epochs=1,
    ...                            random_state=0).fit(X, y)
    >>> description, arrays = parts_record(paper_pipeline_parts(pipe))
    >>> sorted(arrays)[:3], description["layout"]
    (['bias_0', 'bias_1', 'fill_values'], 'coco18')
    >>> fast = CompiledPipeline(parts_from_record(description, arrays))
    >>> bool(np.allclose(fast.predict_proba(X), pipe.predict_proba(X), atol=1e-5))
    True
    """
    classes = np.asarray(parts.classes)
    if classes.dtype.kind not in "OUiub":
        raise ValueError(f"Class labels of dtype {classes.dtype} cannot be stored.")
    names = parts.feature_names_in
    description = {
        "format": PARTS_FORMAT,
        "format_version": PARTS_VERSION,
        "layout": parts.layout.name,
        "layout_keypoints": list(parts.layout.keypoints),
        "min_confidence": None if parts.min_confidence is None else float(parts.min_confidence),
        "coordinates": parts.coordinates,
        "sources": [[int(i) for i in p] for p in parts.sources],
        "on_invalid": parts.on_invalid,
        "scale": parts.scale,
        "center": parts.center,
        "box_columns": None if parts.box_columns is None else [int(c) for c in parts.box_columns],
        "missing_indicator": bool(parts.missing_indicator),
        "n_layers": len(parts.weights),
        "classes": classes.tolist(),
        "classes_dtype": None if classes.dtype.kind == "O" else classes.dtype.str,
        "n_features_in": int(parts.n_features_in),
        "feature_names_in": None if names is None else [str(n) for n in names],
    }
    arrays = {
        name: np.asarray(getattr(parts, name))
        for name in _ARRAY_FIELDS
        if getattr(parts, name) is not None
    }
    for i, (w, b) in enumerate(zip(parts.weights, parts.biases, strict=True)):
        arrays[f"weight_{i}"], arrays[f"bias_{i}"] = w, b
    return description, arrays


def parts_from_record(description, arrays):
    """The :class:`PipelineParts` of a :func:`parts_record` record, checked.

    Raises
    ------
    ValueError
        If the record is of another format or a newer version, names a layout
        this skcross does not have (or with other keypoints), or its arrays do
        not fit together.
    """
    if description.get("format") != PARTS_FORMAT:
        raise ValueError(f"not a {PARTS_FORMAT} record.")
    version = description.get("format_version")
    if not isinstance(version, int) or version > PARTS_VERSION:
        raise ValueError(
            f"compiled-pipeline format version {version!r}; this skcross reads up to "
            f"{PARTS_VERSION}: upgrade skcross."
        )
    try:
        layout = get_layout(description["layout"])
        if list(layout.keypoints) != description["layout_keypoints"]:
            raise ValueError(f"layout {layout.name!r} has other keypoints here")
        n_layers = int(description["n_layers"])
        weights = tuple(np.asarray(arrays[f"weight_{i}"], np.float32) for i in range(n_layers))
        biases = tuple(np.asarray(arrays[f"bias_{i}"], np.float32) for i in range(n_layers))
        dtype = description["classes_dtype"]
        classes = np.asarray(description["classes"], dtype=object if dtype is None else dtype)
        names = description["feature_names_in"]
        parts = PipelineParts(
            layout=layout,
            xy_columns=np.asarray(arrays["xy_columns"], dtype=np.int64),
            confidence_columns=_int_array(arrays.get("confidence_columns")),
            min_confidence=description["min_confidence"],
            # records written before the selector had a unit read pixels
            coordinates=description.get("coordinates", "pixels"),
            sources=tuple(tuple(int(i) for i in p) for p in description["sources"]),
            on_invalid=description["on_invalid"],
            scale=description["scale"],
            center=description["center"],
            box_columns=None
            if description["box_columns"] is None
            else tuple(description["box_columns"]),
            fill_values=_float_array(arrays.get("fill_values"), np.float64),
            missing_indicator=bool(description["missing_indicator"]),
            input_mean=_float_array(arrays.get("input_mean"), np.float32),
            input_scale=_float_array(arrays.get("input_scale"), np.float32),
            weights=weights,
            biases=biases,
            classes=classes,
            n_features_in=int(description["n_features_in"]),
            feature_names_in=None if names is None else np.asarray(names, dtype=object),
        )
    except (KeyError, TypeError) as error:
        raise ValueError(f"an incomplete compiled-pipeline record ({error!r}).") from None
    _check_parts(parts)
    return parts


def _int_array(values):
    return None if values is None else np.asarray(values, dtype=np.int64)


def _float_array(values, dtype):
    return None if values is None else np.asarray(values, dtype=dtype)


def _check_parts(parts):
    """Shapes that fit together: every column read exists, the layers chain."""
    width = parts.n_features_in
    columns = [parts.xy_columns.ravel()]
    if parts.confidence_columns is not None:
        columns.append(parts.confidence_columns[parts.confidence_columns >= 0])
    if parts.box_columns is not None:
        columns.append(np.asarray(parts.box_columns))
    read = np.concatenate(columns)
    if read.size and (read.min() < 0 or read.max() >= width):
        raise ValueError(f"it reads input columns outside its {width} features.")
    n_stable = len(STABLE_KEYPOINTS)
    fan_in = 2 * n_stable + (n_stable if parts.missing_indicator else 0)
    for w, b in zip(parts.weights, parts.biases, strict=True):
        if w.ndim != 2 or w.shape[1] != fan_in or b.shape != (w.shape[0],):
            raise ValueError("its network's layers do not fit together.")
        fan_in = w.shape[0]
    if fan_in != len(parts.classes):
        raise ValueError(f"its network gives {fan_in} outputs for {len(parts.classes)} classes.")
    for name in ("fill_values", "input_mean", "input_scale"):
        values = getattr(parts, name)
        if values is not None and values.shape != (2 * n_stable,):
            raise ValueError(f"its {name} are not {2 * n_stable} values.")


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


def _buffer(module, name):
    """A standardizing PoseMLP's statistics as float32, or None."""
    if not getattr(module, "standardize", False):
        return None
    return getattr(module, name).detach().cpu().numpy().astype(np.float32)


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

    Built by :func:`compile_pipeline`, or read from a model file by
    ``load_model(path, kind="predictor")`` (numpy alone: neither scikit-learn
    nor torch is imported); calling it is :meth:`predict`.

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
    layout_ : str
        The keypoint layout of the poses it reads.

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
        self._parts = parts  # for export_onnx
        self.classes_ = parts.classes
        self.n_features_in_ = int(parts.n_features_in)
        self.feature_names_in_ = parts.feature_names_in
        self._resolved = layout_columns(parts.layout)
        self.layout_ = parts.layout.name
        xy_columns = parts.xy_columns
        conf = parts.confidence_columns
        # one gather per call: x, y of each keypoint, then its confidence
        if conf is None:
            self._columns = xy_columns.ravel()
        else:
            self._columns = np.concatenate([xy_columns.ravel(), np.where(conf < 0, 0, conf)])
        self._has_confidence = conf is not None
        # keypoints without a confidence column (by-name input) count as present
        self._no_conf_column = None if conf is None or (conf >= 0).all() else conf < 0
        self._min_confidence = parts.min_confidence
        self._pixels = parts.coordinates == "pixels"
        self._sources = parts.sources
        self._on_invalid = parts.on_invalid
        self._scale = parts.scale
        self._center = parts.center
        self._body_scale = parts.scale == "body"
        self._hip_center = parts.center == "neck_or_hips"
        self._box_columns = parts.box_columns
        self._fill_values = parts.fill_values
        self._missing_indicator = parts.missing_indicator
        self._input_mean, self._input_scale = parts.input_mean, parts.input_scale
        # (in, out) C-contiguous: x @ W.T on torch's layout is 2x slower for batches
        self._weights_t = [np.ascontiguousarray(w.T) for w in parts.weights]
        self._biases = list(parts.biases)
        self._n_xy = 2 * xy_columns.shape[0]
        # the last layer has no ReLU
        self._hidden = list(zip(self._weights_t[:-1], self._biases[:-1], strict=True))
        self._last = self._weights_t[-1], self._biases[-1]
        # the same, as Python values, for the one-pose path
        strict, threshold = presence_threshold(parts.min_confidence)
        # c > 0 is c >= the smallest positive float: one comparison either way
        self._lowest_present = math.ulp(0.0) if strict else threshold
        # a keypoint without a confidence reads the +inf appended to the row
        none = np.full(len(xy_columns), -1) if conf is None else conf
        self._get_x, self._get_y, self._get_c = (
            itemgetter(*columns.tolist()) for columns in (xy_columns[:, 0], xy_columns[:, 1], none)
        )
        # the stable keypoints: gathered ones, or the midpoints of two, appended
        # after the gathered in this order; picked by position
        self._midpoint_sources = [p for p in parts.sources if len(p) == 2]
        position = {p: len(xy_columns) + i for i, p in enumerate(self._midpoint_sources)}
        self._pick_stable = itemgetter(*(position.get(p, p[0]) for p in parts.sources))
        n_features = 2 * len(parts.sources)
        self._fill_list = (
            [_NAN] * n_features if self._fill_values is None else self._fill_values.tolist()
        )
        self._min_present = min(MIN_STABLE_KEYPOINTS, len(STABLE_KEYPOINTS))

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
            Labels from ``classes_``. A pose that is not usable gets the
            pipeline's label for it too (the robust pipeline's for "no
            keypoint", the paper pipeline's for the imputed pose) and an
            :class:`~skcross.InvalidPoseWarning` that says so; :meth:`usable_mask`
            is False for it.
        """
        return labels_of(self._logits(X), self.classes_)

    def usable_mask(self, X):
        """Which poses a prediction can be trusted on.

        The poses the normalizer normalizes, by :func:`skcross.usable_mask`'s rule.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        usable : ndarray of bool of shape (n_poses,)
            True where the pose is usable.
        """
        return self._batch_features(self._rows(X), np.float64)[1] == 0

    def usable_and_proba(self, X):
        """The usable mask and the class probabilities, from one normalization.

        What :meth:`usable_mask` and :meth:`predict_proba` give (``skcross
        predict`` reads both), each pose normalized once, without an
        :class:`~skcross.InvalidPoseWarning`: the mask counts the unusable poses.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses, as :meth:`predict_proba` takes them.

        Returns
        -------
        usable : ndarray of bool of shape (n_poses,)
            :meth:`usable_mask`'s answer.
        proba : ndarray of shape (n_poses, n_classes)
            :meth:`predict_proba`'s rows; an unusable pose's are NaN when the
            pipeline's normalizer refuses it (``on_invalid="raise"``).

        Examples
        --------
        >>> import numpy as np
        >>> from skcross import load_model
        >>> usable, proba = load_model().usable_and_proba(np.full((2, 51), np.nan))
        >>> usable.tolist(), proba.shape  # nobody there
        ([False, False], (2, 3))
        """
        features, reason = self._batch_features(self._rows(X), np.float32)
        usable = reason == 0
        if self._on_invalid != "raise":
            return usable, _softmax(self._forward(features))
        # the normalizer refuses the unusable poses: the network reads the usable ones alone
        proba = np.full((len(usable), len(self.classes_)), np.nan)
        if usable.any():
            proba[usable] = _softmax(self._forward(features[usable]))
        return usable, proba

    def _box_height(self, X):
        if self._box_columns is None:
            return None
        top, bottom = self._box_columns
        return X[:, bottom] - X[:, top]

    def predict_proba(self, X):
        """Class probabilities of each pose, in the order of ``classes_``.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        proba : ndarray of shape (n_poses, n_classes)
            Float64 probabilities; rows sum to 1 (an unusable pose's are the
            pipeline's for it, see :meth:`predict`).
        """
        return _softmax(self._logits(X))

    def score(self, X, y, sample_weight=None):
        """Mean accuracy of :meth:`predict` on ``X`` against ``y``.

        As scikit-learn classifiers' ``score`` (``accuracy_score``), without
        importing scikit-learn.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).
        y : array-like of shape (n_poses,)
            True labels.
        sample_weight : array-like of shape (n_poses,), optional
            Weight of each pose.

        Returns
        -------
        score : float
            The (weighted) share of poses whose label is ``y``'s.
        """
        y_pred = self.predict(X)
        y = np.asarray(y)
        if y.shape != y_pred.shape:
            raise ValueError(
                f"y must have one label per pose ({len(y_pred)},); got shape {y.shape}."
            )
        weights = None if sample_weight is None else np.asarray(sample_weight, dtype=float)
        if weights is not None and weights.shape != y.shape:
            raise ValueError(
                f"sample_weight must have one weight per pose ({len(y)},); got shape "
                f"{weights.shape}."
            )
        return float(np.average(y_pred == y, weights=weights))

    def transform(self, X):
        """Return the MLP's input: selected, normalized and imputed poses.

        Parameters
        ----------
        X : array-like or DataFrame
            Raw poses (see the class description for accepted shapes).

        Returns
        -------
        X_features : ndarray of shape (n_poses, 18)
            Float64, as the pipeline's ``impute`` step outputs (or its
            ``normalize`` step, without an impute step).
        """
        return self._features(self._rows(X), np.float64)

    def _logits(self, X):
        return self._forward(self._features(self._rows(X), np.float32))

    def _forward(self, h):
        """The network's logits of the features ``h`` (float32)."""
        if self._input_mean is not None:  # the module's own float32 arithmetic
            h = (h - self._input_mean) / self._input_scale
        if self._missing_indicator:  # 1 per keypoint whose x or y is NaN; its x, y -> 0
            missing = np.isnan(h).reshape(len(h), -1, 2).any(axis=2)
            pairs = np.repeat(missing, 2, axis=1)
            h = np.concatenate(
                [np.where(pairs, np.float32(0), h), missing.astype(np.float32)], axis=1
            )
        for w_t, b in self._hidden:
            h = h @ w_t
            h += b
            np.maximum(h, 0, out=h)
        w_t, b = self._last
        h = h @ w_t
        h += b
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
        if hasattr(X, "iloc") and not hasattr(X, "columns"):  # a Series: one row
            X = X.to_frame().T
        if hasattr(X, "iloc"):
            names = self.feature_names_in_
            X = pose_frame(
                X,
                self._resolved,
                feature_names=names,
                n_features=None if names is not None else self.n_features_in_,
            )
            if hasattr(X, "iloc"):
                # nullable dtypes (pd.NA) become NaN, as scikit-learn's validation does
                X = X.to_numpy(dtype=np.float64, na_value=np.nan)
        X = np.asarray(X, dtype=np.float64)
        width = self.n_features_in_
        if X.ndim == 1 and X.shape[0] == width:
            X = X.reshape(1, width)
        elif X.ndim == 3 or (X.ndim == 2 and X.shape[1] in (2, 3)):
            if self.feature_names_in_ is None:
                check_keypoint_count(X.shape, self._resolved.layout)
            X = X.reshape(-1 if X.ndim == 3 else 1, X.shape[-2] * X.shape[-1])
        if X.ndim == 2:
            check_confidence_width(X.shape[1], width, self._resolved.layout)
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
            total = sum(row)  # finite: no infinity in the row (one C loop, not two)
            if total - total != 0 and (_INF in row or -_INF in row):
                raise ValueError(_INF_MESSAGE)
            row.append(_INF)  # the confidence of a keypoint without one
            features, reason = self._features_one(row)
            if reason:
                report_invalid_poses([reason], self._on_invalid)
            return np.array([features], dtype=dtype)
        features, reason = self._batch_features(X, dtype)
        report_invalid_poses(reason, self._on_invalid)
        return features

    def _batch_features(self, X, dtype):
        """:meth:`_features` of many poses and their unusable reasons, unreported."""
        if np.isinf(X).any():
            raise ValueError(_INF_MESSAGE)
        features, reason = normalize_xy(
            self._stable(X), scale=self._scale, center=self._center, box_height=self._box_height(X)
        )
        features = features.reshape(X.shape[0], -1)
        if self._fill_values is not None:
            features = impute(features, self._fill_values)
        return features.astype(dtype, copy=False), reason

    def _stable(self, X):
        """The 9 stable keypoints ``(n, 9, 2)``, NaN where missing."""
        n, n_xy = X.shape[0], self._n_xy
        gathered = X[:, self._columns]
        xy = gathered[:, :n_xy].reshape(n, -1, 2)
        conf = None
        if self._has_confidence:
            conf = gathered[:, n_xy:]
            if self._no_conf_column is not None:
                conf[:, self._no_conf_column] = _INF
        xy[missing_keypoints(xy, conf, self._min_confidence)] = np.nan
        check_coordinates(xy, "pixels" if self._pixels else "normalized")
        return stable_xy(xy, self._sources)

    def _features_one(self, row):
        """One pose with Python floats, and its unusable reason (0: usable): the
        rules of :mod:`skcross.pose._rules` as the same IEEE operations as the
        array path, without the dozen numpy calls that would cost more than the
        arithmetic (and evict the weights from cache)."""
        low = self._lowest_present
        # rules.missing_keypoints: NaN compares False (missing); no confidence
        # (+inf) at exactly (0, 0) is missing; NaN is truthy
        gathered = [
            (x, y) if c >= low and (c != _INF or x or y) else _NAN_PAIR
            for x, y, c in zip(self._get_x(row), self._get_y(row), self._get_c(row), strict=True)
        ]
        # coordinates.check_coordinates, on the gathered keypoints: some
        # coordinate present, none outside the 0..1 range (NaN is neither)
        if self._pixels and not any(
            x < _LOW or x > _HIGH or y < _LOW or y > _HIGH for x, y in gathered
        ):
            if any(x == x or y == y for x, y in gathered):
                raise ValueError(coordinates_error())
        # rules.stable_xy: a midpoint is NaN if either source is
        midpoints = [
            (0.5 * (gathered[a][0] + gathered[b][0]), 0.5 * (gathered[a][1] + gathered[b][1]))
            for a, b in self._midpoint_sources
        ]
        pts = self._pick_stable(gathered + midpoints)
        present_y = [y for _, y in pts if y == y]
        height = max(present_y) - min(present_y) if present_y else -_INF
        present_x = [x for x, _ in pts if x == x]
        width = max(present_x) - min(present_x) if present_x else -_INF
        if self._body_scale:  # rules.body_scale, in the same order
            total = ratios = 0.0
            for a, b, ratio in BODY_SEGMENTS:
                dx, dy = pts[a][0] - pts[b][0], pts[a][1] - pts[b][1]
                length = math.sqrt(dx * dx + dy * dy)
                if length == length:
                    total += length
                    ratios += ratio
            size = total / ratios * NECK_TO_ANKLE if ratios > 0 else _NAN
        elif self._box_columns is not None:
            size = row[self._box_columns[1]] - row[self._box_columns[0]]
        else:
            size = height
        neck_x, neck_y = pts[0]
        if self._hip_center and (neck_x != neck_x or neck_y != neck_y):
            (ax, ay), (bx, by) = pts[HIPS[0]], pts[HIPS[1]]
            neck_x = 0.5 * (ax + bx)
            neck_y = 0.5 * (ay + by) - TORSO_OFFSET * size
        # rules.unusable_reason, checked in the same order
        if neck_x != neck_x or neck_y != neck_y:
            return self._fill_list, 1
        if len([x for x, y in pts if x == x and y == y]) < self._min_present:
            return self._fill_list, 2
        if not (height > 0 and height >= MIN_HEIGHT_RATIO * width):
            return self._fill_list, 3
        if not 0 < size < _INF:
            return self._fill_list, 4
        features = [v for x, y in pts for v in ((x - neck_x) / size, (y - neck_y) / size)]
        if math.isnan(sum(features)):  # rules.impute: NaN takes its column's fill value
            features = [v if v == v else f for v, f in zip(features, self._fill_list, strict=True)]
        return features, 0

    def __repr__(self):
        widths = [w.shape[1] for w in self._weights_t]
        return (
            f"CompiledPipeline(n_features_in={self.n_features_in_}, "
            f"layers={[self._weights_t[0].shape[0]] + widths}, "
            f"classes={self.classes_.tolist()})"
        )


def _softmax(logits):
    """Float64 probabilities of each row of ``logits``."""
    proba = logits.astype(np.float64)
    proba -= proba.max(axis=1, keepdims=True)
    np.exp(proba, out=proba)
    proba /= proba.sum(axis=1, keepdims=True)
    return proba
