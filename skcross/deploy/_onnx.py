"""export_onnx: a fitted paper pipeline as one ONNX graph.

The graph is built node by node with ``onnx.helper`` rather than traced from
torch: it depends on nothing but ``onnx`` (no ``onnxscript`` for torch's
dynamo exporter, no deprecated TorchScript exporter), and every step of the
pipeline is spelled out where it can be read.
"""

import numpy as np

from ..pose._layouts import STABLE_KEYPOINTS
from ..pose._rules import (
    BODY_SEGMENTS,
    HIPS,
    MIN_HEIGHT_RATIO,
    MIN_STABLE_KEYPOINTS,
    NECK_TO_ANKLE,
    TORSO_OFFSET,
    presence_threshold,
)
from ._compiled import paper_pipeline_parts

__all__ = ["export_onnx"]

#: ONNX operator set of the exported graph. 17 keeps ``ReduceMax``'s axes an
#: attribute and runs on onnxruntime >= 1.13.
ONNX_OPSET = 17
# IR version 8 is what onnxruntime >= 1.13 reads for opset 17
_IR_VERSION = 8
_DOUBLE = 11  # onnx.TensorProto.DOUBLE, without importing onnx at module import
# the graph works on the stable keypoints' x, y pairs after the selection
_N_STABLE = len(STABLE_KEYPOINTS)


def export_onnx(pipeline, path=None, *, input_dtype="float32"):
    """Export a fitted paper pipeline as one ONNX graph.

    The graph does every step of ``pipeline.predict_proba``, by the rules of
    :mod:`skcross.pose._rules`: it gathers the stable keypoints from the raw
    pose row, marks a keypoint missing when its confidence is 0, NaN or below
    ``min_confidence`` (or its coordinate is NaN), centres the pose at the
    neck (or its hips, ``normalize__center="neck_or_hips"``) and divides by
    the normalizer's scale (``max(y) - min(y)`` over the present keypoints,
    the body estimate, or the box height), fills missing values with the
    imputer's statistics (or, for an MLP with ``missing_indicator=True`` and
    no impute step, standardizes them first when the MLP does
    (``standardize=True``), reads a keypoint with a missing coordinate as
    missing as a whole, zeroes it and appends the indicators), and runs the
    MLP and a softmax. An AV stack can run it with
    onnxruntime, without Python or scikit-learn.

    Graph interface (operator set 17, IR version 8, batch size free):

    - input ``poses``: ``(N, n_features_in_)`` raw rows as the pipeline was
      fitted on (``x, y[, c]`` per keypoint of the layout; for a pipeline
      fitted on a DataFrame, its keypoint columns ``feature_names_in_`` in
      that order, metadata columns left out);
    - output ``label``: ``(N,)`` the predicted class (strings when the
      classes are strings);
    - output ``probabilities``: ``(N, n_classes)`` float32, in the order of
      ``pipeline.classes_``;
    - output ``normalizable``: ``(N,)`` bool, whether the pose is *usable*
      and so normalized -- exactly :func:`skcross.usable_mask`: its centre
      is present, at least 4 of its stable keypoints are present, it is not
      flat (``max(y) - min(y)`` above 0 and at least 1 % of
      ``max(x) - min(x)``) and its scale is a positive finite number. (The
      name is kept from when it checked only the centre and the scale.) An
      unusable pose comes out as an all-missing pose, imputed or
      indicator-coded (as with ``normalize__on_invalid="nan"``); a graph
      cannot raise, so where the pipeline would raise (``on_invalid="raise"``)
      the caller must check this output.

    The preprocessing runs in float64 and the MLP in float32, as in the
    pipeline, so the probabilities match ``pipeline.predict_proba`` to about
    ``1e-6``. Missing keypoints are NaN coordinates or a confidence of 0 /
    NaN / below ``min_confidence``, as in the pipeline; infinite values,
    which the pipeline rejects, are not checked by the graph.

    Parameters
    ----------
    pipeline : Pipeline or CompiledPipeline
        A fitted pipeline from :func:`make_paper_pipeline` (or
        :func:`make_robust_pipeline`), or its :class:`CompiledPipeline`, as
        ``load_model()`` gives it.
    path : str or path-like, optional
        Where to write the model; it is returned either way.
    input_dtype : {"float32", "float64"}, default="float32"
        Element type of ``poses``.

    Returns
    -------
    model : onnx.ModelProto
        The graph (also written to ``path`` when given).

    Raises
    ------
    ImportError
        When ``onnx`` is not installed (``pip install skcross[export]``).

    See Also
    --------
    compile_pipeline : The same computation as a numpy callable.

    Examples
    --------
    >>> import numpy as np, onnxruntime
    >>> from skcross import export_onnx, make_paper_pipeline
    >>> rng = np.random.RandomState(0)
    >>> X = rng.uniform(0, 100, (60, 36))
    >>> y = np.array(["C", "NC", "LONG"] * 20)
    >>> pipe = make_paper_pipeline(hidden_layer_sizes=(8, 8), max_epochs=2,
    ...                            random_state=0).fit(X, y)
    >>> model = export_onnx(pipe)
    >>> session = onnxruntime.InferenceSession(model.SerializeToString())
    >>> label, proba, ok = session.run(None, {"poses": X[:2].astype(np.float32)})
    >>> label.tolist() == pipe.predict(X[:2]).tolist()
    True
    """
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            "export_onnx needs the 'onnx' package: pip install 'skcross[export]'."
        ) from exc
    if input_dtype not in ("float32", "float64"):
        raise ValueError(f"input_dtype must be 'float32' or 'float64'; got {input_dtype!r}.")

    parts = paper_pipeline_parts(pipeline)
    graph = _GraphBuilder(helper, numpy_helper, TensorProto)
    rows = graph.node("Cast", ["poses"], to=TensorProto.DOUBLE)
    xy = _select(graph, rows, parts)
    features, valid = _normalize(graph, xy, parts, rows)
    features = _impute(graph, features, parts)
    features = _standardize(graph, features, parts, TensorProto)
    _mlp(graph, _missing_indicator(graph, features, parts), parts, TensorProto)
    graph.node(
        "Squeeze", [valid, graph.const(np.array([1], dtype=np.int64))], output="normalizable"
    )
    model = _model(graph, parts, input_dtype, helper, TensorProto)
    onnx.checker.check_model(model)
    if path is not None:
        onnx.save(model, path)
    return model


