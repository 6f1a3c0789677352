"""export_onnx: a fitted paper pipeline as one ONNX graph.

The graph is built node by node with ``onnx.helper`` rather than traced from
torch: it depends on nothing but ``onnx`` (no ``onnxscript`` for torch's
dynamo exporter, no deprecated TorchScript exporter), and every step of the
pipeline is spelled out where it can be read.
"""

import numpy as np

from ._compiled import paper_pipeline_parts

__all__ = ["export_onnx"]

#: ONNX operator set of the exported graph. 17 keeps ``ReduceMax``'s axes an
#: attribute and runs on onnxruntime >= 1.13.
ONNX_OPSET = 17
# IR version 8 is what onnxruntime >= 1.13 reads for opset 17
_IR_VERSION = 8


def export_onnx(pipeline, path=None, *, input_dtype="float32"):
    """Export a fitted paper pipeline as one ONNX graph.

    The graph does every step of ``pipeline.predict_proba``: it gathers the
    stable keypoints from the raw pose row, marks a keypoint missing when its
    confidence is 0, NaN or below ``min_confidence`` (or its coordinate is
    NaN), centres the pose at the neck and divides by ``max(y) - min(y)``
    over the present keypoints, fills missing values with the imputer's
    statistics, and runs the MLP and a softmax. An AV stack can run it with
    onnxruntime, without Python or scikit-learn.

    Graph interface (operator set 17, IR version 8, batch size free):

    - input ``poses``: ``(N, n_features_in_)`` raw rows as the pipeline was
      fitted on (``x, y[, c]`` per keypoint of the layout);
    - output ``label``: ``(N,)`` the predicted class (strings when the
      classes are strings);
    - output ``probabilities``: ``(N, n_classes)`` float32, in the order of
      ``pipeline.classes_``;
    - output ``normalizable``: ``(N,)`` bool, False for a pose whose neck is
      missing or whose height is 0 or undefined. Such a pose comes out
      imputed (as with ``normalize__on_invalid="nan"``); a graph cannot
      raise, so where the pipeline would raise (``on_invalid="raise"``)
      the caller must check this output.

    The preprocessing runs in float64 and the MLP in float32, as in the
    pipeline, so the probabilities match ``pipeline.predict_proba`` to about
    ``1e-6``. Missing keypoints are NaN coordinates or a confidence of 0 /
    NaN / below ``min_confidence``, as in the pipeline; infinite values,
    which the pipeline rejects, are not checked by the graph.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted pipeline from :func:`make_paper_pipeline`.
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
    poses = "poses"
    rows = graph.node("Cast", [poses], to=TensorProto.DOUBLE)
    xy_columns = parts["xy_columns"]
    n_gathered = xy_columns.shape[0]

    # 1. select: gather x, y of each keypoint; confidences repeated per coordinate
    xy = graph.node("Gather", [rows, graph.const(xy_columns.ravel())], axis=1)
    conf_columns = parts["confidence_columns"]
    if conf_columns is not None:
        conf = graph.node(
            "Gather", [rows, graph.const(np.repeat(np.maximum(conf_columns, 0), 2))], axis=1
        )
        threshold = parts["min_confidence"]
        if threshold is None or threshold <= 0:  # NaN compares False: missing
            present = graph.node("Greater", [conf, graph.const(np.float64(0.0))])
        else:
            present = graph.node("GreaterOrEqual", [conf, graph.const(np.float64(threshold))])
        if (conf_columns < 0).any():  # by-name input without some "<kp>_c" columns
            present = graph.node("Or", [present, graph.const(np.repeat(conf_columns < 0, 2))])
        xy = graph.node("Where", [present, xy, graph.const(np.float64(np.nan))])
    if parts["neck_from_pair"]:  # mid-shoulder neck: NaN if either shoulder is
        pair = [graph.slice(xy, 0, 2), graph.slice(xy, 2, 4)]
        neck = graph.node("Mul", [graph.node("Add", pair), graph.const(np.float64(0.5))])
        xy = graph.node("Concat", [neck, graph.slice(xy, 4, 2 * n_gathered)], axis=1)
    else:
        neck = graph.slice(xy, 0, 2)

    # 2. normalize: height over present keypoints, NaN ignored
    n_keypoints = xy_columns.shape[0] - int(parts["neck_from_pair"])
    ys = graph.node("Gather", [xy, graph.const(np.arange(1, 2 * n_keypoints, 2))], axis=1)
    ys_nan = graph.node("IsNaN", [ys])
    y_max = graph.node(
        "ReduceMax",
        [graph.node("Where", [ys_nan, graph.const(np.float64(-np.inf)), ys])],
        axes=[1],
        keepdims=1,
    )
    y_min = graph.node(
        "ReduceMin",
        [graph.node("Where", [ys_nan, graph.const(np.float64(np.inf)), ys])],
        axes=[1],
        keepdims=1,
    )
    height = graph.node("Sub", [y_max, y_min])  # (N, 1); -inf when no y
    # x + y of the neck is NaN when either is (inputs are finite or NaN)
    neck_sum = graph.node("Add", [graph.slice(neck, 0, 1), graph.slice(neck, 1, 2)])
    valid = graph.node(
        "And",
        [
            graph.node("Greater", [height, graph.const(np.float64(0.0))]),
            graph.node("Not", [graph.node("IsNaN", [neck_sum])]),
        ],
    )  # (N, 1)
    safe_height = graph.node("Where", [valid, height, graph.const(np.float64(1.0))])
    neck_tiled = graph.node("Tile", [neck, graph.const(np.array([1, n_keypoints], dtype=np.int64))])
    normalized = graph.node("Div", [graph.node("Sub", [xy, neck_tiled]), safe_height])

    # 3. impute: missing values and whole non-normalizable poses get the fill values
    fill = graph.node("Or", [graph.node("IsNaN", [normalized]), graph.node("Not", [valid])])
    features = graph.node("Where", [fill, graph.const(parts["fill_values"]), normalized])

    # 4. mlp and softmax, in float32 like the torch module
    h = graph.node("Cast", [features], to=TensorProto.FLOAT)
    last = len(parts["weights"]) - 1
    for i, (w, b) in enumerate(zip(parts["weights"], parts["biases"], strict=True)):
        h = graph.node("Gemm", [h, graph.const(w), graph.const(b)], transB=1)
        if i < last:
            h = graph.node("Relu", [h])
    graph.node("Softmax", [h], axis=1, output="probabilities")
    best = graph.node("ArgMax", [h], axis=1, keepdims=0)
    labels = _label_array(parts["classes"])
    graph.node("Gather", [graph.const(labels), best], output="label")
    graph.node(
        "Squeeze", [valid, graph.const(np.array([1], dtype=np.int64))], output="normalizable"
    )

    elem = TensorProto.FLOAT if input_dtype == "float32" else TensorProto.DOUBLE
    classes = parts["classes"]
    label_elem = (
        TensorProto.STRING
        if labels.dtype == object
        else helper.np_dtype_to_tensor_dtype(labels.dtype)
    )
    model_graph = helper.make_graph(
        graph.nodes,
        "skcross_paper_pipeline",
        [helper.make_tensor_value_info(poses, elem, ["N", parts["n_features_in"]])],
        [
            helper.make_tensor_value_info("label", label_elem, ["N"]),
            helper.make_tensor_value_info("probabilities", TensorProto.FLOAT, ["N", len(classes)]),
            helper.make_tensor_value_info("normalizable", TensorProto.BOOL, ["N"]),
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
    onnx.checker.check_model(model)
    if path is not None:
        onnx.save(model, path)
    return model


def _label_array(classes):
    classes = np.asarray(classes)
    if classes.dtype.kind in "OUS":
        return np.array([str(c).encode() for c in classes], dtype=object)
    if classes.dtype.kind in "iub":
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

    def slice(self, x, start, stop):
        """Columns ``start:stop`` of a 2-D tensor."""
        as_1d = lambda v: self.const(np.array([v], dtype=np.int64))  # noqa: E731
        return self.node("Slice", [x, as_1d(start), as_1d(stop), as_1d(1)])
