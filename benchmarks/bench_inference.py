"""How fast does a fitted paper pipeline answer, for one pose and for a batch?

Contenders, all on the same fitted weights (default 18 -> 768 -> 768 -> 3):

- ``compile_pipeline(pipe)``: skcross's numpy predictor (raw keypoints in);
- ``pipe.predict``: the paper pipeline as scikit-learn runs it;
- a plain scikit-learn ``Pipeline`` ending in a stock skorch
  ``NeuralNetClassifier`` (with the float32 cast skorch needs);
- onnxruntime running ``export_onnx(pipe)``;
- ``PoseMLPClassifier.predict``, skorch's ``predict`` and the raw torch module
  on already normalized features (batch);
- a bare numpy forward on normalized features: the floor.

Run ``python benchmarks/bench_inference.py`` (``--quick`` for a smoke run).
"""

import warnings

import numpy as np
from _bench import (
    REPO_ROOT,
    base_parser,
    environment,
    peak_rss_mb,
    pin_threads,
    print_table,
    print_targets,
    raw_poses,
    summarize,
    target,
    time_interleaved,
    write_json,
)

SINGLE = "single_pose"
BATCH = "batch"
FLOOR = "numpy forward on features [floor]"
COMPILED = "skcross compile_pipeline(pipe).predict"
PIPELINE = "skcross pipe.predict (Pipeline + PoseMLPClassifier)"
PLAIN = "plain sklearn Pipeline + skorch NeuralNetClassifier"
ONNX = "onnxruntime run of export_onnx(pipe)"
TORCH = "raw torch module forward on features"
MLP = "PoseMLPClassifier.predict on features"
SKORCH = "plain skorch NeuralNetClassifier.predict on features"

#: contender rows of each table, in print order
CONTENDERS = {
    SINGLE: [COMPILED, ONNX, PIPELINE, PLAIN, TORCH, FLOOR],
    BATCH: [MLP, TORCH, SKORCH, COMPILED, ONNX, PIPELINE, PLAIN, FLOOR],
}


def _to_float32(X):
    return np.asarray(X, dtype=np.float32)


def build(hidden, n_fit, n_batch, threads):
    """Fit one pipeline and wrap its weights in every contender."""
    import onnxruntime
    import torch
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import FunctionTransformer
    from skorch import NeuralNetClassifier

    from skcross import PoseMLP, compile_pipeline, export_onnx, make_paper_pipeline
    from skcross.deploy._compiled import paper_pipeline_parts

    X, y, source = raw_poses(n_fit + n_batch, random_state=0)
    X_fit, y_fit, X_batch = X[:n_fit], y[:n_fit], X[n_fit:]
    # one epoch: the weights' values do not change the timings
    pipe = make_paper_pipeline(hidden_layer_sizes=hidden, max_epochs=1, random_state=0)
    pipe.set_params(normalize__on_invalid="nan")  # a few synthetic poses lack a neck
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(X_fit, y_fit)
        features_batch = pipe[:-1].transform(X_batch)
    valid = ~np.isnan(pipe[:2].transform(X_batch)).all(axis=1)
    one_pose = X_batch[np.flatnonzero(valid)[:1]]

    module = pipe[-1].net_.module_.eval()
    net = NeuralNetClassifier(
        PoseMLP,
        module__n_features=18,
        module__n_classes=len(pipe.classes_),
        module__hidden_layer_sizes=hidden,
        criterion=torch.nn.CrossEntropyLoss,
        classes=list(range(len(pipe.classes_))),
    ).initialize()
    net.module_.load_state_dict(module.state_dict())
    plain = Pipeline(
        [
            ("select", pipe.named_steps["select"]),
            ("normalize", pipe.named_steps["normalize"]),
            ("impute", pipe.named_steps["impute"]),
            ("float32", FunctionTransformer(_to_float32)),
            ("net", net),
        ]
    )
    fast = compile_pipeline(pipe)
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    session = onnxruntime.InferenceSession(
        export_onnx(pipe).SerializeToString(), options, providers=["CPUExecutionProvider"]
    )

    parts = paper_pipeline_parts(pipe)
    weights = [np.ascontiguousarray(w.T) for w in parts.weights]
    biases = parts.biases

    def numpy_forward(features):
        h = features
        for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
            h = h @ w
            h += b
            if i < len(weights) - 1:
                np.maximum(h, 0, out=h)
        return h

    def torch_forward(tensor):
        with torch.inference_mode():
            return module(tensor)

    features_one = fast.transform(one_pose).astype(np.float32)
    tensor_one = torch.from_numpy(features_one)
    features_batch32 = features_batch.astype(np.float32)
    tensor_batch = torch.from_numpy(features_batch32)
    one_pose32, batch32 = one_pose.astype(np.float32), X_batch.astype(np.float32)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _check_agreement(pipe, fast, session, X_batch, batch32)

    def quiet(fn):
        def run():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return fn()

        return run

    mlp = pipe[-1]
    single = {
        COMPILED: lambda: fast.predict(one_pose),
        ONNX: lambda: session.run(["label"], {"poses": one_pose32}),
        PIPELINE: lambda: pipe.predict(one_pose),
        PLAIN: lambda: plain.predict(one_pose),
        TORCH: lambda: torch_forward(tensor_one),
        FLOOR: lambda: numpy_forward(features_one),
    }
    batch = {
        MLP: lambda: mlp.predict(features_batch),
        TORCH: lambda: torch_forward(tensor_batch),
        SKORCH: lambda: net.predict(features_batch32),
        COMPILED: quiet(lambda: fast.predict(X_batch)),
        ONNX: lambda: session.run(["label"], {"poses": batch32}),
        PIPELINE: quiet(lambda: pipe.predict(X_batch)),
        PLAIN: quiet(lambda: plain.predict(X_batch)),
        FLOOR: lambda: numpy_forward(features_batch32),
    }
    return single, batch, source


