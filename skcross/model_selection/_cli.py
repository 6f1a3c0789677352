"""``skcross compare``: the main job, the paper MLP against the baselines."""

import sys
import time
from numbers import Integral
from pathlib import Path

import numpy as np

from .._argtypes import int_at_least, n_jobs, nonnegative_int
from .._io import (
    CommandError,
    check_output_folder,
    output_folder,
    read_table,
    write_figure,
    write_table,
)
from .._pipelines import (
    available_models,
    canonical_model_name,
    make_model,
    model_names_text,
    unusable_reasons,
)
from ..datasets._jaad import MAPPINGS
from ..metrics import format_per_class_report
from ..pose._input import looks_like_layout
from ..pose._layouts import available_layouts, get_layout, keypoint_columns
from ..pose._normalization import describe_invalid_poses
from ..pose._rules import gathered_keypoints
from ..pose._validation import check_numbers
from ._compare import compare_models

__all__ = ["add_labels_argument", "load_pose_data", "parse_labels", "register", "run_compare"]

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
    add_pose_data_arguments(parser, split="folds never split one")
    parser.add_argument(
        "--models",
        default=None,
        help=f"comma-separated model names: {model_names_text()} (default: all)",
    )
    add_labels_argument(parser)
    parser.add_argument(
        "--folds",
        type=int_at_least(2),
        default=None,
        help=f"outer folds, at least 2 (default 5; {_QUICK_FOLDS} with --quick)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="6,000 synthetic poses with realistic estimator errors (estimator='mixed'), "
        "3 folds, smaller baseline grids: about a minute",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        help="write CSV results, PNG figures and _manifest.json here; the folder must be "
        "new, empty or an earlier run's, which is replaced whole once this run is done",
    )
    parser.add_argument(
        "--n-jobs",
        type=n_jobs,
        default=None,
        help="model/fold fits in parallel (default 1; -1: all cores)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the fits on this Dask scheduler (tcp://host:8786)",
    )
    parser.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    parser.set_defaults(func=run_compare)
    return parser


def run_compare(args):
    """Run ``skcross compare``; returns the exit code.

    Every argument and the output folder are checked before any data is read
    or model trained; errors raise :class:`skcross._io.CommandError` (or
    ``ValueError``), which ``skcross`` prints in one line with exit code 2.
    """
    started = time.perf_counter()
    models = _model_names(args.models)
    if args.out is not None:
        check_output_folder(args.out)
    X, y, groups, description = load_pose_data(
        args, lambda layout: [make_model(name, layout) for name in models]
    )
    labels = parse_labels(args.labels, y)
    folds = args.folds if args.folds is not None else (_QUICK_FOLDS if args.quick else 5)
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
        labels=labels,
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
        _write(result, args.out, getattr(args, "command_line", None), X, args.layout)
        print(f"\nResults written to {args.out}/", file=sys.stdout)
    print(f"skcross compare: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def _model_names(text):
    if text is None:
        return list(available_models())
    models = [name.strip() for name in text.split(",") if name.strip()]
    # raises for an unknown name; an alias ("paper") gets its model's results name ("mlp")
    models = [canonical_model_name(name) for name in models]
    if not models:
        raise CommandError("--models names no model.")
    return models


def add_labels_argument(parser):
    """``--labels``, which :func:`parse_labels` reads; shared with ``skcross train``."""
    parser.add_argument(
        "--labels",
        default="C,NC,LONG",
        help="comma-separated classes, at least 2, all present in the data and nothing "
        "else (default C,NC,LONG); integers when the label column holds integers",
    )


def parse_labels(text, y):
    """The --labels classes, as integers when the label column holds integers.

    What they must be (at least 2, each once, ...) is
    :func:`skcross.model_selection._compare.check_labels`'s rule, which
    ``compare_models`` and ``train_model`` apply before any fit.
    """
    labels = [label.strip() for label in text.split(",") if label.strip()]
    if y.size and all(isinstance(v, Integral) and not isinstance(v, bool) for v in y):
        try:
            return tuple(int(label) for label in labels)
        except ValueError:
            raise CommandError(
                f"the label column holds integers, so --labels must too; got {text!r}."
            ) from None
    return tuple(labels)


def add_pose_data_arguments(parser, *, split):
    """The arguments :func:`load_pose_data` reads: ``--data`` or ``--jaad --openpose``
    (with ``--mapping``), ``--layout``, ``--label-column`` and ``--group-column``.

    ``split`` ends the ``--group-column`` help: what never splits a pedestrian.
    Shared with ``skcross train``.
    """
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
        "--mapping",
        choices=MAPPINGS,
        default="paper",
        help="JAAD label mapping (with --jaad): 'paper' (action + motion direction) or "
        "'cross' (the cross attribute); default paper",
    )
    parser.add_argument(
        "--layout",
        default=None,
        choices=available_layouts(),
        help="keypoint layout of --data (default: the layout its columns name), or the one "
        "JAAD poses are converted to (default coco18)",
    )
    parser.add_argument(
        "--unusable",
        choices=("drop", "refuse"),
        default="drop",
        help="poses a model cannot use, by its own normalizer's rule (no centre, fewer "
        "than 4 stable keypoints, flat, no scale; compare: any of its models): 'drop' them, "
        "printing how many, why and at which rows (default), or 'refuse' the data",
    )
    parser.add_argument("--label-column", default="label", help="label column of --data")
    parser.add_argument(
        "--group-column",
        default="ped_id",
        help=f"pedestrian column of --data; {split}",
    )


