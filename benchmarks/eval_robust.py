"""How the robust pipeline does on partial poses: issue 10's goals, measured.

Not a timing benchmark: accuracy figures of held-out synthetic pedestrians
and of the real JAAD sample, written to ``benchmarks/results/robust.json``.

1. ``compare_models`` of the paper MLP and the robust pipeline, each with
   the seeds ``--seeds`` (a seed alone moves the accuracy on complete poses
   by about 2 points), and the SVM on Fang features, on ``load_synthetic()``
   (the realistic ``"mixed"`` estimator-error model), outer folds
   ``StratifiedGroupKFold`` by pedestrian, the SVM with ``C=10`` (the best of
   the default grid on this data); each model's out-of-fold predictions
   broken down by :func:`skcross.metrics.robustness_report`. The goals are
   judged on the means over the seeds. A reference learner of another kind,
   gradient-boosted trees (``HistGradientBoostingClassifier``, which takes
   NaN for a missing keypoint) on the robust pipeline's normalized keypoints,
   shows how much of the loss on partial poses lies in the poses themselves
   rather than in the network.
2. The robust pipeline fitted on all of ``load_synthetic()`` with each seed,
   applied to the JAAD + OpenPose sample with the per-keypoint confidence
   filter off (``min_keypoint_confidence=None``): every pedestrian there
   crosses, so the C recall is the accuracy (mean over the seeds); which
   detections get a usable answer; per pedestrian, and how many of the
   detections read as LONG show their back to the camera (OpenPose finds
   both ears and neither eye: the pedestrian walks away from it); and the C
   recall of the labels ``CrossingStateFilter`` gives on each pedestrian's
   track (the per-pose goal is judged without it).
3. The same fitted pipelines on synthetic tracks (``make_crossing_sequences``
   with ``estimator="mixed"``): per-frame accuracy on complete and on partial
   frames, raw and through ``CrossingStateFilter``.
4. The same pipelines on top-down poses whose confidences are thresholded at
   0.3 (as in training), at 0.1, or not at all.

``--quick`` (run by ``tests/test_benchmarks.py``) shrinks everything to
seconds: it proves the script works, its figures mean nothing.
"""

import sys
import time
import warnings
from pathlib import Path

