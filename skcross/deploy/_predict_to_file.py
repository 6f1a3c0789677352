"""Predict every detection of pose-estimator output into one table file or a folder
(:func:`predict_to_file`, what ``skcross predict`` runs), written to a temporary name
and renamed into place at the end, so an error or Ctrl-C leaves nothing behind."""

import contextlib
import dataclasses
import itertools
import sys
import time
import warnings
from pathlib import Path

from pandas.api.types import is_float_dtype, is_integer_dtype

from .._io import atomic_output, output_folder
from .._parallel import capped_n_jobs
from ..datasets._formats import ID_COLUMNS, detect_pose_format, iter_pose_videos, table_columns
from ..datasets._mmpose import BOX_COLUMNS
from ._predict import InputNote, VideoPredictor
from ._predict_report import RunSummary, declare_coordinates, in_pixels, output_name, write_plots

__all__ = ["output_kind", "predict_to_file"]

_SUFFIXES = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
# output columns of identifiers: integers or text, as the input has them
_ID_OUTPUT_COLUMNS = ("track", "ped_id")
_PROGRESS_SECONDS = 0.5
# videos looked at ahead to tell how many workers they need (a cluster's n_jobs)
_MOST_AHEAD = 4096


def predict_to_file(
    source,
    out,
    model,
    *,
    format=None,
    layout=None,
    image_size=None,
    save_conf=None,
    coordinates="pixels",
    track_column="auto",
    chunk_rows=50_000,
    out_format=None,
    smooth=False,
    smoother="hmm",
    filter_params=None,
    link_params=None,
    name="the model",
    plot=None,
    frames=None,
    n_jobs=None,
    scheduler=None,
    verbose=1,
):
    """Label every detected pose of pose-estimator output and write the rows to ``out``.

    The Python form of ``skcross predict``: one row per detection with its
    video, frame, track, box (when known), ``state``, the class probabilities
    and ``usable`` (and, with ``smooth``, ``state_smoothed`` and
    ``p_*_smoothed``). The input is read one video at a time and the rows are
    written as they come, so memory stays bounded by the largest video.

    Parameters
    ----------
    source : str or path-like
        A pose file or folder: OpenPose JSON, AlphaPose or MMPose JSON,
        ultralytics YOLO-pose ``.txt`` files, or a tidy CSV/Parquet table.
    out : str or path-like
        A ``.csv`` or ``.parquet`` file, or a folder (no suffix): one file per video.
    model : Pipeline, CompiledPipeline or callable
        A fitted skcross pipeline or its :class:`~skcross.CompiledPipeline`
        (``skcross.load_model(kind="predictor")``: the built-in model, with
        numpy alone), or a function of no arguments returning one, called once
        the first video is read (so a wrong ``layout`` is said before a slow load).
    format : str, optional
        The input format (default: detected).
    layout : str, optional
        Keypoint layout of OpenPose or tidy-table input (default: detected).
    image_size : (int, int), optional
        Frame width and height, for ultralytics ``.txt`` and image-normalized input.
    save_conf : bool, optional
        Whether ultralytics lines end with the box confidence (default: detected).
    coordinates : str, default="pixels"
        Unit of the input's keypoints (:func:`skcross.to_pixels`).
    track_column : str or None, default="auto"
        A tidy table's column of track ids (one that is not there is an error);
        None: :func:`~skcross.tracking.link_tracks`. ``"auto"``: the table's
        ``track`` column, else its ``ped_id`` (said in a note), else linked; the
        estimator's tracker ids for other formats, else linked.
    chunk_rows : int, default=50_000
        Rows read at a time from a tidy table.
    out_format : {"parquet", "csv"}, optional
        File format of the per-video files of a folder ``out`` (default parquet).
    smooth : bool, default=False
        Add the per-track smoothed states and probabilities.
    smoother : {"hmm", "track"}, default="hmm"
        :class:`~skcross.tracking.CrossingStateFilter` or the built-in track model.
    filter_params, link_params : dict, optional
        Parameters of the smoother and of :func:`~skcross.tracking.link_tracks`.
    name : str, default="the model"
        How errors name the model (its file, say).
    plot : path-like, optional
        Also write a figure per track and ``summary.png`` to this folder.
    frames : path-like, optional
        With ``plot``: folder of frame images drawn under the skeletons.
    n_jobs : int, optional
        Videos in parallel (-1: every core); no more workers than videos and cores.
    scheduler : str, optional
        Run on this Dask scheduler (``tcp://host:8786``).
    verbose : int, default=1
        0: each distinct warning once, as a line on stderr; 1: also the notes
        on how the input was read, and a progress line when stderr is a terminal.

    Returns
    -------
    summary : RunSummary
        What the run gave: ``videos``, ``rows``, ``usable``, ``states``,
        ``compiled`` (whether the compiled predictor ran), ``layout``,
        ``format``; ``summary.line()`` is the line ``skcross predict`` prints.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.datasets import make_crossing_sequences
    >>> from skcross import load_model, predict_to_file
    >>> poses = make_crossing_sequences(2, random_state=0)
    >>> poses.to_csv(getfixture("tmp_path") / "poses.csv", index=False)
    >>> summary = predict_to_file(getfixture("tmp_path") / "poses.csv",
    ...                           getfixture("tmp_path") / "states.csv",
    ...                           load_model(kind="predictor"), verbose=0)
    >>> summary.rows == len(poses), summary.videos
    (True, 1)
    >>> list(pd.read_csv(getfixture("tmp_path") / "states.csv").columns[-5:])
    ['state', 'p_C', 'p_NC', 'p_LONG', 'usable']
    """
    source, out = Path(source), Path(out)
    format = format or detect_pose_format(source)
    kind = output_kind(out)
    track_column, note = resolve_track_column(track_column, source, format)
    if note and verbose >= 1:
        print(f"skcross predict: {note}", file=sys.stderr)
    id_columns = tuple(dict.fromkeys([*ID_COLUMNS, *([track_column] if track_column else [])]))

    def videos(first_loaded=False):
        units = iter_pose_videos(source, format=format, layout=layout, image_size=image_size,
                                 save_conf=save_conf, chunk_rows=chunk_rows,
                                 id_columns=id_columns, track_column=track_column)  # fmt: skip
        if first_loaded:
            # the first video is read before the model loads: a wrong layout or a
            # file of another format is said at once, not after the model's seconds
            first = next(units, None)
            if first is not None:
                units = itertools.chain([dataclasses.replace(first, table=first.load())], units)
        return in_pixels(units, coordinates, image_size)

    stream = videos(first_loaded=True)
    if callable(model) and not hasattr(model, "predict_proba"):
        model = model()
    predictor = VideoPredictor(declare_coordinates(model, coordinates), smooth=smooth,
                               smoother=smoother, name=name, track_column=track_column,
                               filter_params=filter_params, link_params=link_params)  # fmt: skip
    progress = _Progress(enabled=verbose >= 1 and sys.stderr.isatty())
    summary = RunSummary(keep=plot is not None)
    with _sink(out, kind or "dir", out_format or "parquet") as sink:
        shown = set()
        for video, result, messages in _results(stream, predictor, n_jobs, scheduler):
            sink.write(video, result)
            summary.add(video, result)
            progress.update(len(result))
            for level, message in dict.fromkeys(messages):
                if message not in shown and not (level == "note" and verbose < 1):
                    shown.add(message)
                    progress.note(f"skcross predict: {level}: {message}")
        progress.close()
        if plot is not None:  # before the output is renamed: an interrupt keeps the old one
            write_plots(summary, videos(), predictor.layout, plot, frames)
    summary.format = format
    summary.compiled, summary.layout = predictor.compiled, predictor.layout
    return summary


