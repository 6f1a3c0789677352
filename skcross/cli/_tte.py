"""``skcross tte``: the paper's Time-To-Event test from the command line."""

import sys
import time
from pathlib import Path

from .._io import (
    atomic_output,
    check_not_an_input,
    check_output_file,
    check_output_folder,
    output_folder,
    read_table,
    write_figure,
    write_table,
)
from .._memory import check_memory
from ..models._files import layout_of, save_model
from ..pose._convert import in_model_layout
from ..pose._layouts import available_layouts, detect_layout, layout_columns
from ._common import (
    CommandError,
    DefaultsOnceFormatter,
    check_model_file_output,
    load_model_file,
    nonnegative_int,
    positive_float,
    positive_int,
)

__all__ = ["register", "run"]

# --quick: a small, fast model and fewer synthetic pedestrians (CI, README)
_QUICK_MLP = {"hidden_layer_sizes": (256, 256), "max_epochs": 20}
_QUICK_PEDESTRIANS = 40
# 20 tracks of each of the 5 kinds of state change
_DEFAULT_PEDESTRIANS = 100


def register(subparsers):
    """Add the ``tte`` subcommand."""
    parser = subparsers.add_parser(
        "tte",
        description=(
            "The paper's TTE test (Sec. IV-D). Trains the paper pipeline on the synthetic "
            "training set (or loads --model), predicts every frame of the sequences "
            "(synthetic by default, or --data), and reports the response frame RF and "
            "CRT = RF / fps of every transition. Writes tte_transitions.csv, "
            "tte_summary.txt, tte_rf_histogram.png, tte_sequence.png and _manifest.json "
            "to --out. Every argument and output path is checked before any work."
        ),
        formatter_class=DefaultsOnceFormatter,
    )
    parser.add_argument(
        "--data",
        type=Path,
        help="tidy per-frame CSV (pedestrian columns, frame, label, keypoint columns); "
        "default: make_crossing_sequences()",
    )
    parser.add_argument(
        "--model",
        type=Path,
        help="model file from skcross train / skcross.save_model, read as skcross "
        "predict --model reads it (no code in the file runs; pickle/joblib files are "
        "refused); default: train make_paper_pipeline() on "
        "load_synthetic(estimator='clean'), complete poses as in the paper",
    )
    parser.add_argument(
        "--any-version",
        action="store_true",
        help="use a --model file written by another skcross version (default: refuse it)",
    )
    parser.add_argument(
        "--save-model",
        type=Path,
        help="write the trained model to this model file (skcross.save_model: what "
        "skcross predict --model and skcross.load_model read)",
    )
    parser.add_argument(
        "--predictions", help="column of --data holding predictions; no model is used"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("tte-results"),
        help="output folder: new, empty or an earlier run's, which is replaced whole "
        "once this run is done",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"small fast model {_QUICK_MLP} and {_QUICK_PEDESTRIANS} synthetic pedestrians",
    )
    parser.add_argument(
        "--n-pedestrians",
        type=positive_int,
        help=f"synthetic pedestrians (default {_DEFAULT_PEDESTRIANS}, "
        f"{_QUICK_PEDESTRIANS} with --quick)",
    )
    parser.add_argument(
        "--seed", type=nonnegative_int, default=0, help="seed of training and sequences"
    )
    parser.add_argument(
        "--threads",
        type=nonnegative_int,
        default=1,
        help="torch threads; the paper's small MLP trains no faster on more, and far "
        "slower on a busy machine (0: torch's own choice)",
    )
    parser.add_argument("--by", default="ped_id", help="pedestrian column(s), comma-separated")
    parser.add_argument("--frame", default="frame", help="frame-number column")
    parser.add_argument("--label", default="label", help="ground-truth column")
    parser.add_argument(
        "--layout",
        choices=available_layouts(),
        help="keypoint layout of the poses (default: the one --data's columns name; for "
        "the synthetic sequences and the model trained, --model's layout, else coco18); "
        "poses in another layout than the model's are converted to it, as skcross "
        "predict does",
    )
    parser.add_argument(
        "--before", type=nonnegative_int, default=5, help="old-state frames in a window"
    )
    parser.add_argument(
        "--after", type=positive_int, default=15, help="new-state frames in a window"
    )
    parser.add_argument(
        "--min-correct",
        type=positive_int,
        default=9,
        help="consecutive correct predictions for a CE",
    )
    parser.add_argument(
        "--horizon", type=nonnegative_int, default=30, help="latest response frame measured"
    )
    parser.add_argument("--fps", type=positive_float, default=30.0, help="frame rate (JAAD: 30)")
    parser.add_argument(
        "--transition",
        type=nonnegative_int,
        help="row of tte_transitions.csv to draw in tte_sequence.png "
        "(default: the first answered before its TTEF, after offset -before)",
    )
    parser.set_defaults(func=run)
    return parser


