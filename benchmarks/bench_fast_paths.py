"""Does each special fast path earn its place? And how close is one compiled pose to the floor?

The documented workload of the compiled predictor is one pose per pedestrian
per frame (README, "Deploying"): here eight different raw COCO-18 poses with
confidences, called back to back in turn, on the paper pipeline's network
(18 -> 768 -> 768 -> 3). Contenders, in one interleaved run:

- ``compile_pipeline(pipe).predict`` of this checkout;
- the same predictor with each special path of the checkout switched off,
  where the checkout still has one (``_SWEPT_LAYER_BYTES`` half-sweeps of
  large layers, the ``_features_one`` one-row path), or with the path
  switched on where it was removed (``--ref REV`` loads the predictor of
  another revision, e.g. the one before the removal, beside this one);
- ``pipe.predict`` with and without the plain-array shortcut of
  ``validate_fitted_input`` (scikit-learn's ``validate_data`` for every input);
- the floor: the network's layers alone in numpy on an already normalized
  row.

A path stays when it is at least 10 % faster (median) than the code without
it. The latency goal: one compiled pose within 1.5x the floor.

Run ``nice -n 10 python benchmarks/bench_fast_paths.py --threads 1``
(``--quick`` for a smoke run).
"""

import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
import warnings
from pathlib import Path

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

FLOOR = "numpy forward on a normalized row [floor]"
COMPILED = "compiled predict, this checkout"
PIPE = "pipe.predict, this checkout"
PIPE_NO_SHORTCUT = "pipe.predict, validate_data for every input"
N_POSES = 8  # pedestrians of one frame, called back to back


def _reference_module(rev):
    """``skcross.deploy._compiled`` of revision ``rev``: its whole package, extracted
    with ``git archive`` and imported beside this one as ``skcross_reference``."""
    folder = Path(tempfile.mkdtemp(prefix="skcross_reference_"))
    archive = subprocess.run(
        ["git", "archive", rev, "skcross"], cwd=REPO_ROOT, check=True, capture_output=True
    ).stdout
    tarfile.open(fileobj=io.BytesIO(archive)).extractall(folder, filter="data")
    (folder / "skcross").rename(folder / "skcross_reference")
    sys.path.insert(0, str(folder))
    return importlib.import_module("skcross_reference.deploy._compiled")


def _variants(module, parts, label):
    """The module's predictor of ``parts``, and one per special path it has, that path off."""
    fast = module.CompiledPipeline(parts)
    variants = {f"compiled predict, {label}": fast}
    if hasattr(fast, "_halves") and any(h is not None for h in fast._halves):
        no_sweep = module.CompiledPipeline(parts)
        no_sweep._halves = [None] * len(no_sweep._halves)
        variants[f"compiled predict, {label}, no half-sweeps"] = no_sweep
    if hasattr(fast, "_features_one"):
        no_row = module.CompiledPipeline(parts)

        def _features(X, dtype, p=no_row):  # the module's batch branch, for every row count
            if np.isinf(X).any():
                raise ValueError("infinite")
            features, reason = module.normalize_xy(
                p._stable(X), scale=p._scale, center=p._center, box_height=p._box_height(X)
            )
            module.report_invalid_poses(reason, p._on_invalid)
            features = features.reshape(len(X), -1)
            if p._fill_values is not None:
                features = module.impute(features, p._fill_values)
            return features.astype(dtype, copy=False)

        no_row._features = _features
        variants[f"compiled predict, {label}, no one-row path"] = no_row
    return variants


def _cycling(fn, poses):
    state = {"i": 0}

    def run():
        i = state["i"] = (state["i"] + 1) % len(poses)
        return fn(poses[i])

    return run