def resolve_track_column(track_column, source, format):
    """``(column, note)``: the input's column of track ids (None: link the
    detections) for :func:`predict_to_file`'s ``track_column``, and a note to print
    when ``"auto"`` takes a table's ``ped_id``."""
    if track_column is None:
        return None, None
    if format != "table":
        if track_column not in ("auto", "track"):
            raise ValueError(
                f"the track column {track_column!r} (--track-column) names a column of a "
                f"tidy table; {format} input has none (its tracks are the estimator's "
                "tracker ids, or linked): drop it, or link the detections (track_column=None, "
                "--track-column none)."
            )
        return "track", None
    columns = table_columns(source)
    if track_column != "auto":
        if track_column not in columns:
            shown = ", ".join(columns[:12]) + (" ..." if len(columns) > 12 else "")
            raise ValueError(
                f"{source}: no column {track_column!r} for the track ids (--track-column); "
                f"its columns are {shown}."
            )
        return track_column, None
    # a folder's files may differ (a single file's columns are all read already)
    if "track" not in columns and source.is_dir() and "track" in table_columns(source, every=False):
        raise ValueError(
            f"{source}: some of its files have a 'track' column and some not: name the "
            "column of track ids (track_column, --track-column), or None (none) to link "
            "the detections."
        )
    if "track" not in columns and "ped_id" in columns:
        return "ped_id", (
            f"{source} has no 'track' column; the pedestrian ids of its 'ped_id' column are "
            "the tracks (track_column=None, --track-column none, links the detections instead)."
        )
    return "track", None


def output_kind(out):
    """What ``out`` is written as, by its suffix: ``"csv"``, ``"parquet"``, or None
    for a folder (no suffix); any other suffix is refused."""
    kind = _SUFFIXES.get(out.suffix.lower())
    if kind is None and out.suffix and not out.is_dir():
        raise ValueError(f"{out}: unknown output suffix {out.suffix!r}; use .csv or .parquet, "
                         "or a folder name (no suffix) for one file per video.")  # fmt: skip
    return kind