import numpy as np
from _bench import (
    REPO_ROOT,
    accuracy_by_completeness,
    base_parser,
    environment,
    jaad_sample_root,
    labels_of,
    pin_threads,
    print_targets,
    target,
    write_json,
)

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "robust.json"


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=None, help="outer folds (default 3)")
    parser.add_argument(
        "--seeds", type=int, default=None, help="seeds per MLP (default 3; --quick 1)"
    )
    parser.add_argument(
        "--jaad",
        type=Path,
        default=None,
        help="JAAD + OpenPose sample (default: the shared one if present, else tests/data)",
    )
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(f"eval_robust: threads pinned ({threads})")
    warnings.simplefilter("ignore")  # InvalidPoseWarning per fold: counted below instead

    from sklearn.model_selection import StratifiedGroupKFold

    from skcross import make_paper_pipeline, make_robust_pipeline, make_svm_baseline
    from skcross.datasets import load_synthetic, make_crossing_poses
    from skcross.metrics import missing_stable_keypoints, robustness_report
    from skcross.model_selection import compare_models

    started = time.perf_counter()
    mlp = {"random_state": 0}
    if args.quick:
        X, y, groups = make_crossing_poses(600, estimator="mixed", random_state=0)
        mlp.update(hidden_layer_sizes=(32, 32), max_epochs=5)
        data = "make_crossing_poses(600, estimator='mixed')"
    else:
        X, y, groups = load_synthetic()
        data = "load_synthetic() (estimator='mixed')"
    folds = args.folds or (2 if args.quick else 3)
    seeds = range(args.seeds or (1 if args.quick else 3))
    models = {}
    for seed in seeds:
        params = {**mlp, "random_state": seed}
        models[f"mlp_s{seed}"] = make_paper_pipeline(**params)
        models[f"robust_s{seed}"] = make_robust_pipeline(**params)
    models["svm"] = make_svm_baseline()
    models["hgb_reference"] = _tree_reference(make_robust_pipeline, quick=args.quick)
    print(f"eval_robust: {data}, {len(y)} poses, {folds} grouped folds", flush=True)
    result = compare_models(
        models,
        X,
        y,
        groups=groups,
        cv=StratifiedGroupKFold(folds, shuffle=True, random_state=0),
        param_grids={"svm": {"svm__C": [10.0]}},
        random_state=0,
    )
    print(result)
    n_missing = missing_stable_keypoints(X).sum(axis=1).to_numpy()
    synthetic = {"data": data, "n_poses": len(y), "folds": folds, "models": {}}
    for name in result.models:
        rows = result.predictions[result.predictions["model"] == name]
        correct = (rows["y_true"] == rows["y_pred"]).to_numpy()
        missing = n_missing[rows["sample"].to_numpy()]
        report = robustness_report(rows["y_true"], rows["y_pred"], X[rows["sample"].to_numpy()])
        synthetic["models"][name] = {
            **accuracy_by_completeness(correct, missing),
            "n_missing_2_to_4": int(((missing >= 2) & (missing <= 4)).sum()),
            "robustness": report.to_dict(orient="records"),
        }
        print(f"\n{name}: robustness report (out-of-fold)")
        print(report.to_string(index=False))
    for family in ("mlp", "robust"):
        runs = [synthetic["models"][f"{family}_s{seed}"] for seed in seeds]
        synthetic["models"][family] = {
            key: float(np.mean([run[key] for run in runs]))
            for key in ("accuracy", "accuracy_complete", "accuracy_missing_2_to_4")
        }
        synthetic["models"][family]["seeds"] = list(seeds)
    fitted = {  # each seed's robust pipeline on all the synthetic poses
        seed: make_robust_pipeline(**{**mlp, "random_state": seed}).fit(X, y) for seed in seeds
    }
    jaad = _jaad(args, fitted)
    tracks = _tracks(fitted, n=20 if args.quick else 200)
    thresholds = _topdown_thresholds(fitted, n=200 if args.quick else 4000)
    figures = synthetic["models"]
    robust, paper, svm = figures["robust"], figures["mlp"], figures["svm"]
    ratio = robust["accuracy_missing_2_to_4"] / robust["accuracy_complete"]
    targets = [
        target(
            "robust: accuracy missing 2-4 stable keypoints / on complete poses >= 0.9",
            ratio,
            "ratio",
            ratio >= 0.9,
        ),
        target(
            "robust on complete poses minus paper MLP on complete poses >= -1 point (seed means)",
            100 * (robust["accuracy_complete"] - paper["accuracy_complete"]),
            "points",
            robust["accuracy_complete"] - paper["accuracy_complete"] >= -0.01,
        ),
        target(
            "robust accuracy minus SVM (Fang features) accuracy >= 0",
            100 * (robust["accuracy"] - svm["accuracy"]),
            "points",
            robust["accuracy"] >= svm["accuracy"],
        ),
        target(
            "JAAD sample: detections with both shoulders that get a usable answer",
            jaad["answered_with_shoulders"],
            "share",
            jaad["answered_with_shoulders"] == 1.0,
        ),
        target(
            "JAAD sample: C recall of the robust pipeline trained on load_synthetic() >= 0.80 "
            "(seed mean)",
            jaad["c_recall"],
            "recall",
            jaad["c_recall"] >= 0.80,
        ),
    ]
    print_targets(targets)
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "synthetic": synthetic,
        "jaad": jaad,
        "tracks": tracks,
        "topdown_thresholds": thresholds,
        "targets": targets,
        "seconds": time.perf_counter() - started,
    }
    if args.json or not args.quick:  # a --quick run never replaces the real figures
        write_json(args.json or DEFAULT_JSON, payload)
    return 0