def _log(message):
    print(message, file=sys.stderr, flush=True)


def _sequences(args, layout):
    """The frames to test; ``layout`` is the synthetic sequences' (--data has its own)."""
    if args.data is not None:
        frames = read_table(args.data, "--data file")
        _log(f"read {len(frames):,} frames from {args.data}")
        return frames
    from ..datasets import make_crossing_sequences  # lazy: pandas and scikit-learn (~1.5 s)

    n = _n_pedestrians(args)
    # tracks long enough to see a response start as late as the horizon
    before, after = max(15, args.before), max(30, args.horizon + args.min_correct)
    check_memory(n * (before + after), f"--n-pedestrians {n}")
    # a different seed from the training set's, so no test pedestrian is a training one
    frames = make_crossing_sequences(
        n, frames_before=before, frames_after=after, layout=layout, random_state=args.seed + 1
    )
    _log(f"synthetic sequences: {n} pedestrians, {len(frames):,} frames")
    return frames


def _n_pedestrians(args):
    if args.n_pedestrians is not None:
        return args.n_pedestrians
    return _QUICK_PEDESTRIANS if args.quick else _DEFAULT_PEDESTRIANS


def _load(args):
    """The --model file's model: the same trust rules and errors as predict's."""
    _log(f"loading model from {args.model}")
    return load_model_file(args.model, command="tte", any_version=args.any_version)[0]


def _model(args, layout):
    """The paper pipeline this run trains (written to --save-model when given)."""
    # lazy: pandas and scikit-learn (~1.5 s), for the runs that train only
    from .._pipelines import make_paper_pipeline
    from ..datasets import load_synthetic

    # the paper trained on complete poses
    X, y, _ = load_synthetic(estimator="clean", layout=layout)
    params = dict(_QUICK_MLP) if args.quick else {}
    model = make_paper_pipeline(layout, random_state=args.seed, **params)
    _log(f"training the paper pipeline on {len(y):,} synthetic poses {params or ''}...")
    start = time.perf_counter()
    model.fit(X, y)
    _log(f"trained in {time.perf_counter() - start:.1f} s")
    if args.save_model is not None:
        recipe = {"command": "skcross tte", "layout": layout, "params": params,
                  "random_state": args.seed}  # fmt: skip
        data = {"description": "load_synthetic(estimator='clean')", "n_poses": int(len(y))}
        save_model(model, args.save_model, metadata={"recipe": recipe, "data": data})
        _log(f"saved the model to {args.save_model}")
    return model


def _check_arguments(args):
    """Everything that can be checked before reading data or training a model."""
    if args.predictions is not None and (args.data is None or args.model is not None):
        raise CommandError("--predictions needs --data and no --model.")
    if args.save_model is not None:
        if args.model is not None or args.predictions is not None:
            raise CommandError("--save-model saves a model this run trains: drop --model.")
        check_output_file(args.save_model, "--save-model file")
        check_model_file_output(args.save_model, "--save-model")
    if args.any_version and args.model is None:
        raise CommandError("--any-version is for --model FILE.")
    check_output_folder(args.out)
    if args.save_model is not None and args.save_model.absolute().is_relative_to(
        args.out.absolute()
    ):
        raise CommandError(
            f"--save-model {args.save_model} is inside --out {args.out}, which is replaced "
            "whole by each run; save the model elsewhere."
        )
    for option, path in (("--data", args.data), ("--model", args.model)):
        if path is not None and not path.is_file():
            raise FileNotFoundError(f"{option} file not found: {path}")
    inputs = [("--data file", args.data), ("--model file", args.model)]
    check_not_an_input(args.out, inputs, folder=True)
    if args.save_model is not None:
        check_not_an_input(args.save_model, inputs, option="--save-model")


def _check_data(args, frames, by):
    """The --data table, checked by the library's rule but named by its file, before training."""
    from ..metrics._tte import check_frames  # lazy: pandas and scikit-learn (~1.5 s)

    # a header with every needed column: there is just nothing to test
    if frames.empty and {*by, args.frame, args.label} <= set(frames.columns):
        raise CommandError(f"{args.data} holds no frames (only a header).")
    try:
        check_frames(frames, label=args.label, by=by, frame=args.frame)  # sorted later
    except ValueError as error:
        raise CommandError(f"{args.data}: {error}") from None