def _check_agreement(pipe, fast, session, X, X32):
    """The contenders compute the same thing (else the timings mean nothing)."""
    expected = pipe.predict_proba(X)
    got = {
        COMPILED: fast.predict_proba(X),
        ONNX: session.run(["probabilities"], {"poses": X32})[0],
    }
    for name, proba in got.items():
        gap = float(np.abs(proba - expected).max())
        if gap > 1e-4:
            raise AssertionError(f"{name} disagrees with pipe.predict_proba by {gap:.2e}")


def _rows(samples, names):
    floor = np.median(samples[FLOOR])
    return [{"name": name, **summarize(samples[name], floor)} for name in names]


def _targets(single_rows, batch_rows):
    single = {row["name"]: row for row in single_rows}
    batch = {row["name"]: row for row in batch_rows}
    compiled_s = single[COMPILED]["median_s"]
    speedup = single[PLAIN]["median_s"] / compiled_s
    batch_ratio = batch[MLP]["median_s"] / batch[TORCH]["median_s"]
    floor_ratio = single[COMPILED]["ratio_to_floor"]
    return [
        target(
            "single pose, compiled, median <= 100 us", compiled_s * 1e6, "us", compiled_s <= 100e-6
        ),
        target(
            "single pose, compiled <= 1.5x the numpy forward on a normalized row",
            floor_ratio,
            "x",
            floor_ratio <= 1.5,
        ),
        target(
            "single pose, compiled >= 10x faster than plain sklearn + skorch",
            speedup,
            "x",
            speedup >= 10,
        ),
        target(
            "batch, PoseMLPClassifier.predict <= 1.5x raw torch forward",
            batch_ratio,
            "x",
            batch_ratio <= 1.5,
        ),
    ]


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--batch-size", type=int, default=2212, help="poses per batch call")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    if args.quick:
        hidden, n_fit, n_batch = (32, 32), 300, 64
        repeats, single_calls, batch_calls = args.repeats or 2, 5, 2
    else:
        hidden, n_fit, n_batch = (768, 768), 3000, args.batch_size
        repeats, single_calls, batch_calls = args.repeats or 10, 300, 3
    single, batch, source = build(hidden, n_fit, n_batch, args.threads)
    env = environment(threads)
    print(f"bench_inference: MLP 18 -> {hidden} -> 3, poses from {source}")
    print(f"threads pinned: {threads}; {repeats} interleaved repeats")

    single_rows = _rows(
        time_interleaved(single, repeats=repeats, calls=single_calls), CONTENDERS[SINGLE]
    )
    batch_rows = _rows(
        time_interleaved(batch, repeats=repeats, calls=batch_calls), CONTENDERS[BATCH]
    )
    print_table(
        f"One pose (raw COCO-18 keypoints -> label), {single_calls} calls x {repeats}", single_rows
    )
    print_table(f"Batch of {n_batch} poses, {batch_calls} calls x {repeats}", batch_rows)
    targets = _targets(single_rows, batch_rows)
    print_targets(targets)
    rss = peak_rss_mb()
    print(f"\npeak RSS of this benchmark process: {rss:.0f} MiB")
    payload = {
        "benchmark": "inference",
        "quick": args.quick,
        "environment": env,
        "config": {
            "hidden_layer_sizes": list(hidden),
            "batch_size": n_batch,
            "repeats": repeats,
            "calls_per_block": {SINGLE: single_calls, BATCH: batch_calls},
            "poses": source,
            "floor": FLOOR,
        },
        SINGLE: single_rows,
        BATCH: batch_rows,
        "targets": targets,
        "peak_rss_mb": rss,
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "inference.json", payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