def _tree_reference(make_robust_pipeline, *, quick):
    """The robust pipeline's pose steps, then gradient-boosted trees."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.pipeline import Pipeline

    steps = make_robust_pipeline().steps[:-1]
    trees = HistGradientBoostingClassifier(
        max_iter=20 if quick else 400, learning_rate=0.05, random_state=0
    )
    return Pipeline([*steps, ("trees", trees)])


def _jaad(args, fitted):
    """With each seed's robust pipeline fitted on all the synthetic poses,
    predict the JAAD sample's detections, with the per-keypoint confidence
    filter off, and with the mean-confidence one off too."""
    from skcross.datasets import read_openpose

    if args.jaad:
        root = args.jaad
    else:  # --quick (the test) never needs the shared data
        root = jaad_sample_root(quick=args.quick)
    poses = read_openpose(root / "openpose")
    settings = {
        "min_keypoint_confidence=None": {},
        "min_keypoint_confidence=None, min_mean_confidence=None": {"min_mean_confidence": None},
    }
    out = {"root": str(root), **{name: {} for name in settings}}
    for seed, pipe in fitted.items():
        for name, filters in settings.items():
            out[name][f"seed {seed}"] = _jaad_figures(pipe, root, poses, filters)
    for name in settings:
        runs = list(out[name].values())
        for key in ("c_recall", "c_recall_filtered"):
            out[name][key] = float(np.mean([run[key] for run in runs]))
        out[name]["answered_with_shoulders"] = min(run["answered_with_shoulders"] for run in runs)
    out.update(out["min_keypoint_confidence=None"])  # the goal's setting, at the top level
    return out


def _jaad_figures(pipe, root, poses, filters):
    from skcross import usable_mask
    from skcross.datasets import load_jaad
    from skcross.metrics import missing_stable_keypoints

    frame, report = load_jaad(
        root, poses, min_keypoint_confidence=None, return_report=True, **filters
    )
    print(f"\nJAAD sample {root} {filters or ''}:\n{report}")
    proba = pipe.predict_proba(frame)  # never raises for a bad detection
    classes = np.asarray(pipe.classes_)
    predicted = classes[proba.argmax(axis=1)]  # what pipe.predict answers
    filtered = _filtered_labels(classes, proba, frame)
    usable = usable_mask(pipe, frame)
    missing = missing_stable_keypoints(frame)
    shoulders = ~(missing["r_shoulder"] | missing["l_shoulder"]).to_numpy()
    labels = frame["label"].to_numpy()
    crossing = labels == "C"
    counts = _counts(predicted)
    out = {
        "n_detections": len(frame),
        "labels": _counts(labels),
        "n_complete": int((missing.sum(axis=1) == 0).sum()),
        "n_with_both_shoulders": int(shoulders.sum()),
        "n_usable": int(usable.sum()),
        "answered_with_shoulders": float(usable[shoulders].mean()) if shoulders.any() else 1.0,
        "c_recall": float((predicted[crossing] == "C").mean()) if crossing.any() else float("nan"),
        "c_recall_usable": (
            float((predicted[crossing & usable] == "C").mean())
            if (crossing & usable).any()
            else float("nan")
        ),
        "predicted": counts,
        "c_recall_filtered": (
            float((filtered[crossing] == "C").mean()) if crossing.any() else float("nan")
        ),
        "by_pedestrian": {
            str(ped): _counts(predicted[(frame["ped_id"] == ped).to_numpy()])
            for ped in frame["ped_id"].unique()
        },
        "long_with_back_to_camera": _back_views(frame, predicted == "LONG"),
    }
    print(
        f"JAAD: {out['n_detections']} detections ({out['n_complete']} complete), "
        f"{out['n_with_both_shoulders']} with both shoulders, {out['n_usable']} usable; "
        f"predicted {counts}; C recall {out['c_recall']:.3f}, through "
        f"CrossingStateFilter on each pedestrian's track {out['c_recall_filtered']:.3f}"
    )
    return out


def _tracks(fitted, *, n):
    """Partial poses over time: per-frame accuracy of each seed's robust
    pipeline on ``n`` synthetic tracks with one state change each
    (``make_crossing_sequences``, ``estimator="mixed"``), raw and through
    :class:`~skcross.tracking.CrossingStateFilter` (its defaults), on complete
    frames and on frames missing 2-4 stable keypoints."""
    from skcross import keypoint_columns
    from skcross.datasets import make_crossing_sequences
    from skcross.metrics import missing_stable_keypoints
    from skcross.tracking import CrossingStateFilter

    frames = make_crossing_sequences(
        n, frames_before=15, frames_after=39, estimator="mixed", random_state=202
    )
    poses = frames[keypoint_columns("coco18", confidence=True)]
    truth = frames["label"].to_numpy()
    missing = missing_stable_keypoints(poses).sum(axis=1).to_numpy()
    partial = (missing >= 2) & (missing <= 4)
    out = {
        "sequences": f"make_crossing_sequences({n}, frames_before=15, frames_after=39, "
        "estimator='mixed', random_state=202)",
        "n_frames": len(frames),
        "share_missing_2_to_4": float(partial.mean()),
    }
    for seed, pipe in fitted.items():
        proba = pipe.predict_proba(poses)
        classes = np.asarray(pipe.classes_)
        smoothed = CrossingStateFilter(classes=tuple(classes)).filter(
            proba, tracks=frames["ped_id"].to_numpy()
        )
        for name, scores in (("raw", proba), ("filtered", smoothed)):
            correct = labels_of(classes, scores) == truth  # no label: not right
            out[f"seed {seed} {name}"] = accuracy_by_completeness(correct, missing)
    for name in ("raw", "filtered"):
        runs = [out[f"seed {seed} {name}"] for seed in fitted]
        out[name] = {key: float(np.mean([run[key] for run in runs])) for key in runs[0]}
        ratio = out[name]["accuracy_missing_2_to_4"] / out[name]["accuracy_complete"]
        print(
            f"tracks, {name}: accuracy {out[name]['accuracy']:.3f}, complete frames "
            f"{out[name]['accuracy_complete']:.3f}, frames missing 2-4 stable keypoints "
            f"{out[name]['accuracy_missing_2_to_4']:.3f} (ratio {ratio:.2f})"
        )
    return out


def _filtered_labels(classes, proba, frame):
    """Labels of ``CrossingStateFilter`` (its defaults) on the per-detection ``proba``
    along each JAAD pedestrian's track in frame order, in ``frame``'s row order; None
    before a track's first usable pose (the filter has no state there)."""
    from skcross.tracking import CrossingStateFilter

    tracks = (frame["video"].astype(str) + "/" + frame["ped_id"].astype(str)).to_numpy()
    smoothed = CrossingStateFilter(classes=tuple(classes)).filter(
        proba, tracks=tracks, frames=frame["frame"].to_numpy()
    )
    return labels_of(classes, smoothed)


