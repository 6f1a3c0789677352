"""``skcross tte``: the paper's Time-To-Event test from the command line."""

import argparse
import sys
import time
from pathlib import Path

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
            "tte_summary.txt, tte_rf_histogram.png and tte_sequence.png to --out."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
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
        help="fitted estimator saved with joblib; default: train make_paper_pipeline() "
        "on load_synthetic(estimator='clean'), complete poses as in the paper",
    )
    parser.add_argument("--save-model", type=Path, help="save the trained model here (joblib)")
    parser.add_argument(
        "--predictions", help="column of --data holding predictions; no model is used"
    )
    parser.add_argument("--out", type=Path, default=Path("tte-results"), help="output folder")
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"small fast model {_QUICK_MLP} and {_QUICK_PEDESTRIANS} synthetic pedestrians",
    )
    parser.add_argument(
        "--n-pedestrians",
        type=int,
        help=f"synthetic pedestrians (default {_DEFAULT_PEDESTRIANS}, "
        f"{_QUICK_PEDESTRIANS} with --quick)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of training and sequences")
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads; the paper's small MLP trains no faster on more, and far "
        "slower on a busy machine (0: torch's default)",
    )
    parser.add_argument("--by", default="ped_id", help="pedestrian column(s), comma-separated")
    parser.add_argument("--frame", default="frame", help="frame-number column")
    parser.add_argument("--label", default="label", help="ground-truth column")
    parser.add_argument("--layout", default="coco18", help="keypoint layout of the poses")
    parser.add_argument("--before", type=int, default=5, help="old-state frames in a window")
    parser.add_argument("--after", type=int, default=15, help="new-state frames in a window")
    parser.add_argument(
        "--min-correct", type=int, default=9, help="consecutive correct predictions for a CE"
    )
    parser.add_argument("--horizon", type=int, default=30, help="latest response frame measured")
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate (JAAD: 30)")
    parser.add_argument(
        "--transition",
        type=int,
        help="row of tte_transitions.csv to draw in tte_sequence.png "
        "(default: the first answered before its TTEF, after offset -before)",
    )
    parser.set_defaults(func=run)
    return parser


def _log(message):
    print(message, file=sys.stderr, flush=True)


def _sequences(args):
    import pandas as pd

    if args.data is not None:
        frames = pd.read_csv(args.data)
        _log(f"read {len(frames):,} frames from {args.data}")
        return frames
    from ..datasets import make_crossing_sequences

    n = args.n_pedestrians or (_QUICK_PEDESTRIANS if args.quick else _DEFAULT_PEDESTRIANS)
    # a different seed from the training set's, so no test pedestrian is a training one;
    # tracks long enough to see a response start as late as the horizon
    frames = make_crossing_sequences(
        n,
        frames_before=max(15, args.before),
        frames_after=max(30, args.horizon + args.min_correct),
        layout=args.layout,
        random_state=args.seed + 1,
    )
    _log(f"synthetic sequences: {n} pedestrians, {len(frames):,} frames")
    return frames


def _model(args):
    import joblib

    if args.model is not None:
        _log(f"loading model from {args.model}")
        return joblib.load(args.model)
    from .._pipelines import make_paper_pipeline
    from ..datasets import load_synthetic

    X, y, _ = load_synthetic(estimator="clean")  # the paper trained on complete poses
    params = dict(_QUICK_MLP) if args.quick else {}
    model = make_paper_pipeline(args.layout, random_state=args.seed, **params)
    _log(f"training the paper pipeline on {len(y):,} synthetic poses {params or ''}...")
    start = time.perf_counter()
    model.fit(X, y)
    _log(f"trained in {time.perf_counter() - start:.1f} s")
    if args.save_model is not None:
        joblib.dump(model, args.save_model)
        _log(f"saved the model to {args.save_model}")
    return model


def run(args):
    """Run the TTE test as the command line asked; returns the exit code."""
    if args.predictions is not None and (args.data is None or args.model is not None):
        raise SystemExit("skcross tte: --predictions needs --data and no --model.")
    if not args.threads:
        return _run(args)
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    try:
        return _run(args)
    finally:  # main() may be called in-process (tests, notebooks)
        torch.set_num_threads(previous)


def _run(args):
    from ._tte import tte_report

    frames = _sequences(args)
    estimator = None if args.predictions is not None else _model(args)
    report = tte_report(
        estimator,
        frames,
        predictions=args.predictions,
        label=args.label,
        by=[c.strip() for c in args.by.split(",")],
        frame=args.frame,
        before=args.before,
        after=args.after,
        min_correct=args.min_correct,
        horizon=args.horizon,
        fps=args.fps,
        layout=args.layout,
    )
    text = report.to_text()
    print(text)
    print()
    print(report.by_transition().to_string())

    args.out.mkdir(parents=True, exist_ok=True)
    report.transitions.to_csv(args.out / "tte_transitions.csv", index_label="transition")
    (args.out / "tte_summary.txt").write_text(text + "\n")
    report.plot_histogram().figure.savefig(args.out / "tte_rf_histogram.png", dpi=120)
    if report.transitions["evaluated"].any():
        ax = report.plot_sequence(args.transition)
        ax.figure.savefig(args.out / "tte_sequence.png", dpi=120)
    else:
        _log("no evaluated transition: tte_sequence.png not written")
    _log(f"wrote {args.out}/tte_transitions.csv, tte_summary.txt and the figures")
    return 0
