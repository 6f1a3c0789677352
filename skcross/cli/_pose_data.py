"""The data arguments ``skcross compare`` and ``skcross train`` share, and the loading.

``--data`` / ``--jaad --openpose`` (``--poses``) / the synthetic default,
``--layout``, ``--unusable``, ``--label-column``, ``--group-column``,
``--where``, ``--paper-filters`` and ``--labels``: read into poses, labels and
pedestrians the same way for both commands (a ``--data`` table through
:func:`skcross.datasets.load_pose_table`, as the API reads it). A module
of its own, below both commands, so neither imports the other.
"""

import sys
from numbers import Integral
from pathlib import Path

import numpy as np

from .. import datasets
from .._classes import check_labels, format_names
from .._io import read_table
from ..datasets._pose_table import parse_where
from ..pose._layouts import available_layouts
from ..pose._normalization import describe_invalid_poses
from ..pose._usable import unusable_reasons
from ._common import CommandError

__all__ = [
    "add_labels_argument",
    "add_pose_data_arguments",
    "load_pose_data",
    "parse_labels",
    "pose_data_inputs",
]

# synthetic poses of --quick (skcross compare)
_QUICK_SAMPLES = 6000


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
    :func:`skcross._classes.check_labels`'s rule, which ``compare_models``
    and ``train_model`` apply before any fit.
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
        metavar="TABLE",
        type=Path,
        help="labelled poses as CSV or Parquet: <kp>_x, <kp>_y (optionally <kp>_c) columns, "
        "a label column and a pedestrian column (see --label-column, --group-column); rows "
        "with an empty label are dropped and counted (skcross.datasets.load_pose_table)",
    )
    source.add_argument(
        "--jaad",
        metavar="ROOT",
        type=Path,
        help="JAAD annotations root (with annotations/); needs --openpose",
    )
    parser.add_argument(
        "--openpose",
        "--poses",
        dest="openpose",
        metavar="PATH",
        type=Path,
        help="the pose estimator's output for the JAAD videos (with --jaad): a folder of "
        "OpenPose JSON, an AlphaPose results JSON, MMPose predictions, ... (any format "
        "skcross predict reads; --poses is another name)",
    )
    parser.add_argument(
        "--mapping",
        choices=datasets.MAPPINGS,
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
    parser.add_argument(
        "--label-column",
        default="label",
        help="label column of --data (default label; label_paper or label_cross for the "
        "JAAD AlphaPose set)",
    )
    parser.add_argument(
        "--group-column",
        default=None,
        help=f"pedestrian column of --data (default ped_id, where the table has one; a "
        f"column named here must be there); {split}",
    )
    parser.add_argument(
        "--where",
        action="append",
        default=[],
        metavar="COLUMN=VALUE",
        help="keep only the rows of --data (or of the --jaad table) whose COLUMN holds VALUE, "
        "or one of VALUE,VALUE (compared as text), e.g. --where split=train to train on "
        "the train split only; repeatable (every condition must hold); the rows left out "
        "are counted",
    )
    parser.add_argument(
        "--paper-filters",
        action="store_true",
        help="apply the paper's JAAD filters to --data (box wider than 60 px, mean "
        "confidence of the 9 stable keypoints at least 0.6 and each at least 0.5: "
        "skcross.datasets.filter_poses), printing what each removes; --jaad applies them "
        "always",
    )


def load_pose_data(args, models, command="compare"):
    """``(X, y, groups, description, labels)`` from ``--data`` / ``--jaad --openpose`` /
    the default; ``labels`` are the parsed ``--labels`` (None without the option).

    Shared with ``skcross train``; ``command`` prefixes what it prints;
    ``models(layout)`` gives the (unfitted) models the poses are for, whose
    rules say which poses are usable. Sets ``args.layout`` to the data's
    (read from a ``--data`` table's columns when not given). The labels are
    checked against ``--labels`` here, so that an error names the label
    column and the option, not the API's ``y`` and ``labels=``. The one
    reader of ``args``: what it calls takes plain values.
    """
    check_source_args(args)
    data, jaad = args.data, args.jaad
    X, y, groups, source, what, args.layout = _read_poses(
        data, jaad, args.openpose, mapping=args.mapping, layout=args.layout,
        where=args.where, paper_filters=args.paper_filters, label_column=args.label_column,
        group_column=args.group_column, quick=args.quick, seed=args.seed, command=command,
    )  # fmt: skip
    X, y, groups = _usable_only(X, y, groups, models(args.layout), args.unusable,
                                source=source, table=bool(data), command=command)  # fmt: skip
    description = f"{what}, {len(y)} poses"
    labels = None
    if getattr(args, "labels", None) is not None:
        labels = parse_labels(args.labels, y)
        if data:
            name = f"the --data column {args.label_column!r}"
        elif jaad:
            name = f"the JAAD label column (--mapping {args.mapping})"
        else:
            name = "the synthetic data's label column"
        check_labels(y, labels, y_name=name, option="--labels")
    return X, y, groups, description, labels


def pose_data_inputs(args):
    """The files and folders :func:`load_pose_data` reads, as ``(option, path)`` pairs
    for :func:`skcross._io.check_not_an_input` (None for an option not given)."""
    from ._data import jaad_inputs

    return [("--data file", args.data), *jaad_inputs(args.jaad, "--jaad"),
            ("--openpose", args.openpose)]  # fmt: skip


def check_source_args(args):
    """``--jaad`` and ``--openpose`` come together (checked before any data is read)."""
    if args.openpose and not args.jaad:
        raise CommandError("--openpose needs --jaad ROOT (the JAAD annotations).")
    if args.jaad and not args.openpose:
        raise CommandError(
            "--jaad needs --openpose DIR (the OpenPose JSON output; or --poses PATH: any "
            "pose estimator's output)."
        )


def _read_poses(data, jaad, openpose, *, mapping, layout, where, paper_filters, label_column,
                group_column, quick, seed, command):  # fmt: skip
    """``(X, y, groups, source, what, layout)``: the poses of a ``--data`` table, of
    JAAD, or the synthetic ones; ``source`` names them in errors, ``what`` in the
    description, ``layout`` is theirs."""
    if not (jaad or data) and layout not in (None, "coco18"):
        raise CommandError("--layout is for --data or --jaad; the synthetic poses are COCO-18.")
    if not (jaad or data) and where:
        raise CommandError("--where selects rows of --data or --jaad; the synthetic poses "
                           "have no columns to select by.")  # fmt: skip
    if not data and paper_filters:
        raise CommandError("--paper-filters is for --data (--jaad applies them always).")
    if not data:  # the synthetic poses are COCO-18, JAAD's are converted to it
        layout = layout or "coco18"
    if jaad:
        frame, report = datasets.load_jaad(
            jaad, openpose, mapping=mapping, layout=layout, return_report=True
        )  # openpose: any format read_poses reads
        print(f"skcross {command}: JAAD filters:\n{report}", file=sys.stderr)
        if frame.empty:
            raise CommandError(
                f"no JAAD pose is left after the filters above; nothing to {command}."
            )
        # JAAD pedestrian ids are per video: the pedestrian is (video, ped_id)
        pedestrian = frame["video"].astype(str) + "/" + frame["ped_id"].astype(str)
        frame = frame.assign(pedestrian=pedestrian)
        X, y, groups = _from_frame(frame, "label", "pedestrian", layout, where, str(jaad),
                                   command)  # fmt: skip
        return X, y, groups, str(jaad), f"JAAD {jaad} with poses {openpose}", X.attrs["layout"]
    if data:
        frame = read_table(data, "--data file")
        if frame.empty:
            raise CommandError(f"{data} holds no poses (only a header).")
        if paper_filters:
            frame = _paper_filters(frame, layout, str(data), command)
        X, y, groups = _from_frame(frame, label_column, group_column, layout, where, str(data),
                                   command)  # fmt: skip
        if layout is None:
            print(f"skcross {command}: {data}: layout {X.attrs['layout']} (from its columns; "
                  "--layout sets it)", file=sys.stderr)  # fmt: skip
        return X, y, groups, str(data), str(data), X.attrs["layout"]
    if quick:
        X, y, groups = datasets.make_crossing_poses(
            _QUICK_SAMPLES, estimator="mixed", random_state=seed
        )
        source = "synthetic data (--quick, estimator='mixed')"
    else:
        X, y, groups = datasets.load_synthetic()
        source = "synthetic default data set"
    return X, y, groups, source, source, layout


def _usable_only(X, y, groups, models, unusable, *, source, table, command):
    """The poses of ``X`` that every model of ``models`` can use (with their labels
    and pedestrians).

    An unusable pose (no centre, too few keypoints, flat, no scale: each model
    by its own normalizer's rule, :func:`skcross.usable_mask`) would reach the
    network as a row of NaN and be trained and scored on; the models of one
    comparison are scored on the same poses. The data is checked once, by its
    own rows. ``unusable="drop"`` drops such poses with a line saying how
    many, why and where; ``"refuse"`` stops (``table``: the rows are a file's).
    """
    reason = np.zeros(len(y), dtype=np.int8)
    for model in models:
        here = unusable_reasons(model, X)
        reason = np.where(reason == 0, here, reason)  # the first model's reason wins
    if not reason.any():
        return X, y, groups
    labels = X.index if hasattr(X, "index") else None
    found = describe_invalid_poses(reason, labels)
    if unusable == "refuse":
        where = " Rows count from 0, header excluded; drop them first" if table else ""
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


def _paper_filters(frame, layout, source, command):
    """``--paper-filters``: :func:`skcross.datasets.filter_poses` on ``frame``, with its
    report printed."""
    kept, report = datasets.filter_poses(frame, layout=layout, return_report=True)
    report.what = "rows"
    print(f"skcross {command}: {source}: the paper's filters:\n{report}", file=sys.stderr)
    if kept.empty:
        raise CommandError(
            f"{source}: no pose is left after the paper's filters; nothing to {command}."
        )
    return kept


def _from_frame(frame, label_column, group_column, layout, where, source, command):
    """Pose columns, labels and pedestrians of a tidy pose table
    (:func:`skcross.datasets.load_pose_table`, with ``--where``; its layout is
    ``X.attrs["layout"]``), printing what was left out."""
    if group_column is not None and group_column not in frame:  # named: a typo is an error
        raise CommandError(
            f"{source}: no column {group_column!r} (--group-column); its columns start "
            f"{format_names(frame.columns, 8)}."
        )
    if group_column is None and "ped_id" not in frame:
        print(
            f"skcross {command}: warning: {source} has no pedestrian column 'ped_id'; folds "
            "are stratified by class only, so one pedestrian's poses may sit on both sides "
            "(set --group-column).",
            file=sys.stderr,
        )
    elif group_column is None:
        group_column = "ped_id"
    X, y, groups = datasets.load_pose_table(
        frame,
        label_column=label_column,
        group_column=group_column,
        layout=layout,
        where=parse_where(where),
        source=source,
    )
    report = X.attrs["filter_report"]
    if any(count for _, count in report.steps):
        report.what = "rows"
        print(f"skcross {command}: {source}:\n{report}", file=sys.stderr)
    return X, y, groups