def _topdown_thresholds(fitted, *, n):
    """Accuracy on top-down poses thresholded at 0.3 (as trained), lower, or not
    at all: does a user's threshold matter? ``n`` poses of new pedestrians."""
    import dataclasses

    from skcross.datasets import ESTIMATOR_PRESETS, make_crossing_poses

    out = {}
    for threshold in (0.3, 0.1, 0.0):
        estimator = dataclasses.replace(ESTIMATOR_PRESETS["topdown"], min_confidence=threshold)
        X, y, _ = make_crossing_poses(n, estimator=estimator, random_state=7)
        accuracy = [float(np.mean(pipe.predict(X) == y)) for pipe in fitted.values()]
        out[f"{threshold:g}"] = float(np.mean(accuracy))
        print(f"top-down poses thresholded at {threshold:g}: accuracy {out[f'{threshold:g}']:.3f}")
    return out


def _back_views(frame, rows):
    """How many of ``rows`` show both ears and neither eye (a back view)."""
    from skcross.pose._rules import missing_mask

    present = {
        name: ~missing_mask(frame[f"{name}_c"]) for name in ("r_ear", "l_ear", "r_eye", "l_eye")
    }
    back = present["r_ear"] & present["l_ear"] & ~present["r_eye"] & ~present["l_eye"]
    return {"n": int(rows.sum()), "n_back_view": int((back & rows).sum())}


def _counts(values):
    unique, counts = np.unique(values, return_counts=True)
    return {str(k): int(v) for k, v in zip(unique, counts, strict=True)}


if __name__ == "__main__":
    sys.exit(main())