def _check_transition(args, frames, by):
    """--transition must name an evaluated transition; found before any training."""
    if args.transition is None:
        return
    from ..metrics._tte import find_transitions  # lazy: pandas and scikit-learn (~1.5 s)

    table = find_transitions(
        frames, label=args.label, by=by, frame=args.frame, before=args.before, after=args.after
    )
    if args.transition not in table.index:
        raise CommandError(
            f"--transition {args.transition}: the sequences have {len(table)} transitions "
            f"(rows 0 to {len(table) - 1} of tte_transitions.csv)."
        )
    reason = table.loc[args.transition, "skip_reason"]
    if isinstance(reason, str) and reason:
        evaluated = table.index[table["skip_reason"].isna()].tolist()
        raise CommandError(
            f"--transition {args.transition} is skipped by the TTE test ({reason}); "
            f"evaluated transitions are rows {evaluated[:10]}."
        )


def run(args):
    """Run the TTE test as the command line asked; returns the exit code."""
    _check_arguments(args)
    if not args.threads:
        return _run(args)
    import torch  # lazy: ~1.5 s, not needed by --help or a refused argument

    previous = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    try:
        return _run(args)
    finally:  # main() may be called in-process (tests, notebooks)
        torch.set_num_threads(previous)


def _frames_layout(args, frames, model_layout):
    """The layout of the frames: --layout, else the synthetic sequences' or --data's."""
    if args.layout is not None:
        return args.layout
    if args.data is None:
        return model_layout or "coco18"
    try:
        return detect_layout(frames, parameter="--layout").name
    except ValueError:  # no keypoint columns of a layout: the model says what it needs
        return "coco18"


def _in_model_layout(args, frames, layout, model_layout):
    """``frames`` converted to the model's layout, as skcross predict converts its input."""
    if model_layout is None or layout == model_layout:
        return frames
    source = args.data if args.data is not None else f"the synthetic {layout} sequences"
    try:
        resolved = layout_columns(layout), layout_columns(model_layout)
        converted = in_model_layout(frames, *resolved, source=source, model=str(args.model))
    except ValueError as error:
        if args.data is not None:
            raise
        # the synthetic sequences can be made in the model's layout instead
        raise CommandError(
            f"{error}; or drop --layout {layout} (the synthetic sequences are then made in "
            f"{model_layout})."
        ) from None
    _log(f"converted the {layout} poses to the model's {model_layout} layout")
    return converted


def _run(args):
    from ..metrics._tte import tte_report  # lazy: pandas and scikit-learn (~1.5 s)

    by = [c.strip() for c in args.by.split(",")]
    # a --model file is read first: a refused one stops the run before any work
    estimator = _load(args) if args.model is not None else None
    # the layout the pipeline was fitted on (its selector's, as model files record it)
    model_layout = getattr(layout_of(estimator), "name", None)
    frames = _sequences(args, args.layout or model_layout or "coco18")
    if args.data is not None:
        _check_data(args, frames, by)
    _check_transition(args, frames, by)
    layout = _frames_layout(args, frames, model_layout)
    if estimator is None and args.predictions is None:
        estimator = _model(args, layout)
        model_layout = layout
    if args.predictions is None:
        frames = _in_model_layout(args, frames, layout, model_layout)
    report = tte_report(
        estimator,
        frames,
        predictions=args.predictions,
        label=args.label,
        by=by,
        frame=args.frame,
        before=args.before,
        after=args.after,
        min_correct=args.min_correct,
        horizon=args.horizon,
        fps=args.fps,
        layout=model_layout or layout,
    )
    text = report.to_text()
    print(text)
    print()
    print(report.by_transition().to_string())

    with output_folder(args.out, command=getattr(args, "command_line", None)) as folder:
        write_table(report.transitions, folder / "tte_transitions.csv", index_label="transition",
                    index=True)  # fmt: skip
        with atomic_output(folder / "tte_summary.txt") as tmp:
            tmp.write_text(text + "\n")
        write_figure(report.plot_histogram().figure, folder / "tte_rf_histogram.png")
        if report.transitions["evaluated"].any():
            ax = report.plot_sequence(args.transition)
            write_figure(ax.figure, folder / "tte_sequence.png")
        else:
            _log("no evaluated transition: tte_sequence.png not written")
    _log(f"wrote {args.out}/tte_transitions.csv, tte_summary.txt and the figures")
    return 0