def _predict_video(unit, predictor):
    """One video's result and the ``(kind, message)`` of each warning it raised, kind
    ``"note"`` or ``"warning"`` (printed once by the caller)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = predictor.predict(unit.load(), unit.source)
    kinds = ["note" if issubclass(w.category, InputNote) else "warning" for w in caught]
    return unit.video, result, list(zip(kinds, (str(w.message) for w in caught), strict=True))


def _results(videos, predictor, n_jobs, scheduler):
    """``(video, result table, messages)`` per video, in input order; in parallel
    when asked, with no more workers than videos and (locally) cores."""
    if n_jobs not in (None, 1):
        # the videos to come, up to one more than the workers that could take them
        from joblib import cpu_count  # lazy, as below: joblib only for a parallel run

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
    # lazy: joblib's Parallel, and Dask's client, only for a parallel run
    from joblib import Parallel, delayed, parallel_config

    with contextlib.ExitStack() as stack:
        if scheduler:
            from distributed import Client  # lazy: an optional dependency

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
    import pyarrow as pa  # lazy, here and below: pyarrow only for a Parquet output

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
    for column in table.columns:  # a carried column with every value missing: text
        types.setdefault(column, carried.field(column).type)
        if pa.types.is_null(types[column]):
            types[column] = pa.string()
    return pa.schema([(column, types[column]) for column in table.columns])


def _to_arrow(table, schema=None):
    """``table`` as an arrow table of ``schema`` (default its own): a video whose
    ids are integers goes into a file whose ids are text as their digits."""
    import pyarrow as pa

    schema = _arrow_schema(table) if schema is None else schema
    for column in _ID_OUTPUT_COLUMNS:
        if column in table.columns and schema.field(column).type == pa.string():
            if is_integer_dtype(table[column]):
                table = table.assign(**{column: table[column].astype(str)})
    return pa.Table.from_pandas(table, schema=schema, preserve_index=False)


def _text_ids_after_integers(schema, table):
    """The id column of ``table`` that is text where ``schema`` holds integers, if any."""
    import pyarrow as pa

    for column in _ID_OUTPUT_COLUMNS:
        if column in table.columns and schema.field(column).type == pa.int64():
            if not is_integer_dtype(table[column]):
                return column
    return None


class _FileSink:
    """One file for every video: each gives the columns of the first."""

    columns = None

    def _same_columns(self, video, table):
        if self.columns is None:
            self.columns = list(table.columns)
        elif list(table.columns) != self.columns:
            raise ValueError(
                f"video {video!r} gives the columns {list(table.columns)}, the videos "
                f"before it {self.columns}: write one file per video (--out DIR)."
            )


class _ParquetSink(_FileSink):
    def __init__(self, path):
        self.path, self.writer, self.schema = path, None, None
        self.empty = None  # the first video, while every video so far was empty

    def write(self, video, table):
        self._same_columns(video, table)
        if self.writer is None:
            if not len(table):  # no rows, so no types yet: the first rows give them
                self.empty = self.empty or table
                return
            self._open(table)
        elif column := _text_ids_after_integers(self.schema, table):
            raise ValueError(
                f"video {video!r} has text {column} ids, the videos before it integers: "
                "one Parquet file holds one kind; write one file per video (--out DIR) "
                "or a CSV file."
            )
        try:
            self.writer.write_table(_to_arrow(table, self.schema))
        except (ValueError, TypeError) as error:  # pyarrow's ArrowInvalid is a ValueError
            raise ValueError(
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


class _CsvSink(_FileSink):
    def __init__(self, path):
        self.path = path

    def write(self, video, table):
        first = self.columns is None
        self._same_columns(video, table)
        table.to_csv(self.path, mode="w" if first else "a", header=first, index=False)

    def close(self):
        if self.columns is None:  # no video at all: an empty file, not a missing one
            Path(self.path).write_text("")


class _FolderSink:
    def __init__(self, folder, file_format):
        self.folder, self.format, self.names = Path(folder), file_format, {}

    def write(self, video, table):
        name = output_name(video)
        key = name.casefold()  # one file on a case-insensitive file system
        if key in self.names:
            raise ValueError(
                f"videos {self.names[key]!r} and {str(video)!r} both give the output file "
                f"name {name!r}.{self.format}; rename one, or write one file (--out FILE)."
            )
        self.names[key] = str(video)
        path = self.folder / f"{name}.{self.format}"
        if self.format == "parquet":
            import pyarrow.parquet as pq

            pq.write_table(_to_arrow(table), path)
        else:
            table.to_csv(path, index=False)
