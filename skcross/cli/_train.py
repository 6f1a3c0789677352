"""``skcross train``: train a model, print its held-out score, write a model file.

::

    skcross train --out model.skcross                       # synthetic default data
    skcross train --data poses.csv --model svm --out svm.skcross
    skcross train --jaad JAAD --openpose openpose_json --out jaad.skcross
    skcross train --data poses.parquet --label-column label_paper --where split=train \
        --model robust --out robust.skcross

Every argument and the output path are checked before any data is read or
any model trained; problems are one line (``skcross train: error: ...``).

It prints the held-out score: balanced accuracy (the headline), the recall
of each class, the confusion matrix, then accuracy and macro F1; and writes
them, with the data summary and the recipe, to ``<out stem>.metrics.json``
beside the model file (``robust.metrics.json``), atomically. On a terminal
(stderr a TTY) it shows the progress of the fits: a line per fit and, for
the MLP models, skorch's progress bar and epoch table, on stderr; piped or
redirected it is quiet (``--progress`` / ``--no-progress`` choose).
"""

import contextlib
import json
import sys
import time
from argparse import BooleanOptionalAction
from pathlib import Path

from .._io import check_not_an_input, check_output_file, write_json
from .._pipelines import canonical_model_name
from ._common import check_model_file_output
from ._pose_data import (
    add_labels_argument,
    add_pose_data_arguments,
    check_source_args,
    load_pose_data,
    pose_data_inputs,
)

__all__ = ["register", "run_train"]


def register(subparsers):
    """Add the ``train`` subcommand."""
    parser = subparsers.add_parser(
        "train",
        help="train a model and write it to a model file",
        description=(
            "Score a model on held-out pedestrians (a grouped split), then fit it on all "
            "the data and write it, with its metadata (layout, classes, data summary, "
            "scores, version), to a model file that skcross.load_model reads. Without "
            "a data argument it trains on the embedded synthetic data set. It prints the "
            "held-out balanced accuracy (the headline), each class's recall, the confusion "
            "matrix, accuracy and macro F1, and writes them to <stem>.metrics.json."
        ),
    )
    add_pose_data_arguments(parser, split="the held-out split never splits one")
    parser.add_argument(
        "--model",
        default="mlp",
        help="one of: mlp (the paper's MLP on imputed poses; default; also called "
        "paper), robust (an MLP that reads missing keypoints itself, for real partial "
        "poses; what the built-in model is), svm (Fang features + SVM, Platt-calibrated "
        "probabilities) or logreg (logistic regression on the normalized pose). "
        "The names of skcross compare --models",
    )
    add_labels_argument(parser)
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the model's final estimator, VALUE read as JSON if it "
        "parses (--param max_epochs=20 --param hidden_layer_sizes=[256,256]); repeatable",
    )
    parser.add_argument(
        "--out",
        metavar="FILE",
        type=Path,
        required=True,
        help="model file to write; the held-out scores also go to <stem>.metrics.json beside it",
    )
    parser.add_argument(
        "--test-size",
        type=float,
        default=0.2,
        help="held-out fraction of the pedestrians for the printed score (default 0.2)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the split and the model (default 0)"
    )
    parser.add_argument(
        "--progress",
        action=BooleanOptionalAction,
        default=None,
        help="show the fits' progress on stderr (a line per fit; the MLP's epoch log); "
        "default: when stderr is a terminal",
    )
    # the data loading shared with ``skcross compare`` reads its --quick
    parser.set_defaults(func=run_train, quick=False)
    return parser


def _parse_params(pairs):
    params = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or not name:
            raise ValueError(f"--param {pair!r}: expected NAME=VALUE, e.g. max_epochs=20.")
        try:
            value = json.loads(text)
        except ValueError:
            value = text  # a plain string, e.g. --param kernel=linear
        params[name] = value
    return params


def _check_args(args):
    """Every argument, before any data is read: a one-line error for the first bad one."""
    try:
        args.model = canonical_model_name(args.model)  # "paper" is "mlp"
    except ValueError as error:
        raise ValueError(f"--model: {error}") from None
    if not 0 < args.test_size <= 0.5:
        raise ValueError(f"--test-size must be in (0, 0.5]; got {args.test_size:g}.")
    check_source_args(args)
    if args.jaad and args.layout not in (None, "coco18"):
        raise ValueError("--layout is for --data; --jaad gives COCO-18 poses (leave --layout out).")
    if args.data is not None and not args.data.is_file():
        raise FileNotFoundError(f"--data {args.data}: no such file.")
    if args.jaad is not None and not args.jaad.is_dir():
        raise FileNotFoundError(f"--jaad {args.jaad}: no such folder.")
    if args.openpose is not None and not args.openpose.exists():  # a folder or a file
        raise FileNotFoundError(f"--openpose {args.openpose}: no such folder or file.")
    check_output_file(args.out, "--out")
    check_output_file(metrics_path(args.out), "--out's metrics file")
    check_model_file_output(args.out, "--out")
    for output in (args.out, metrics_path(args.out)):
        check_not_an_input(output, pose_data_inputs(args))