def load_pose_data(args, models, command="compare"):
    """``(X, y, groups, description)`` from ``--data`` / ``--jaad --openpose`` / the default.

    Shared with ``skcross train``; ``command`` prefixes what it prints;
    ``models(layout)`` gives the (unfitted) models the poses are for, whose
    rules say which poses are usable. Resolves ``args.layout`` (read from a
    ``--data`` table's columns when not given).
    """
    if args.openpose and not args.jaad:
        raise CommandError("--openpose needs --jaad ROOT (the JAAD annotations).")
    if not (args.jaad or args.data) and args.layout not in (None, "coco18"):
        raise CommandError("--layout is for --data or --jaad; the synthetic poses are COCO-18.")
    if not args.data:  # the synthetic poses are COCO-18, JAAD's are converted to it
        args.layout = args.layout or "coco18"
    if args.jaad:
        if not args.openpose:
            raise CommandError("--jaad needs --openpose DIR (the OpenPose JSON output).")
        from ..datasets import load_jaad, read_openpose

        frame, report = load_jaad(
            args.jaad,
            read_openpose(args.openpose),
            mapping=args.mapping,
            layout=args.layout,
            return_report=True,
        )
        print(f"skcross {command}: JAAD filters:\n{report}", file=sys.stderr)
        if frame.empty:
            raise CommandError(
                f"no JAAD pose is left after the filters above; nothing to {command}."
            )
        # JAAD pedestrian ids are per video: the pedestrian is (video, ped_id)
        pedestrian = frame["video"].astype(str) + "/" + frame["ped_id"].astype(str)
        frame = frame.assign(pedestrian=pedestrian)
        source = str(args.jaad)
        X, y, groups = _from_frame(frame, args.layout, "label", "pedestrian", source, command)
        X, y, groups = _usable_only(X, y, groups, args, source, command, models)
        return X, y, groups, f"JAAD {args.jaad} with OpenPose {args.openpose}, {len(y)} poses"
    if args.data:
        frame = read_table(args.data, "--data file")
        if frame.empty:
            raise CommandError(f"{args.data} holds no poses (only a header).")
        if args.layout is None:  # resolved here for what follows (models, reports)
            args.layout = looks_like_layout(frame.columns) or "coco18"
            print(f"skcross {command}: {args.data}: layout {args.layout} (from its columns; "
                  "--layout sets it)", file=sys.stderr)  # fmt: skip
        X, y, groups = _from_frame(
            frame, args.layout, args.label_column, args.group_column, str(args.data), command
        )
        X, y, groups = _usable_only(X, y, groups, args, str(args.data), command, models)
        return X, y, groups, f"{args.data}, {len(y)} poses"
    from ..datasets import load_synthetic, make_crossing_poses

    if args.quick:
        X, y, groups = make_crossing_poses(
            _QUICK_SAMPLES, estimator="mixed", random_state=args.seed
        )
        source = "synthetic data (--quick, estimator='mixed')"
    else:
        X, y, groups = load_synthetic()
        source = "synthetic default data set"
    X, y, groups = _usable_only(X, y, groups, args, source, command, models)
    return X, y, groups, f"{source}, {len(y)} poses"


