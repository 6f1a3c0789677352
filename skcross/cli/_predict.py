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

import contextlib
import dataclasses
import itertools
import re
import sys
import time
import warnings
from pathlib import Path

from .._io import (
    CommandError,
    atomic_output,
    check_not_an_input,
    check_output_file,
    check_output_folder,
    output_folder,
)
from ..deploy._predict_report import (
    RunSummary,
    add_options,
    check_options,
    declare_coordinates,
    in_pixels,
    output_name,
    write_plots,
)
from ._common import capped_n_jobs, n_jobs, positive_int

__all__ = ["register", "run_predict"]

_FILE_SUFFIXES = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
# output columns of identifiers: integers or text, as the input has them
_ID_OUTPUT_COLUMNS = ("track", "ped_id")
_PROGRESS_SECONDS = 0.5
# videos looked at ahead to tell how many workers they need (a cluster's --n-jobs)
_MOST_AHEAD = 4096


def register(subparsers):
    """Add the ``predict`` subcommand."""
    from ..datasets._formats import POSE_FORMATS
    from ..pose._layouts import available_layouts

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
        action=argparse_boolean(),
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
        default="hmm",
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


def argparse_boolean():
    import argparse

    return argparse.BooleanOptionalAction


def run_predict(args):
    """Run ``skcross predict``; returns the exit code."""
    plan = _check(args)
    from ..datasets._formats import iter_pose_videos

    def videos(first_loaded=False):
        units = iter_pose_videos(
            args.input,
            format=plan["format"],
            layout=args.layout,
            image_size=plan["image_size"],
            save_conf=args.save_conf,
            chunk_rows=args.chunk_rows,
            id_columns=plan["id_columns"],
            track_column=plan["track_column"],
        )
        if first_loaded:
            # the first video is read before the model loads: a wrong --layout or a
            # file of another format is said at once, not after the model's seconds
            first = next(units, None)
            if first is not None:
                units = itertools.chain([dataclasses.replace(first, table=first.load())], units)
        return in_pixels(units, plan["options"].coordinates, plan["image_size"])

    stream = videos(first_loaded=True)
    predictor = _predictor(args, plan["track_column"], plan["options"])
    progress = _Progress(enabled=not args.quiet and sys.stderr.isatty())
    summary = RunSummary(keep=args.plot is not None)
    with _sink(args.out, plan["out_kind"], args.out_format or "parquet") as sink:
        shown = set()
        for video, result, messages in _results(stream, predictor, args.n_jobs, args.scheduler):
            sink.write(video, result)
            summary.add(video, result)
            progress.update(len(result))
            for kind, message in dict.fromkeys(messages):
                if message not in shown and not (kind == "note" and args.quiet):
                    shown.add(message)
                    progress.note(f"skcross predict: {kind}: {message}")
    progress.close()
    if args.plot is not None:
        write_plots(summary, videos(), predictor.layout, args.plot, args.frames)
    if not args.quiet:
        print(summary.line())
        how = "compiled predictor" if predictor.compiled else "pipeline"
        print(
            f"skcross predict: {sink.videos} video(s), {sink.rows:,} detections "
            f"({sink.usable:,} usable) -> {args.out} ({plan['format']} input, {how})"
        )
    return 0


def _check(args):
    """Every argument and path, checked before any work (the model is loaded after
    the first video is read, :func:`_predictor`)."""
    from ..datasets._formats import detect_pose_format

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
    out_kind = _FILE_SUFFIXES.get(args.out.suffix.lower())
    if out_kind is None and args.out.suffix and not args.out.is_dir():
        raise CommandError(
            f"{args.out}: unknown output suffix {args.out.suffix!r}; use .csv or .parquet, "
            "or a folder name (no suffix) for one file per video."
        )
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
        try:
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
    from ..datasets._formats import ID_COLUMNS
    from ._model_files import check_model_path

    check_model_path(args.model)
    track_column = _track_column(args, fmt, source)
    id_columns = tuple(dict.fromkeys([*ID_COLUMNS, *([track_column] if track_column else [])]))
    return {"format": fmt, "image_size": image_size, "out_kind": out_kind,
            "track_column": track_column, "id_columns": id_columns,
            "options": options}  # fmt: skip


def _predictor(args, track_column, options):
    """The model of ``--model`` (the built-in one by default) ready to label videos:
    its compiled predictor when the file has one (numpy alone: no skops, torch or
    scikit-learn to import), else its pipeline."""
    from ..deploy._predict import VideoPredictor
    from ._model_files import load_model_file

    # 0..1 coordinates read as they are are declared on the pipeline's selector
    # (select__coordinates), so they take the full pipeline rather than its compiled form
    model, name = load_model_file(
        args.model,
        command="predict",
        any_version=args.any_version,
        predictor=options.coordinates != "normalized",
    )
    model = declare_coordinates(model, options.coordinates)
    return VideoPredictor(
        model,
        smooth=args.smooth,
        smoother=args.smoother,
        name=name,
        track_column=track_column,
        filter_params=options.filter_params,
        link_params=options.link_params,
    )