def _select(graph, rows, parts):
    """The stable keypoints' ``x, y`` ``(N, 18)``, NaN where missing
    (:func:`~skcross.pose._rules.missing_mask`, then
    :func:`~skcross.pose._rules.stable_xy`)."""
    xy = graph.node("Gather", [rows, graph.const(parts.xy_columns.ravel())], axis=1)
    conf_columns = parts.confidence_columns
    if conf_columns is not None:  # confidences repeated per coordinate
        conf = graph.node(
            "Gather", [rows, graph.const(np.repeat(np.maximum(conf_columns, 0), 2))], axis=1
        )
        strict, threshold = presence_threshold(parts.min_confidence)
        # one comparison, as in the rule; NaN compares False: missing
        compare = "Greater" if strict else "GreaterOrEqual"
        present = graph.node(compare, [conf, graph.const(np.float64(threshold))])
        if (conf_columns < 0).any():  # by-name input without some "<kp>_c" columns
            present = graph.node("Or", [present, graph.const(np.repeat(conf_columns < 0, 2))])
        xy = graph.node("Where", [present, xy, graph.const(np.float64(np.nan))])
    xy = _origin_missing(graph, xy, len(parts.xy_columns), conf_columns)
    if all(len(p) == 1 for p in parts.sources) and [p[0] for p in parts.sources] == list(
        range(len(parts.xy_columns))
    ):
        return xy
    columns = []
    for p in parts.sources:  # a midpoint is NaN if either source is
        if len(p) == 1:
            columns.append(graph.slice(xy, 2 * p[0], 2 * p[0] + 2))
        else:
            pair = [graph.slice(xy, 2 * i, 2 * i + 2) for i in p]
            columns.append(
                graph.node("Mul", [graph.node("Add", pair), graph.const(np.float64(0.5))])
            )
    return graph.node("Concat", columns, axis=1)


