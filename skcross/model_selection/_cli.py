"""``skcross compare``: the main job, the paper MLP against the baselines."""

import sys
import time
from pathlib import Path

import pandas as pd

from .._io import write_figure, write_table
from .._pipelines import available_models
from ..metrics import format_per_class_report
from ..pose._layouts import STABLE_KEYPOINTS, available_layouts, get_layout, keypoint_columns
from ..pose._normalization import describe_invalid_poses, normalize_poses
from ..pose._selection import StablePoseSelector
from ._compare import compare_models

__all__ = ["load_pose_data", "register", "run_compare"]

# --quick: less data, fewer folds and smaller baseline grids, for CI and a
# first look; the MLP is the paper's own (768x768, 50 epochs, no search)
_QUICK_SAMPLES = 6000
_QUICK_FOLDS = 3
_QUICK_GRIDS = {
    "svm": {"svm__C": [10.0]},
    "logreg": {"logreg__C": [1e-3, 1e-2]},
}
_FIGURE_METRICS = ("accuracy", "balanced_accuracy")


def register(subparsers):
    """Add the ``compare`` subcommand."""
    parser = subparsers.add_parser(
        "compare",
        description=(
            "Score models on the same grouped outer folds, each tuned by a nested "
            "grid search, and print the paper's Table I per model and a summary. "
            "Without a data argument it runs on the embedded synthetic data set."
        ),
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--data",
        metavar="CSV",
        type=Path,
        help="poses as CSV: <kp>_x, <kp>_y (optionally <kp>_c) columns, a label "
        "column and a pedestrian column (see --label-column, --group-column)",
    )
    source.add_argument(
        "--jaad",
        metavar="ROOT",
        type=Path,
        help="JAAD annotations root (with annotations/); needs --openpose",
    )
    parser.add_argument(
        "--openpose",
        metavar="DIR",
        type=Path,
        help="OpenPose JSON output for the JAAD videos (with --jaad)",
    )
    parser.add_argument(
        "--models",
        default=None,
        help="comma-separated model names (default: all of skcross.available_models())",
    )
    parser.add_argument(
        "--folds",
        type=int,
        default=None,
        help=f"outer folds (default 5; {_QUICK_FOLDS} with --quick)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="6,000 poses, 3 folds, smaller baseline grids: well under a minute",
    )
    parser.add_argument(
        "--out", metavar="DIR", type=Path, help="write CSV results and PNG figures here"
    )
    parser.add_argument(
        "--n-jobs",
        type=int,
        default=None,
        help="model/fold fits in parallel (default 1; -1: all cores)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the fits on this Dask scheduler (tcp://host:8786)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument(
        "--layout",
        default="coco18",
        choices=available_layouts(),
        help="keypoint layout of --data (default coco18)",
    )
    parser.add_argument("--label-column", default="label", help="label column of --data")
    parser.add_argument(
        "--group-column",
        default="ped_id",
        help="pedestrian column of --data; folds never split one",
    )
    parser.set_defaults(func=run_compare)
    return parser


def run_compare(args):
    """Run ``skcross compare``; returns the exit code."""
    try:
        return _run(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"skcross compare: error: {error}", file=sys.stderr)
        return 2


