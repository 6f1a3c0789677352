"""``skcross compare``: the main job, the paper MLP against the baselines."""

import sys
import time
from pathlib import Path

from .._io import check_not_an_input, check_output_folder, output_folder, write_figure, write_table
from .._parallel import capped_n_jobs
from .._pipelines import available_models, canonical_model_name, make_model, model_names_text
from ..metrics import format_per_class_report
from ..model_selection._compare import compare_models
from ._common import CommandError, int_at_least, n_jobs, nonnegative_int
from ._pose_data import (
    add_labels_argument,
    add_pose_data_arguments,
    load_pose_data,
    pose_data_inputs,
)

__all__ = ["register", "run_compare"]

# --quick: less data (6,000 synthetic poses, read by load_pose_data), fewer folds and
# smaller baseline grids, for CI and a first look; the MLP is the paper's own (768x768,
# 50 epochs, no search)
_QUICK_FOLDS = 3
_QUICK_GRIDS = {"svm": {"svm__C": [10.0]}, "logreg": {"logreg__C": [1e-3, 1e-2]}}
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
    or model trained; errors raise :class:`skcross.cli._common.CommandError` (or
    ``ValueError``), which ``skcross`` prints in one line with exit code 2.
    """
    started = time.perf_counter()
    models = _model_names(args.models)
    if args.out is not None:
        check_output_folder(args.out)
        check_not_an_input(args.out, pose_data_inputs(args), folder=True)
    X, y, groups, description, labels = load_pose_data(
        args, lambda layout: [make_model(name, layout) for name in models]
    )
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
    fits = len(models) * folds  # the model/fold fits compare_models runs in parallel
    if args.scheduler:
        from distributed import Client

        with Client(args.scheduler):
            n_jobs = -1 if args.n_jobs is None else args.n_jobs
            n_jobs = capped_n_jobs(n_jobs, fits, command="compare", tasks="model/fold fits",
                                   local=False)  # fmt: skip
            result = compare_models(models, X, y, n_jobs=n_jobs, backend="dask", **kwargs)
    else:
        n_jobs = capped_n_jobs(args.n_jobs, fits, command="compare", tasks="model/fold fits")
        result = compare_models(models, X, y, n_jobs=n_jobs, **kwargs)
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
