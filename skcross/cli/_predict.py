"""``skcross predict``: per-detection crossing states from pose-estimator output.

::

    skcross predict openpose_json/ --out states.parquet [--model model.skops] [--smooth]
    skcross predict alphapose-results.json --out states.csv
    skcross predict yolo/labels --image-size 1920x1080 --out states.parquet
    skcross predict many_videos/ --out states/ --n-jobs 4      # one Parquet file per video
    skcross predict many_videos/ --out states/ --scheduler tcp://host:8786

Every argument and path is checked before any pose is read; the output is
written video by video to a temporary name and renamed at the end, so an
error or Ctrl-C leaves nothing behind.
"""

import argparse
import re
from dataclasses import dataclass
from pathlib import Path

from .._io import check_not_an_input, check_output_file, check_output_folder
from ..datasets._formats import POSE_FORMATS, detect_pose_format, table_columns
from ..deploy._predict_to_file import output_kind, predict_to_file
from ..pose._coordinates import BOX, INPUT_COORDINATES
from ..pose._layouts import available_layouts
from ._common import (
    CommandError,
    check_model_path,
    load_model_file,
    n_jobs,
    number_type,
    positive_float,
    positive_int,
)

__all__ = ["register", "run_predict"]


def register(subparsers):
    """Add the ``predict`` subcommand."""
    parser = subparsers.add_parser(
        "predict",
        description=(
            "Label every detected pose of pose-estimator output C / NC / LONG: one row "
            "per detection with its video, frame, track, box (when known), state, class "
            "probabilities and whether the pose was usable. The input format is detected "
            "(OpenPose JSON folder, AlphaPose JSON, MMPose JSON, ultralytics YOLO-pose "
            ".txt folder or CSV, tidy CSV/Parquet of keypoints) unless --format is given."
        ),
    )
    parser.add_argument("input", metavar="INPUT", type=Path, help="pose file or folder")
    parser.add_argument(
        "--out",
        metavar="PATH",
        type=Path,
        required=True,
        help="output .csv or .parquet file; a folder (no such suffix) gets one file per "
        "video (together one Parquet dataset)",
    )
    parser.add_argument(
        "--model",
        metavar="FILE",
        type=Path,
        help="model file from skcross train / save_model (default: the built-in model)",
    )
    parser.add_argument("--format", choices=POSE_FORMATS, help="input format (default: detect)")
    parser.add_argument(
        "--layout",
        choices=available_layouts(),
        help="keypoint layout of OpenPose or tidy-table input (default: detect)",
    )
    parser.add_argument(
        "--image-size",
        metavar="WxH",
        help="frame size in pixels, for ultralytics .txt results (normalized coordinates) "
        "and --coordinates image-normalized",
    )
    parser.add_argument(
        "--save-conf",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="whether ultralytics .txt lines end with the box confidence (default: detect)",
    )
    parser.add_argument(
        "--smooth",
        action="store_true",
        help="add state_smoothed and p_*_smoothed: a causal per-track model over the "
        "per-frame probabilities (see --smoother)",
    )
    parser.add_argument(
        "--smoother",
        choices=("hmm", "track"),
        default=None,
        help="with --smooth: 'hmm', CrossingStateFilter (default), or 'track', the built-in "
        "track model (TrackStateClassifier: probabilities and box kinematics, learned from "
        "real JAAD tracks: steadier states, slower to answer a change)",
    )
    parser.add_argument(
        "--track-column",
        metavar="NAME",
        help="tidy-table column of track ids (integers or text, written back as they are); "
        "default 'track', else 'ped_id' (the pedestrian ids of skcross data jaad / data "
        "synth --sequences), else the estimator's tracker ids, else the detections are "
        "linked (link_tracks). 'none': always link them",
    )
    parser.add_argument(
        "--out-format",
        choices=("parquet", "csv"),
        help="file format of the per-video files when --out is a folder (default parquet); "
        "a file --out takes its format from its suffix, and a different --out-format is refused",
    )
    parser.add_argument(
        "--n-jobs", type=n_jobs, default=None, help="videos in parallel (default 1; -1: all cores)"
    )
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786)"
    )
    parser.add_argument(
        "--chunk-rows",
        type=positive_int,
        default=50_000,
        help="rows read at a time from a tidy table (default 50,000)",
    )
    parser.add_argument(
        "--any-version",
        action="store_true",
        help="use a model file written by another skcross version (default: refuse it)",
    )
    add_options(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress or summary")
    parser.set_defaults(func=run_predict)
    return parser


def run_predict(args):
    """Run ``skcross predict``; returns the exit code."""
    plan = _check(args)
    options = plan["options"]

    def model():  # loaded once the first video is read
        # 0..1 coordinates read as they are are declared on the pipeline's selector
        # (select__coordinates), so they take the full pipeline rather than its compiled form
        return load_model_file(args.model, command="predict", any_version=args.any_version,
                               predictor=options.coordinates != "normalized")[0]  # fmt: skip

    summary = predict_to_file(
        args.input, args.out, model, format=plan["format"], layout=args.layout,
        image_size=plan["image_size"], save_conf=args.save_conf,
        coordinates=options.coordinates, track_column=plan["track_column"],
        chunk_rows=args.chunk_rows, out_format=args.out_format, smooth=args.smooth,
        smoother=args.smoother or "hmm", filter_params=options.filter_params,
        link_params=options.link_params,
        name="the built-in model" if args.model is None else str(args.model),
        plot=args.plot, frames=args.frames, n_jobs=args.n_jobs, scheduler=args.scheduler,
        verbose=0 if args.quiet else 1,
    )  # fmt: skip
    if not args.quiet:
        print(summary.line())
        how = "compiled predictor" if summary.compiled else "pipeline"
        print(
            f"skcross predict: {summary.videos} video(s), {summary.rows:,} detections "
            f"({summary.usable:,} usable) -> {args.out} ({plan['format']} input, {how})"
        )
    return 0


def _check(args):
    """Every argument and path, checked before any work (the model is loaded after
    the first video is read, by :func:`skcross.deploy.predict_to_file`)."""
    source = args.input
    if not source.exists():
        raise FileNotFoundError(f"{source}: no such file or folder.")
    fmt = args.format or detect_pose_format(source)
    image_size = _image_size(args.image_size) if args.image_size else None
    options = check_options(args, fmt)
    # options of one format are refused for another, not silently ignored
    if args.save_conf is not None and fmt != "ultralytics":
        raise CommandError(
            f"--save-conf is for ultralytics .txt results; {source} is {fmt} input, which "
            "--save-conf does not change: drop it."
        )
    if fmt == "ultralytics" and image_size is None and _has_txt(source):
        raise CommandError(
            f"{source}: ultralytics .txt results are normalized to the image size; "
            "pass --image-size WxH (e.g. 1920x1080)."
        )
    out_kind = output_kind(args.out)
    # the one rule of every command: no output is, holds or lies in an input
    check_not_an_input(
        args.out, [("input", source), ("--model", args.model)], folder=out_kind is None
    )
    if out_kind is not None and args.out_format not in (None, out_kind):
        raise CommandError(
            f"--out-format {args.out_format} contradicts --out {args.out} (a {out_kind} file); "
            "--out-format is for a folder --out: drop it or change the suffix."
        )
    if out_kind is None:
        out_kind = "dir"
        # empty, missing, or an earlier skcross run (its manifest), which is replaced whole
        check_output_folder(args.out)
    else:
        check_output_file(args.out, "--out")
    needs_parquet = out_kind == "parquet" or (out_kind == "dir" and args.out_format != "csv")
    if needs_parquet or (fmt == "table" and source.suffix.lower() != ".csv"):
        try:  # optional dependencies are asked for here, to refuse before any work
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise CommandError(
                "Parquet needs pyarrow (pip install pyarrow); or write --out FILE.csv."
            ) from None
    if args.scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise CommandError(
                "--scheduler needs dask.distributed (pip install 'skcross[dask]')."
            ) from None
    check_model_path(args.model)
    track_column = _track_column(args)
    return {"format": fmt, "image_size": image_size, "track_column": track_column,
            "options": options}  # fmt: skip


def _track_column(args):
    """``--track-column``: a column name, None (``none``: link the detections) or
    predict_to_file's ``"auto"`` (``track``, else ``ped_id``), which checks it."""
    if args.track_column is not None and args.track_column.lower() == "none":
        return None
    return args.track_column or "auto"


def _image_size(text):
    match = re.fullmatch(r"\s*(\d+)\s*[xX,]\s*(\d+)\s*", text)
    if match is None or min(int(match[1]), int(match[2])) == 0:
        raise CommandError(
            f"--image-size must be WIDTHxHEIGHT in pixels, e.g. 1920x1080; got {text!r}."
        )
    return int(match[1]), int(match[2])


def _has_txt(path):
    if path.is_file():
        return path.suffix.lower() == ".txt"
    return any(p.suffix.lower() == ".txt" for p in path.rglob("*.txt"))


_probability = number_type(lambda v: 0 < v < 1, "between 0 and 1 (exclusive)")


def add_options(parser):
    """Add ``--coordinates``, the filter's and linker's settings and ``--plot``."""
    parser.add_argument(
        "--coordinates",
        choices=INPUT_COORDINATES,
        default="pixels",
        help="unit of the input's keypoint coordinates (default pixels: input whose "
        "coordinates all lie in [0, 1] is refused). image-normalized: x / width, y / "
        "height of the frame (give --image-size); crop-normalized: relative to each "
        "detection box (the table's xtl, ytl, xbr, ybr columns); normalized: 0..1 in one "
        "unit for x and y (square crops), read as they are",
    )
    parser.add_argument(
        "--switch-probability",
        type=_probability,
        metavar="P",
        help="--smooth: the filter's chance that a pedestrian changes state from one frame "
        "to the next (default: CrossingStateFilter's); higher follows changes sooner",
    )
    parser.add_argument(
        "--max-distance",
        type=positive_float,
        metavar="D",
        help="linking detections without track ids into tracks: the farthest a pedestrian "
        "moves between frames, in body heights (default: link_tracks')",
    )
    parser.add_argument(
        "--max-gap",
        type=positive_int,
        metavar="FRAMES",
        help="linking detections without track ids into tracks: frames a track may go "
        "unseen and still be continued (default: link_tracks')",
    )
    parser.add_argument(
        "--plot",
        metavar="DIR",
        type=Path,
        help="also write figures to this folder: one per track (its states over the frames, "
        "its skeletons coloured by state) and summary.png (needs matplotlib)",
    )
    parser.add_argument(
        "--frames",
        metavar="DIR",
        type=Path,
        help="--plot: folder of the frame images (DIR/<video>/<frame>.png or .jpg, any zero "
        "padding); the skeletons are drawn over them (default: a blank canvas)",
    )


@dataclass
class Options:
    """What :func:`check_options` found: the coordinates to undo, the settings."""

    coordinates: str = "pixels"
    filter_params: dict = None
    link_params: dict = None
    plot: Path = None
    frames: Path = None


def check_options(args, fmt):
    """Check this module's options against each other and the input format, before
    any work; the :class:`Options` of the run."""
    coordinates = getattr(args, "coordinates", "pixels")
    if coordinates == "image-normalized" and not args.image_size:
        raise CommandError(
            "--coordinates image-normalized needs the frame size: pass --image-size WxH "
            "(e.g. 1920x1080)."
        )
    if fmt == "ultralytics" and coordinates != "pixels":
        raise CommandError(
            f"--coordinates {coordinates}: ultralytics results are read in pixels already "
            "(the .txt files' normalized xyn are multiplied by --image-size); drop it."
        )
    if args.image_size and fmt != "ultralytics" and coordinates != "image-normalized":
        raise CommandError(
            f"--image-size is for ultralytics .txt results and --coordinates image-normalized; "
            f"{args.input} is {fmt} input in {coordinates}, which --image-size does not change: "
            "drop it."
        )
    if coordinates == "crop-normalized":
        _check_boxes(args.input, fmt)
    filter_params = {}
    if args.smoother is not None and not args.smooth:
        raise CommandError(f"--smoother {args.smoother} chooses the --smooth model: add --smooth.")
    if args.switch_probability is not None:
        if not args.smooth:
            raise CommandError("--switch-probability sets the --smooth filter: add --smooth.")
        filter_params["switch_probability"] = args.switch_probability
    link = {"max_distance": args.max_distance, "max_gap": args.max_gap}
    link_params = {key: value for key, value in link.items() if value is not None}
    if args.frames is not None:
        if args.plot is None:
            raise CommandError("--frames is the background of --plot's figures: add --plot DIR.")
        if not args.frames.is_dir():
            raise CommandError(f"--frames {args.frames}: no such folder.")
    if args.plot is not None:
        check_output_folder(args.plot)
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise CommandError("--plot needs matplotlib (pip install matplotlib).") from None
    return Options(coordinates, filter_params, link_params, args.plot, args.frames)


def _check_boxes(source, fmt):
    """``--coordinates crop-normalized`` needs each detection's box: a tidy table must
    have the box columns; OpenPose output has no boxes."""
    if fmt == "openpose":
        raise CommandError(
            f"--coordinates crop-normalized: {source} is OpenPose output, which has no "
            "detection boxes to undo the crop with; give a table with xtl, ytl, xbr, ybr "
            "columns, or --coordinates normalized if the crops are square."
        )
    if fmt == "table":
        absent = [c for c in BOX if c not in table_columns(source)]
        if absent:
            raise CommandError(
                f"--coordinates crop-normalized: {source} lacks the box columns {absent} "
                "that its coordinates are relative to; add them (in pixels), or give "
                "--coordinates normalized if the crops are square."
            )