def _run(args):
    started = time.perf_counter()
    names = args.models if args.models is not None else ",".join(available_models())
    models = [name.strip() for name in names.split(",") if name.strip()]
    X, y, groups, description = load_pose_data(args)
    folds = args.folds or (_QUICK_FOLDS if args.quick else 5)
    grids = None
    if args.quick:
        grids = {name: _QUICK_GRIDS[name] for name in models if name in _QUICK_GRIDS}
    print(
        f"skcross compare: {description}; {folds} outer folds; models {', '.join(models)}",
        file=sys.stderr,
    )
    kwargs = dict(
        groups=groups,
        cv=folds,
        param_grids=grids,
        layout=args.layout,
        random_state=args.seed,
        verbose=1,
    )
    if args.scheduler:
        from distributed import Client

        with Client(args.scheduler):
            n_jobs = -1 if args.n_jobs is None else args.n_jobs
            result = compare_models(models, X, y, n_jobs=n_jobs, backend="dask", **kwargs)
    else:
        result = compare_models(models, X, y, n_jobs=args.n_jobs, **kwargs)
    for model in result.models:
        print(f"\nTable I - {model} (out-of-fold predictions over {result.n_folds} folds)")
        print(format_per_class_report(result.per_class_report(model)))
        print(f"\nRobustness - {model}: accuracy by missing stable keypoints / joint group")
        print(_format_robustness(result.robustness_report(model, X, layout=args.layout)))
    print()
    print(result)
    if args.out:
        _write(result, args.out)
        _write_robustness(result, X, args.layout, args.out)
        print(f"\nResults written to {args.out}/", file=sys.stdout)
    print(f"skcross compare: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def load_pose_data(args, command="compare"):
    """``(X, y, groups, description)`` from ``--data`` / ``--jaad --openpose`` / the default.

    Shared with ``skcross train``; ``command`` prefixes what it prints.
    """
    if args.openpose and not args.jaad:
        raise ValueError("--openpose needs --jaad ROOT (the JAAD annotations).")
    if args.jaad:
        if not args.openpose:
            raise ValueError("--jaad needs --openpose DIR (the OpenPose JSON output).")
        from ..datasets import load_jaad, read_openpose

        frame, report = load_jaad(
            args.jaad, read_openpose(args.openpose), mapping="paper", return_report=True
        )
        print(f"skcross {command}: JAAD filters:\n{report}", file=sys.stderr)
        # JAAD pedestrian ids are per video: the pedestrian is (video, ped_id)
        pedestrian = frame["video"].astype(str) + "/" + frame["ped_id"].astype(str)
        frame = frame.assign(pedestrian=pedestrian)
        X, y, groups = _from_frame(frame, "coco18", "label", "pedestrian", str(args.jaad), command)
        return X, y, groups, f"JAAD {args.jaad} with OpenPose {args.openpose}, {len(y)} poses"
    if args.data:
        frame = pd.read_csv(args.data)
        X, y, groups = _from_frame(
            frame, args.layout, args.label_column, args.group_column, str(args.data), command
        )
        return X, y, groups, f"{args.data}, {len(y)} poses"
    from ..datasets import load_synthetic, make_crossing_poses

    if args.quick:
        X, y, groups = make_crossing_poses(_QUICK_SAMPLES, random_state=args.seed)
        return X, y, groups, f"synthetic data, {len(y)} poses (--quick)"
    X, y, groups = load_synthetic()
    return X, y, groups, f"synthetic default data set, {len(y)} poses"


def _from_frame(frame, layout, label_column, group_column, source, command):
    """Pose columns, labels and pedestrians of a tidy pose table."""
    if label_column not in frame:
        raise ValueError(
            f"{source} has no label column {label_column!r}; its columns are "
            f"{list(frame.columns)[:12]}... (set --label-column)."
        )
    spec = get_layout(layout)
    columns = [name for name in keypoint_columns(spec, confidence=True) if name in frame]
    used = (spec.neck_from or ()) + STABLE_KEYPOINTS[1 if spec.neck_from else 0 :]
    absent = [name for name in keypoint_columns(spec, keypoints=used) if name not in frame]
    if absent:
        raise ValueError(
            f"{source} lacks the {layout} keypoint columns {absent}; it needs "
            "<keypoint>_x, <keypoint>_y (and optionally <keypoint>_c) columns for "
            f"{list(used)} (set --layout for another keypoint layout)."
        )
    if group_column in frame:
        groups = frame[group_column].to_numpy()
    else:
        groups = None
        print(
            f"skcross {command}: warning: {source} has no pedestrian column "
            f"{group_column!r}; folds are stratified by class only, so one "
            "pedestrian's poses may sit on both sides (set --group-column).",
            file=sys.stderr,
        )
    poses = frame[columns]
    # a pose without neck or height would stop a fold deep inside the search,
    # named by its row in that fold: check the whole table once, by its own rows
    _, invalid = normalize_poses(StablePoseSelector(layout=layout).fit_transform(poses))
    if invalid.any():
        raise ValueError(
            f"{source}: {describe_invalid_poses(invalid, frame.index)} Rows count "
            "from 0, header excluded; drop them first."
        )
    return poses, frame[label_column].to_numpy(dtype=object), groups


def _write(result, out):
    out.mkdir(parents=True, exist_ok=True)
    result.scores.to_csv(out / "scores.csv", index=False)
    summary = result.summary()
    summary.columns = [f"{metric}_{stat}" for metric, stat in summary.columns]
    summary.to_csv(out / "summary.csv")
    result.difference_summary().to_csv(out / "paired_differences.csv")
    best = result.best_params.assign(params=result.best_params["params"].map(repr))
    best.to_csv(out / "best_params.csv", index=False)
    result.predictions.to_csv(out / "predictions.csv", index=False)
    for model in result.models:
        result.per_class_report(model).to_csv(out / f"per_class_{model}.csv", index=False)
        figure = result.plot_confusion_matrix(model).figure_
        figure.savefig(out / f"confusion_{model}.png", dpi=120)
    for metric in _FIGURE_METRICS:
        if metric in result.metrics:
            result.plot(metric).figure.savefig(out / f"fold_scores_{metric}.png", dpi=120)


def _format_robustness(report):
    return report.to_string(
        index=False,
        formatters={
            "share": lambda value: f"{100 * value:.1f}%",
            "accuracy": lambda value: "-" if value != value else f"{100 * value:.2f}%",
        },
    )


def _write_robustness(result, X, layout, out):
    """robustness_<model>.csv and .png: accuracy by missing keypoints, per model."""
    for model in result.models:
        write_table(
            result.robustness_report(model, X, layout=layout), out / f"robustness_{model}.csv"
        )
        figure = result.plot_robustness(model, X, layout=layout).figure
        write_figure(figure, out / f"robustness_{model}.png")