def _usable_only(X, y, groups, args, source, command, models):
    """The poses of ``X`` that every model of ``models(layout)`` can use (with their
    labels and pedestrians).

    An unusable pose (no centre, too few keypoints, flat, no scale: each model
    by its own normalizer's rule, :func:`skcross.usable_mask`) would reach the
    network as a row of NaN and be trained and scored on; the models of one
    comparison are scored on the same poses. The data is checked once, by its
    own rows. ``--unusable drop`` drops such poses with a line saying how
    many, why and where; ``refuse`` stops.
    """
    reason = np.zeros(len(y), dtype=np.int8)
    for model in models(args.layout):
        here = unusable_reasons(model, X)
        reason = np.where(reason == 0, here, reason)  # the first model's reason wins
    if not reason.any():
        return X, y, groups
    labels = X.index if hasattr(X, "index") else None
    found = describe_invalid_poses(reason, labels)
    if args.unusable == "refuse":
        where = " Rows count from 0, header excluded; drop them first" if args.data else ""
        raise ValueError(f"{source}: {found}{where} (or pass --unusable drop).")
    keep = reason == 0
    if not keep.any():
        raise ValueError(f"{source}: {found} No usable pose is left; nothing to {command}.")
    X = X[keep]
    print(
        f"skcross {command}: {source}: {found} Dropped them: {len(X)} poses left "
        "(--unusable refuse stops instead).",
        file=sys.stderr,
    )
    return X, y[keep], None if groups is None else groups[keep]


def _from_frame(frame, layout, label_column, group_column, source, command):
    """Pose columns, labels and pedestrians of a tidy pose table."""
    if label_column not in frame:
        raise ValueError(
            f"{source} has no label column {label_column!r}; its columns are "
            f"{list(frame.columns)[:12]}... (set --label-column)."
        )
    spec = get_layout(layout)
    columns = [name for name in keypoint_columns(spec, confidence=True) if name in frame]
    used = gathered_keypoints(spec)
    absent = [name for name in keypoint_columns(spec, keypoints=used) if name not in frame]
    if absent:
        raise ValueError(
            f"{source} lacks the {layout} keypoint columns {absent}; it needs "
            "<keypoint>_x, <keypoint>_y (and optionally <keypoint>_c) columns for "
            f"{list(used)} (set --layout for another keypoint layout)."
        )
    check_numbers(frame, columns, source)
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
    return frame[columns], frame[label_column].to_numpy(dtype=object), groups


def _write(result, out, command, X, layout):
    """Every result file, into a staging folder that replaces ``out`` once complete."""
    with output_folder(out, command=command) as folder:
        write_table(result.scores, folder / "scores.csv")
        summary = result.summary()
        summary.columns = [f"{metric}_{stat}" for metric, stat in summary.columns]
        write_table(summary, folder / "summary.csv", index=True)
        write_table(result.difference_summary(), folder / "paired_differences.csv", index=True)
        best = result.best_params.assign(params=result.best_params["params"].map(repr))
        write_table(best, folder / "best_params.csv")
        write_table(result.predictions, folder / "predictions.csv")
        for model in result.models:
            write_table(result.per_class_report(model), folder / f"per_class_{model}.csv")
            figure = result.plot_confusion_matrix(model).figure_
            write_figure(figure, folder / f"confusion_{model}.png")
        for metric in _FIGURE_METRICS:
            if metric in result.metrics:
                write_figure(result.plot(metric).figure, folder / f"fold_scores_{metric}.png")
        _write_robustness(result, X, layout, folder)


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