def _origin_missing(graph, xy, n_keypoints, conf_columns):
    """``xy`` ``(N, 2k)`` with each keypoint that has no confidence and lies at
    exactly (0, 0) NaN (:func:`~skcross.pose._rules.missing_keypoints`)."""
    only = None if conf_columns is None else np.asarray(conf_columns) < 0
    if only is not None and not only.any():
        return xy
    zero = graph.const(np.float64(0.0))
    x_zero, y_zero = (graph.node("Equal", [graph.axis(xy, i, n_keypoints), zero]) for i in (0, 1))
    origin = graph.node("And", [x_zero, y_zero])  # (N, k)
    if only is not None:  # a keypoint with a confidence: the confidence decides
        origin = graph.node("And", [origin, graph.const(only)])
    pairs = graph.node(
        "Gather", [origin, graph.const(np.repeat(np.arange(n_keypoints), 2))], axis=1
    )
    return graph.node("Where", [pairs, graph.const(np.float64(np.nan)), xy])


def _range(graph, values):
    """``max - min`` over the non-NaN columns of each row, ``(N, 1)``; -inf if none."""
    nan = graph.node("IsNaN", [values])
    high = graph.node("Where", [nan, graph.const(np.float64(-np.inf)), values])
    low = graph.node("Where", [nan, graph.const(np.float64(np.inf)), values])
    top = graph.node("ReduceMax", [high], axes=[1], keepdims=1)
    return graph.node("Sub", [top, graph.node("ReduceMin", [low], axes=[1], keepdims=1)])


def _body_scale(graph, xy):
    """:func:`~skcross.pose._rules.body_scale`, summed in the same order."""
    zero = graph.const(np.float64(0.0))
    total = ratios = None
    for a, b, ratio in BODY_SEGMENTS:
        dx = graph.node(
            "Sub", [graph.slice(xy, 2 * a, 2 * a + 1), graph.slice(xy, 2 * b, 2 * b + 1)]
        )
        dy = graph.node(
            "Sub", [graph.slice(xy, 2 * a + 1, 2 * a + 2), graph.slice(xy, 2 * b + 1, 2 * b + 2)]
        )
        squared = graph.node("Add", [graph.node("Mul", [dx, dx]), graph.node("Mul", [dy, dy])])
        length = graph.node("Sqrt", [squared])
        missing = graph.node("IsNaN", [length])
        length = graph.node("Where", [missing, zero, length])
        here = graph.node("Where", [missing, zero, graph.const(np.float64(ratio))])
        total = length if total is None else graph.node("Add", [total, length])
        ratios = here if ratios is None else graph.node("Add", [ratios, here])
    quotient = graph.node("Div", [total, ratios])  # NaN (0 / 0) without segments
    return graph.node("Mul", [quotient, graph.const(np.float64(NECK_TO_ANKLE))])