def _track_column(args, fmt, source):
    """The input's column of track ids (None: link the detections), from
    ``--track-column`` or, by default, ``track``, else ``ped_id`` (said in a line)."""
    from ..datasets._formats import table_columns

    if args.track_column is not None and args.track_column.lower() == "none":
        return None
    if fmt != "table":
        if args.track_column is not None:
            raise CommandError(
                f"--track-column {args.track_column} names a column of a tidy table; {fmt} "
                "input has none (its tracks are the estimator's tracker ids, or linked): "
                "drop it, or give --track-column none to link the detections."
            )
        return "track"
    columns = table_columns(source)
    if args.track_column is not None:
        if args.track_column not in columns:
            shown = ", ".join(columns[:12]) + (" ..." if len(columns) > 12 else "")
            raise CommandError(
                f"{source}: no column {args.track_column!r} for --track-column; its columns "
                f"are {shown}."
            )
        return args.track_column
    if "track" not in columns and "ped_id" in columns:
        if not args.quiet:
            print(
                f"skcross predict: {source} has no 'track' column; the pedestrian ids of its "
                "'ped_id' column are the tracks (--track-column none links the detections "
                "instead).",
                file=sys.stderr,
            )
        return "ped_id"
    return "track"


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


def _predict_video(unit, predictor):
    """One video's result and the ``(kind, message)`` of each warning it raised, kind
    ``"note"`` or ``"warning"`` (printed once by the caller)."""
    from ..deploy._predict import InputNote

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = predictor.predict(unit.load(), unit.source)
    kinds = ["note" if issubclass(w.category, InputNote) else "warning" for w in caught]
    return unit.video, result, list(zip(kinds, (str(w.message) for w in caught), strict=True))


def _results(videos, predictor, n_jobs, scheduler):
    """``(video, result table)`` per video, in input order; in parallel when asked,
    with no more workers than videos and (locally) cores."""
    if n_jobs not in (None, 1):
        # the videos to come, up to one more than the workers that could take them
        from joblib import cpu_count

        videos = iter(videos)
        most = cpu_count() if scheduler is None or n_jobs == -1 else n_jobs
        ahead = list(itertools.islice(videos, min(most, _MOST_AHEAD) + 1))
        n_jobs = capped_n_jobs(n_jobs, len(ahead), command="predict", tasks="videos",
                               local=scheduler is None, more=len(ahead) > most)  # fmt: skip
        videos = itertools.chain(ahead, videos)
    if scheduler is None and n_jobs in (None, 1):
        for unit in videos:
            yield _predict_video(unit, predictor)
        return
    from joblib import Parallel, delayed, parallel_config

    with contextlib.ExitStack() as stack:
        if scheduler:
            from distributed import Client

            stack.enter_context(Client(scheduler))
            stack.enter_context(parallel_config(backend="dask"))
            n_jobs = -1 if n_jobs is None else n_jobs
        # a generator: results are written as they come, not held all at once
        parallel = Parallel(n_jobs=n_jobs, return_as="generator", pre_dispatch="2*n_jobs")
        yield from parallel(delayed(_predict_video)(unit, predictor) for unit in videos)


class _Progress:
    """A one-line progress report on stderr, updated at most twice a second."""

    def __init__(self, enabled):
        self.enabled = enabled
        self.videos = self.rows = 0
        self.started = self.shown = time.perf_counter()

    def update(self, rows):
        self.videos += 1
        self.rows += rows
        now = time.perf_counter()
        if self.enabled and now - self.shown >= _PROGRESS_SECONDS:
            self.shown = now
            rate = self.rows / max(now - self.started, 1e-9)
            print(
                f"\rskcross predict: {self.videos:,} video(s), {self.rows:,} poses, "
                f"{rate:,.0f} poses/s",
                end="",
                file=sys.stderr,
                flush=True,
            )

    def note(self, message):
        """A line of its own on stderr, not overwritten by the progress line."""
        if self.enabled and self.shown > self.started:
            print(file=sys.stderr)
            self.shown = self.started  # the progress line starts anew
        print(message, file=sys.stderr)

    def close(self):
        if self.enabled and self.shown > self.started:
            print(file=sys.stderr)


@contextlib.contextmanager
def _sink(out, kind, dir_format):
    """An output taking one video's result at a time; renamed into place at the end."""
    if kind == "dir":
        with output_folder(out, command="predict") as folder:
            sink = _FolderSink(folder, dir_format)
            yield sink
    else:
        with atomic_output(out) as tmp:
            sink = _ParquetSink(tmp) if kind == "parquet" else _CsvSink(tmp)
            try:
                yield sink
            finally:
                sink.close()