def metrics_path(out):
    """The metrics JSON written beside the model file ``out``: ``<stem>.metrics.json``."""
    out = Path(out)
    return out.with_name(f"{out.stem}.metrics.json")


def format_scores(scores):
    """The held-out scores of :func:`train_model` as ``skcross train`` prints them."""
    recall = scores["recall"]
    matrix = scores["confusion_matrix"]
    labels = matrix["labels"]
    width = max(6, *(len(label) + 1 for label in labels))
    shown = "  ".join(
        f"{label} {'-' if value is None else f'{value:.3f}'}" for label, value in recall.items()
    )
    lines = [
        f"held-out score ({scores['n_test']} poses of {scores['n_test_pedestrians']} "
        f"pedestrians; {scores['split']}):",
        f"  balanced accuracy {scores['balanced_accuracy']:.3f}",
        f"  recall  {shown}",
        "  confusion matrix (rows: true class, columns: predicted):",
        "  " + " " * width + "".join(f"{label:>{width}}" for label in labels),
    ]
    lines += [
        "  " + f"{label:<{width}}" + "".join(f"{n:>{width}}" for n in row)
        for label, row in zip(labels, matrix["counts"], strict=True)
    ]
    lines.append(f"  accuracy {scores['accuracy']:.3f}  macro F1 {scores['f1_macro']:.3f}")
    return "\n".join(lines)


def imbalance_note(model, y, ratio=2.0):
    """A hint when ``y``'s classes are imbalanced (the largest ``ratio`` times the
    smallest or more) and ``model`` does not weigh them: unweighted, a model learns
    to answer the largest class (on the real JAAD poses, 73 % C)."""
    import numpy as np

    weights = [v for k, v in model.get_params().items() if k.endswith("class_weight")]
    classes, counts = np.unique(np.asarray(y, dtype=str), return_counts=True)
    if not weights or any(w is not None for w in weights) or counts.max() < ratio * counts.min():
        return None
    shares = ", ".join(f"{c} {n / counts.sum():.0%}" for c, n in zip(classes, counts, strict=True))
    return (
        f"the classes are imbalanced ({shares}) and the model does not weigh them, so it "
        "leans to the largest; --param class_weight=balanced weighs every class alike "
        "(as the built-in model's recipe does)."
    )


def run_train(args):
    """Run ``skcross train``; returns the exit code."""
    from ..models._files import save_model
    from ..models._training import make_trainable_model, train_model

    _check_args(args)
    params = _parse_params(args.param)
    built = {}

    def build(layout):  # the model for the data's layout, once that is known
        built["model"] = make_trainable_model(
            args.model, layout, params=params, random_state=args.seed
        )
        return [built["model"]]

    # an unknown name or parameter fails here, before the data is read
    build(args.layout or "coco18")
    started = time.perf_counter()
    X, y, groups, description, labels = load_pose_data(args, build, command="train")
    model = built["model"]
    print(f"skcross train: {args.model} on {description}", file=sys.stderr)
    note = imbalance_note(model, y)
    if note:
        print(f"skcross train: note: {note}", file=sys.stderr)
    recipe = {
        "model": args.model,
        "layout": args.layout,
        "params": params,
        "test_size": args.test_size,
        "random_state": args.seed,
        "command": "skcross train",
    }
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    # skorch prints its epoch table on stdout: on stderr here, beside the progress bar,
    # so that stdout holds the results only
    log = contextlib.redirect_stdout(sys.stderr) if progress else contextlib.nullcontext()
    with log:
        model, metadata = train_model(
            model,
            X,
            y,
            groups,
            labels=labels,
            test_size=args.test_size,
            random_state=args.seed,
            description=description,
            recipe=recipe,
            verbose=int(progress),
        )
    print(format_scores(metadata["scores"]))
    save_model(model, args.out, metadata=metadata)
    print(f"model fitted on all {len(y)} poses written to {args.out}")
    metrics = {
        "model_file": args.out.name,
        "command": getattr(args, "command_line", None),
        **metadata,
    }
    write_json(metrics, metrics_path(args.out))
    print(f"held-out scores written to {metrics_path(args.out)}")
    print(f"skcross train: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0