def _normalize(graph, xy, parts, rows):
    """:func:`~skcross.pose._rules.normalize_xy`: centred, divided by the
    scale; rows of unusable poses all NaN; and the ``(N, 1)`` usable mask
    (:func:`~skcross.pose._rules.unusable_reason`)."""
    n_keypoints = _N_STABLE
    xs, ys = (graph.axis(xy, axis, n_keypoints) for axis in (0, 1))
    height, width = _range(graph, ys), _range(graph, xs)
    # keypoints with both coordinates present, (N, 1)
    missing = graph.node("Or", [graph.node("IsNaN", [xs]), graph.node("IsNaN", [ys])])
    present = graph.node("Cast", [graph.node("Not", [missing])], to=_DOUBLE)
    n_present = graph.node(
        "ReduceSum", [present, graph.const(np.array([1], dtype=np.int64))], keepdims=1
    )
    if parts.box_columns is not None:  # ybr - ytl
        top, bottom = (graph.slice(rows, c, c + 1) for c in parts.box_columns)
        size = graph.node("Sub", [bottom, top])
    elif parts.scale == "body":
        size = _body_scale(graph, xy)
    else:
        size = height
    neck = graph.slice(xy, 0, 2)
    # x + y is NaN when either is (inputs are finite or NaN)
    neck_nan = graph.node("IsNaN", [graph.node("ReduceSum", [neck, graph.const(np.array([1]))])])
    if parts.center == "neck_or_hips":
        a, b = HIPS
        hips = graph.node("Add", [graph.slice(xy, 2 * i, 2 * i + 2) for i in (a, b)])
        mid_hip = graph.node("Mul", [hips, graph.const(np.float64(0.5))])
        # mid-hip moved up by TORSO_OFFSET times the scale
        offset = graph.node("Mul", [graph.const(np.float64(TORSO_OFFSET)), size])
        estimate_y = graph.node("Sub", [graph.slice(mid_hip, 1, 2), offset])
        estimate = graph.node("Concat", [graph.slice(mid_hip, 0, 1), estimate_y], axis=1)
        neck = graph.node("Where", [neck_nan, estimate, neck])
        neck_nan = graph.node(
            "IsNaN", [graph.node("ReduceSum", [neck, graph.const(np.array([1]))])]
        )
    min_height = graph.node("Mul", [graph.const(np.float64(MIN_HEIGHT_RATIO)), width])
    checks = [
        graph.node("Not", [neck_nan]),
        graph.node(
            "GreaterOrEqual",
            [n_present, graph.const(np.float64(min(MIN_STABLE_KEYPOINTS, n_keypoints)))],
        ),
        graph.node("Greater", [height, graph.const(np.float64(0.0))]),
        graph.node("GreaterOrEqual", [height, min_height]),
        graph.node("Greater", [size, graph.const(np.float64(0.0))]),
        graph.node("Less", [size, graph.const(np.float64(np.inf))]),
    ]
    valid = checks[0]
    for check in checks[1:]:
        valid = graph.node("And", [valid, check])  # (N, 1)
    safe_size = graph.node("Where", [valid, size, graph.const(np.float64(1.0))])
    neck_tiled = graph.node("Tile", [neck, graph.const(np.array([1, n_keypoints], dtype=np.int64))])
    normalized = graph.node("Div", [graph.node("Sub", [xy, neck_tiled]), safe_size])
    normalized = graph.node("Where", [valid, normalized, graph.const(np.float64(np.nan))])
    return normalized, valid


def _impute(graph, features, parts):
    """:func:`~skcross.pose._rules.impute`: missing values (and so every value
    of a non-normalizable pose) get the fill values."""
    if parts.fill_values is None:
        return features
    missing = graph.node("IsNaN", [features])
    return graph.node("Where", [missing, graph.const(parts.fill_values), features])


def _standardize(graph, features, parts, tensor_proto):
    """A standardizing MLP's ``(x - input_mean) / input_scale``, in float32 as
    the torch module computes it (back in float64, exactly, for the next steps)."""
    if parts.input_mean is None:
        return features
    h = graph.node("Cast", [features], to=tensor_proto.FLOAT)
    h = graph.node("Sub", [h, graph.const(parts.input_mean)])
    h = graph.node("Div", [h, graph.const(parts.input_scale)])
    return graph.node("Cast", [h], to=_DOUBLE)


def _missing_indicator(graph, features, parts):
    """The MLP's own handling of missing values, when it has one: one 0/1
    indicator per keypoint whose x or y is NaN, and that keypoint's x, y -> 0
    (after a standardizing MLP's own standardization)."""
    if not parts.missing_indicator:
        return features
    nan = graph.node("IsNaN", [features])
    missing = graph.node("Or", [graph.axis(nan, 0, _N_STABLE), graph.axis(nan, 1, _N_STABLE)])
    pairs = graph.node("Gather", [missing, graph.const(np.repeat(np.arange(_N_STABLE), 2))], axis=1)
    zeroed = graph.node("Where", [pairs, graph.const(np.float64(0.0)), features])
    indicator = graph.node("Cast", [missing], to=_DOUBLE)
    return graph.node("Concat", [zeroed, indicator], axis=1)