def _arrow_schema(table):
    import pyarrow as pa
    from pandas.api.types import is_float_dtype, is_integer_dtype

    from ..datasets._mmpose import BOX_COLUMNS

    types = {"video": pa.string(), "state": pa.string(), "state_smoothed": pa.string(),
             "frame": pa.int64(), "person": pa.int64(), "usable": pa.bool_(),
             "score": pa.float64(), **dict.fromkeys(BOX_COLUMNS, pa.float64())}  # fmt: skip
    # ids are identifiers: integers, or text (PIE's '5_1_1731')
    for column in _ID_OUTPUT_COLUMNS:
        if column in table.columns:
            if is_integer_dtype(table[column]):
                types[column] = pa.int64()
            elif not is_float_dtype(table[column]):  # a carried ped_id with gaps: floats
                types[column] = pa.string()
    # the probabilities are numbers; a column carried from the input keeps its type
    carried = pa.Schema.from_pandas(table, preserve_index=False)
    return pa.schema(
        [(c, types.get(c, _carried_type(carried.field(c).type))) for c in table.columns]
    )


def _carried_type(arrow_type):
    import pyarrow as pa

    return pa.string() if pa.types.is_null(arrow_type) else arrow_type  # all missing


def _to_arrow(table, schema=None):
    """``table`` as an arrow table of ``schema`` (default its own): a video whose
    ids are integers goes into a file whose ids are text as their digits."""
    import pyarrow as pa
    from pandas.api.types import is_integer_dtype

    schema = _arrow_schema(table) if schema is None else schema
    for column in _ID_OUTPUT_COLUMNS:
        if column in table.columns and schema.field(column).type == pa.string():
            if is_integer_dtype(table[column]):
                table = table.assign(**{column: table[column].astype(str)})
    return pa.Table.from_pandas(table, schema=schema, preserve_index=False)


def _text_ids_after_integers(schema, table):
    """The id column of ``table`` that is text where ``schema`` holds integers, if any."""
    import pyarrow as pa
    from pandas.api.types import is_integer_dtype

    for column in _ID_OUTPUT_COLUMNS:
        if column in table.columns and schema.field(column).type == pa.int64():
            if not is_integer_dtype(table[column]):
                return column
    return None


class _Counts:
    videos = rows = usable = 0

    def count(self, table):
        self.videos += 1
        self.rows += len(table)
        self.usable += int(table["usable"].sum())


class _ParquetSink(_Counts):
    def __init__(self, path):
        self.path, self.writer, self.columns, self.schema = path, None, None, None
        self.empty = None  # the first video, while every video so far was empty

    def write(self, video, table):
        self.count(table)
        if self.columns is None:
            self.columns = list(table.columns)
        elif list(table.columns) != self.columns:
            raise CommandError(
                f"video {video!r} gives the columns {list(table.columns)}, the videos "
                f"before it {self.columns}: write one file per video (--out DIR)."
            )
        if self.writer is None:
            if not len(table):  # no rows, so no types yet: the first rows give them
                self.empty = self.empty or table
                return
            self._open(table)
        elif column := _text_ids_after_integers(self.schema, table):
            raise CommandError(
                f"video {video!r} has text {column} ids, the videos before it integers: "
                "one Parquet file holds one kind; write one file per video (--out DIR) "
                "or a CSV file."
            )
        try:
            self.writer.write_table(_to_arrow(table, self.schema))
        except (ValueError, TypeError) as error:  # pyarrow's ArrowInvalid is a ValueError
            raise CommandError(
                f"video {video!r}: its columns do not have the types of the videos before "
                f"it ({error}); write one file per video (--out DIR) or a CSV file."
            ) from None

    def _open(self, table):
        import pyarrow.parquet as pq

        self.schema = _arrow_schema(table)
        self.writer = pq.ParquetWriter(self.path, self.schema)

    def close(self):
        if self.writer is None and self.empty is not None:  # every video was empty
            self._open(self.empty)
            self.writer.write_table(_to_arrow(self.empty, self.schema))
        if self.writer is not None:
            self.writer.close()


class _CsvSink(_Counts):
    def __init__(self, path):
        self.path, self.columns = path, None

    def write(self, video, table):
        self.count(table)
        first = self.columns is None
        if first:
            self.columns = list(table.columns)
        elif list(table.columns) != self.columns:
            raise CommandError(
                f"video {video!r} gives the columns {list(table.columns)}, the videos "
                f"before it {self.columns}: write one file per video (--out DIR)."
            )
        table.to_csv(self.path, mode="w" if first else "a", header=first, index=False)

    def close(self):
        if self.columns is None:  # no video at all: an empty file, not a missing one
            Path(self.path).write_text("")


class _FolderSink(_Counts):
    def __init__(self, folder, file_format):
        self.folder, self.format, self.names = Path(folder), file_format, {}

    def write(self, video, table):
        import pyarrow.parquet as pq

        self.count(table)
        name = output_name(video)
        key = name.casefold()  # one file on a case-insensitive file system
        if key in self.names:
            raise CommandError(
                f"videos {self.names[key]!r} and {str(video)!r} both give the output file "
                f"name {name!r}.{self.format}; rename one, or write one file (--out FILE)."
            )
        self.names[key] = str(video)
        path = self.folder / f"{name}.{self.format}"
        if self.format == "parquet":
            pq.write_table(_to_arrow(table), path)
        else:
            table.to_csv(path, index=False)