def build(hidden, n_fit, ref):
    from sklearn.utils.validation import validate_data

    from skcross import make_paper_pipeline
    from skcross.deploy import _compiled
    from skcross.pose import _normalization, _selection

    X, y, source = raw_poses(n_fit + 200, random_state=0)
    pipe = make_paper_pipeline(hidden_layer_sizes=hidden, max_epochs=1, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(X[:n_fit], y[:n_fit])
    rest = X[n_fit:]
    usable = np.flatnonzero(~np.isnan(pipe[:2].transform(rest)).all(axis=1))[:N_POSES]
    poses = [rest[i : i + 1] for i in usable]

    expected = pipe.predict_proba(rest[usable])
    parts = _compiled.paper_pipeline_parts(pipe)
    predictors = _variants(_compiled, parts, "this checkout")
    fast = predictors[COMPILED]
    if ref:
        predictors.update(_variants(_reference_module(ref), parts, f"at {ref}"))
    for name, predictor in predictors.items():
        got = np.concatenate([predictor.predict_proba(p) for p in poses])
        gap = float(np.abs(got - expected).max())
        if gap > 1e-4:
            raise AssertionError(f"{name} disagrees with pipe.predict_proba by {gap:.2e}")

    weights = [np.ascontiguousarray(w.T) for w in parts.weights]
    biases = parts.biases
    rows = [fast.transform(p).astype(np.float32) for p in poses]

    def numpy_forward(h):
        for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
            h = h @ w
            h += b
            if i < len(weights) - 1:
                np.maximum(h, 0, out=h)
        return h

    def full_validation(estimator, X, *, dtype, allow_nan):
        ensure = "allow-nan" if allow_nan else True
        return validate_data(estimator, X, reset=False, dtype=dtype, ensure_all_finite=ensure)

    shortcut = _selection.validate_fitted_input

    def with_validation(check):
        def run(pose):
            _selection.validate_fitted_input = _normalization.validate_fitted_input = check
            try:
                return pipe.predict(pose)
            finally:
                _selection.validate_fitted_input = _normalization.validate_fitted_input = shortcut

        return run

    contenders = {name: _cycling(p.predict, poses) for name, p in predictors.items()}
    contenders[FLOOR] = _cycling(numpy_forward, rows)
    contenders[PIPE] = _cycling(with_validation(shortcut), poses)
    contenders[PIPE_NO_SHORTCUT] = _cycling(with_validation(full_validation), poses)
    return contenders, source


def _targets(rows):
    by_name = {row["name"]: row for row in rows}
    out = []
    for name, row in by_name.items():
        if name.startswith("compiled predict") and ", no " in name:
            base = by_name[name.split(", no ")[0]]
            gain = row["median_s"] / base["median_s"] - 1
            out.append(
                target(f"{name.split(', no ')[1]} ({name.split(', no ')[0]}): gain >= 10 %",
                       100 * gain, "%", gain >= 0.10)
            )  # fmt: skip
    gain = by_name[PIPE_NO_SHORTCUT]["median_s"] / by_name[PIPE]["median_s"] - 1
    out.append(target("validate_fitted_input shortcut (pipe.predict): gain >= 10 %",
                      100 * gain, "%", gain >= 0.10))  # fmt: skip
    ratio = by_name[COMPILED]["ratio_to_floor"]
    out.append(target("one compiled pose <= 1.5x the numpy floor", ratio, "x", ratio <= 1.5))
    return out


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--ref", help="also time the compiled predictor of this git revision")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    if args.quick:
        hidden, n_fit, repeats, calls = (32, 32), 300, args.repeats or 2, 16
    else:
        hidden, n_fit, repeats, calls = (768, 768), 3000, args.repeats or 12, 400
    contenders, source = build(hidden, n_fit, args.ref)
    env = environment(threads)
    print(f"bench_fast_paths: MLP 18 -> {hidden} -> 3, {N_POSES} poses from {source} in turn")
    print(f"threads pinned: {threads}; {repeats} interleaved repeats")
    samples = time_interleaved(contenders, repeats=repeats, calls=calls)
    floor = np.median(samples[FLOOR])
    rows = [{"name": name, **summarize(samples[name], floor)} for name in contenders]
    print_table(f"One pose, {calls} calls x {repeats}", rows)
    targets = _targets(rows)
    print_targets(targets)
    payload = {
        "benchmark": "fast_paths",
        "quick": args.quick,
        "environment": env,
        "config": {"hidden_layer_sizes": list(hidden), "repeats": repeats, "calls": calls,
                   "poses": source, "ref": args.ref, "floor": FLOOR},
        "single_pose": rows,
        "targets": targets,
        "peak_rss_mb": peak_rss_mb(),
    }  # fmt: skip
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "fast_paths.json", payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