def _mlp(graph, features, parts, tensor_proto):
    """The MLP and a softmax in float32 like the torch module: outputs
    ``probabilities`` and ``label``."""
    h = graph.node("Cast", [features], to=tensor_proto.FLOAT)
    last = len(parts.weights) - 1
    for i, (w, b) in enumerate(zip(parts.weights, parts.biases, strict=True)):
        h = graph.node("Gemm", [h, graph.const(w), graph.const(b)], transB=1)
        if i < last:
            h = graph.node("Relu", [h])
    graph.node("Softmax", [h], axis=1, output="probabilities")
    best = graph.node("ArgMax", [h], axis=1, keepdims=0)
    graph.node("Gather", [graph.const(_label_array(parts.classes)), best], output="label")


def _model(graph, parts, input_dtype, helper, tensor_proto):
    """The graph's interface and metadata around its nodes."""
    elem = tensor_proto.FLOAT if input_dtype == "float32" else tensor_proto.DOUBLE
    labels = _label_array(parts.classes)
    label_elem = (
        tensor_proto.STRING
        if labels.dtype == object
        else helper.np_dtype_to_tensor_dtype(labels.dtype)
    )
    classes = parts.classes
    model_graph = helper.make_graph(
        graph.nodes,
        "skcross_paper_pipeline",
        [helper.make_tensor_value_info("poses", elem, ["N", parts.n_features_in])],
        [
            helper.make_tensor_value_info("label", label_elem, ["N"]),
            helper.make_tensor_value_info("probabilities", tensor_proto.FLOAT, ["N", len(classes)]),
            helper.make_tensor_value_info("normalizable", tensor_proto.BOOL, ["N"]),
        ],
        initializer=graph.initializers,
    )
    model = helper.make_model(
        model_graph,
        opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
        producer_name="skcross",
        ir_version=_IR_VERSION,
    )
    model.doc_string = (
        "skcross paper pipeline: select -> normalize -> impute -> MLP -> softmax; "
        f"classes {[str(c) for c in classes]}"
    )
    return model


def _label_array(classes):
    classes = np.asarray(classes)
    if classes.dtype.kind in "OUS":
        return np.array([str(c).encode() for c in classes], dtype=object)
    if classes.dtype.kind == "b":  # bool labels stay bool
        return classes.astype(bool)
    if classes.dtype.kind in "iu":
        return classes.astype(np.int64)
    return classes.astype(np.float64)


class _GraphBuilder:
    """Collects nodes and constant initializers with unique names."""

    def __init__(self, helper, numpy_helper, tensor_proto):
        self._helper = helper
        self._numpy_helper = numpy_helper
        self._string_type = tensor_proto.STRING
        self.nodes = []
        self.initializers = []
        self._count = 0

    def _name(self, prefix):
        self._count += 1
        return f"{prefix}_{self._count}"

    def const(self, value):
        name = self._name("const")
        array = np.asarray(value)
        if array.dtype == object:  # strings
            tensor = self._helper.make_tensor(name, self._string_type, array.shape, array.tolist())
        else:
            tensor = self._numpy_helper.from_array(array, name)
        self.initializers.append(tensor)
        return name

    def node(self, op, inputs, output=None, **attributes):
        output = output or self._name(op.lower())
        self.nodes.append(self._helper.make_node(op, inputs, [output], **attributes))
        return output

    def axis(self, xy, axis, n_keypoints):
        """The x (``axis`` 0) or y (1) columns of an ``(N, 2 * n_keypoints)`` tensor."""
        return self.node("Gather", [xy, self.const(np.arange(axis, 2 * n_keypoints, 2))], axis=1)

    def slice(self, x, start, stop):
        """Columns ``start:stop`` of a 2-D tensor."""
        as_1d = lambda v: self.const(np.array([v], dtype=np.int64))  # noqa: E731
        return self.node("Slice", [x, as_1d(start), as_1d(stop), as_1d(1)])
