"""Which pose-estimator format a path holds, and reading it whole or one video at a time.

The formats (:data:`POSE_FORMATS`: ``"openpose"``, ``"alphapose"``, ``"mmpose"``,
``"ultralytics"``, ``"table"``) and what each holds are the table of docs/cli.rst
(``skcross predict``). Detection looks at names and the first bytes of a file only.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from pandas.api.types import is_numeric_dtype

from .._classes import format_names, format_rows
from .._io import check_table_complete
from ..pose._input import canonical_keypoint_names, check_numbers
from ..pose._layouts import available_layouts, get_layout, is_keypoint_column, keypoint_columns
from ..pose._validation import int64_values
from ._frames import ProcessedFrames, merged_frames
from ._mmpose import BOX_COLUMNS, read_mmpose
from ._readers import _OPENPOSE_NAME, _openpose_files, read_alphapose, read_openpose
from ._ultralytics import _files as _ultralytics_files
from ._ultralytics import _video_frame, read_ultralytics

__all__ = ["POSE_FORMATS", "detect_pose_format", "read_poses"]

#: The input formats :func:`read_poses` and ``skcross predict`` understand.
POSE_FORMATS = ("openpose", "alphapose", "mmpose", "ultralytics", "table")

#: Columns of a tidy table that hold integers when present (frame numbers,
#: the person's number within its frame); its track ids are identifiers
#: (:func:`_check_track_ids`), its keypoint and box columns numbers or nothing.
_INTEGER_COLUMNS = ("frame", "person")

#: Columns of a tidy table that hold identifiers when present: tracker ids and
#: the pedestrian ids of ``skcross data jaad`` and ``data synth --sequences``.
ID_COLUMNS = ("track", "ped_id")

#: Suffixes of videos and images: what a pose estimator reads, not skcross.
MEDIA_SUFFIXES = (
    ".mp4", ".avi", ".mov", ".mkv", ".webm", ".mpg", ".mpeg", ".m4v", ".wmv", ".seq",
    ".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff",
)  # fmt: skip
#: What :func:`detect_pose_format` reads, for the messages.
READABLE = (
    "an OpenPose *_keypoints.json folder, an AlphaPose or MMPose .json, ultralytics YOLO-pose "
    ".txt / .csv results, or a tidy .csv / .parquet table of <keypoint>_x, _y[, _c] columns"
)

_PEEK_BYTES = 1 << 16
_TABLE_SUFFIXES = (".csv", ".parquet", ".pq")


def detect_pose_format(path):
    """The format of pose-estimator output at ``path`` (one of :data:`POSE_FORMATS`).

    Parameters
    ----------
    path : str or Path
        A file or folder.

    Returns
    -------
    str
        ``"openpose"``, ``"alphapose"``, ``"mmpose"``, ``"ultralytics"`` or
        ``"table"``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist or is a folder without pose files.
    ValueError
        If the content fits no supported format (the message names the
        file and what was expected).

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from skcross.datasets import detect_pose_format
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "alphapose-results.json"
    >>> _ = path.write_text(json.dumps([{"image_id": "1.jpg", "keypoints": [0.0] * 51}]))
    >>> detect_pose_format(path)
    'alphapose'
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder.")
    if path.is_dir():
        return _folder_format(path)
    suffix = path.suffix.lower()
    if suffix in MEDIA_SUFFIXES:
        raise ValueError(_media_message(path, "is a video or image file"))
    if suffix == ".json":
        return _json_format(path)
    if suffix == ".txt":
        return "ultralytics"
    if suffix in (".parquet", ".pq"):
        return "table"
    if suffix == ".csv":
        header = _csv_header(path)
        if {"box", "keypoints"} <= set(header):
            return "ultralytics"
        return "table"
    raise ValueError(
        f"{path}: unknown pose format (suffix {path.suffix!r}); expected {READABLE} (or "
        "pass the format)."
    )


def _folder_format(path):
    files = [p for p in path.rglob("*") if p.is_file() and not p.name.startswith(".")]
    if not files:
        raise FileNotFoundError(f"{path}: the folder is empty; no pose files to read.")
    if any(p.name.endswith("_keypoints.json") for p in files):
        return "openpose"
    suffixes = {p.suffix.lower() for p in files}
    jsons = sorted(p for p in files if p.suffix.lower() == ".json")
    # MMPoseInferencer's pred_out_dir: one JSON per image (or per video)
    if jsons and _json_format(jsons[0], missing=None) == "mmpose":
        return "mmpose"
    if ".txt" in suffixes:
        return "ultralytics"
    if suffixes & {".parquet", ".pq"}:
        return "table"
    if ".csv" in suffixes:
        first = sorted(p for p in files if p.suffix.lower() == ".csv")[0]
        if {"box", "keypoints"} <= set(_csv_header(first)):
            return "ultralytics"
        raise ValueError(
            f"{path}: a folder of CSV files that are not ultralytics results ({first.name} "
            "has no 'box' and 'keypoints' columns); pass one tidy CSV file instead."
        )
    if suffixes & set(MEDIA_SUFFIXES):
        found = ", ".join(sorted(suffixes & set(MEDIA_SUFFIXES)))
        raise ValueError(_media_message(path, f"holds video or image files ({found})"))
    raise FileNotFoundError(
        f"{path}: no pose files (OpenPose *_keypoints.json, MMPose .json, ultralytics "
        f".txt/.csv, Parquet) in the folder; found {', '.join(sorted(suffixes))}."
    )


def _media_message(path, what):
    return (
        f"{path} {what}; skcross reads poses, not pixels. Run a "
        "pose estimator first (OpenPose, AlphaPose, MMPose, ultralytics YOLO-pose) and give "
        f"its output: {READABLE}."
    )


def _json_format(path, missing="raise"):
    """The format of a JSON file from its first bytes; ``missing`` when none fits (or an
    error, by default)."""
    with open(path, "rb") as f:
        head = f.read(_PEEK_BYTES).decode("utf-8", errors="replace")
    # the outer JSON value first: OpenPose writes an object, AlphaPose a list of
    # detections (which may carry any key, 'people' too), MMPose either
    outer = head.lstrip("\ufeff \t\r\n")[:1]
    if outer == "[":
        if '"image_id"' in head:
            return "alphapose"
        if '"keypoint_scores"' in head or '"instances"' in head:
            return "mmpose"
    elif outer == "{":
        if '"instance_info"' in head:
            return "mmpose"
        if '"pose_keypoints_2d"' in head or '"people"' in head:
            return "openpose"
    if missing != "raise":
        return missing
    if head.strip() == "[]":
        raise ValueError(
            f"{path}: an empty JSON list (no detections), which AlphaPose and MMPose both "
            "write; pass the format (--format alphapose or mmpose)."
        )
    raise ValueError(
        f"{path}: unknown JSON pose format; expected OpenPose ('people'), AlphaPose "
        "(a list with 'image_id') or MMPose ('instance_info' / 'keypoint_scores')."
    )


def _csv_header(path):
    try:
        return [str(c) for c in pd.read_csv(path, nrows=0).columns]
    except (pd.errors.EmptyDataError, UnicodeDecodeError):
        return []


def table_layout(columns, source, layout=None):
    """The layout whose ``<kp>_x, <kp>_y`` columns are all in ``columns`` (the largest)."""
    columns = set(columns)
    if layout is not None:
        spec = get_layout(layout)
        absent = [c for c in keypoint_columns(spec) if c not in columns]
        if absent:
            raise ValueError(
                f"{source}: lacks the {spec.name} keypoint columns {format_names(absent)}."
            )
        # a table of a larger layout read as a smaller one keeps the larger one's extra
        # keypoints as other columns; convert_layout refuses to derive one of them again
        return spec.name
    complete = [
        spec
        for spec in map(get_layout, available_layouts())
        if all(c in columns for c in keypoint_columns(spec))
    ]
    if not complete:
        raise ValueError(
            f"{source}: no keypoint columns of a known layout: expected <keypoint>_x, "
            f"<keypoint>_y (optionally <keypoint>_c) for every keypoint of one of "
            f"{', '.join(available_layouts())}; its columns are "
            f"{format_names(sorted(columns), 10)}."
        )
    return max(complete, key=lambda spec: spec.n_keypoints).name


def read_poses(
    path, *, format=None, layout=None, image_size=None, save_conf=None, coordinates="pixels"
):
    """Read pose-estimator output of any supported format into one tidy table.

    The table is in pixels, which skcross's models read: a reader that knows
    its format's unit applies it (ultralytics' ``xyn`` text results are
    multiplied by ``image_size``); coordinates that a format does not say
    (a tidy table, such as PIE's released OpenPose poses, 0..1 relative to
    each pedestrian's crop) are declared with ``coordinates`` and brought to
    pixels by :func:`skcross.to_pixels`. Undeclared 0..1 poses are refused
    by the models, saying how to declare them.

    Parameters
    ----------
    path : str or Path
        A file or folder (see :data:`POSE_FORMATS`).
    format : str, optional
        One of :data:`POSE_FORMATS`; detected by default
        (:func:`detect_pose_format`).
    layout : str, optional
        Keypoint layout, for OpenPose and tidy tables; detected by default.
    image_size : (width, height), optional
        Frame size, for ultralytics text results and ``"image-normalized"``
        coordinates.
    save_conf : bool, optional
        For ultralytics text results (see :func:`read_ultralytics`).
    coordinates : {"pixels", "normalized", "image-normalized", "crop-normalized"}, \
default="pixels"
        The unit of the input's coordinates (see :func:`skcross.to_pixels`):
        ``"image-normalized"`` (``x / width``, ``y / height``; give
        ``image_size``) and ``"crop-normalized"`` (relative to each
        detection's box, which the table must have as ``xtl, ytl, xbr, ybr``
        columns: without them the crop's aspect cannot be undone, and the
        input is refused) are brought to pixels; ``"pixels"`` and
        ``"normalized"`` (0..1 in one unit for x and y, a square crop: give
        the model ``select__coordinates="normalized"``) are kept as they are.

    Returns
    -------
    DataFrame
        The reader's table: ``video``, ``frame``, ``person`` (and the box
        when known), then keypoint columns; ``attrs["layout"]``.

    Raises
    ------
    ValueError
        If the input cannot be read (naming the file), or ``coordinates``
        cannot be undone: ``"crop-normalized"`` without box columns,
        ``"image-normalized"`` without ``image_size``, or anything but
        pixels for ultralytics results (read in pixels already).

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from skcross.datasets import read_poses
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "clip_000000000001_keypoints.json").write_text(
    ...     json.dumps({"people": [{"pose_keypoints_2d": [1.0, 2.0, 0.9] * 25}]}))
    >>> df = read_poses(folder)
    >>> df.attrs["layout"], len(df)
    ('body25', 1)
    """
    from ..pose._coordinates import INPUT_COORDINATES

    if coordinates not in INPUT_COORDINATES:
        raise ValueError(
            f"coordinates must be one of {list(INPUT_COORDINATES)}; got {coordinates!r}."
        )
    if coordinates != "pixels" and (format or detect_pose_format(path)) == "ultralytics":
        raise ValueError(
            f"coordinates={coordinates!r}: {path} holds ultralytics results, which are read "
            "in pixels already (text results with image_size=); leave coordinates='pixels'."
        )
    videos = [
        unit.load()
        for unit in iter_pose_videos(
            path,
            format=format,
            layout=layout,
            image_size=image_size if coordinates != "image-normalized" else None,
            save_conf=save_conf,
        )
    ]
    if not videos:
        raise ValueError(f"{path}: no poses to read.")
    table = pd.concat(videos, ignore_index=True) if len(videos) > 1 else videos[0]
    table.attrs = dict(videos[0].attrs)
    frames = merged_frames(videos)
    if frames is not None:
        table.attrs["frames"] = frames
    if coordinates in ("pixels", "normalized"):
        return table
    from ..pose._coordinates import to_pixels

    try:
        return to_pixels(table, coordinates, image_size=image_size)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


@dataclass
class PoseVideo:
    """The poses of one video: a table already read, or the files to read.

    ``load()`` gives the reader's table; a unit is picklable, so a worker
    process can read its own files.
    """

    video: str
    source: str
    format: str
    files: list = None
    table: pd.DataFrame = None
    options: dict = field(default_factory=dict)

    def load(self):
        """The video's pose table (reading its files if needed)."""
        if self.table is not None:
            return self.table
        if self.format == "openpose":
            return read_openpose(self.files, **self.options)
        return read_ultralytics(self.files, video=self.video, **self.options)


def iter_pose_videos(
    path,
    *,
    format=None,
    layout=None,
    image_size=None,
    save_conf=None,
    chunk_rows=50_000,
    id_columns=ID_COLUMNS,
    track_column="track",
):
    """The poses at ``path``, one :class:`PoseVideo` per video, in input order.

    Folders of per-frame files (OpenPose, ultralytics) yield the list of
    each video's files, to be read by whoever processes it; one-file formats
    are read once and split by video; tidy tables are read ``chunk_rows``
    rows at a time and must be grouped by video (rows of one video
    together), so memory stays bounded by the largest video. A tidy table's
    ``id_columns`` that it has hold identifiers, read as written; its
    ``track_column`` (one of them, or None) must have one on every row
    (:func:`_check_track_ids`), the others are carried as they are.
    """
    path = Path(path)
    format = detect_pose_format(path) if format is None else format
    if format not in POSE_FORMATS:
        raise ValueError(f"unknown pose format {format!r}; expected one of {POSE_FORMATS}.")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder.")
    if format == "openpose":
        yield from _file_videos(path, format, _openpose_files(path), _openpose_video,
                                {"layout": layout})  # fmt: skip
    elif format == "ultralytics":
        options = {"image_size": image_size, "save_conf": save_conf}
        files = _ultralytics_files(path)
        yield from _file_videos(path, format, files, lambda f: _video_frame(f, None)[0], options)
    elif format in ("alphapose", "mmpose"):
        table = read_alphapose(path) if format == "alphapose" else read_mmpose(path)
        yield from _split_videos(table, str(path), format)
    else:
        yield from _table_videos(path, layout, chunk_rows, tuple(id_columns), track_column)


def _openpose_video(file):
    match = _OPENPOSE_NAME.match(file.name)
    if match is None:
        raise ValueError(f"{file}: an OpenPose file name must end in '_<frame>_keypoints.json'.")
    return match["video"] or file.parent.name


def _file_videos(path, format, files, video_of, options):
    groups = {}
    for file in files:
        groups.setdefault(video_of(file), []).append(file)
    for video, group in groups.items():
        yield PoseVideo(video, str(path), format, files=group, options=options)


def _split_videos(table, source, format):
    attrs = dict(table.attrs)
    frames = attrs.get("frames", ProcessedFrames())
    videos = list(dict.fromkeys(table["video"].tolist() + [v for v, _ in frames]))
    if not videos:  # an empty result list: one empty video, so an output has its columns
        videos = [Path(source).stem]
    frames_of = frames.by_video()
    for video in videos:
        part = table[table["video"] == video].reset_index(drop=True)
        part.attrs = {**attrs, "frames": frames_of.get(str(video), ProcessedFrames())}
        yield PoseVideo(str(video), source, format, table=part)


def _parquet_files(folder):
    """The Parquet files of a folder table, in the order they are read."""
    return sorted(p for p in folder.rglob("*") if p.suffix.lower() in (".parquet", ".pq"))


def _table_chunks(path, chunk_rows, id_columns=()):
    """``(file, DataFrame)`` chunks of a tidy CSV / Parquet file or Parquet folder,
    indexed by their rows in the file (from 0, header excluded)."""
    if path.is_dir():
        files = _parquet_files(path)
        if not files:
            raise FileNotFoundError(
                f"{path}: the folder holds no table files (.parquet, .pq) for format "
                "'table'; pass one tidy .csv file, or another --format."
            )
    else:
        files = [path]
    for file in files:
        if file.suffix.lower() in _TABLE_SUFFIXES:  # as skcross train --data: none cut short
            check_table_complete(file)
        if file.suffix.lower() == ".csv":
            try:
                # ids as written: "002" and "2" are two pedestrians, not the number 2
                dtype = {column: str for column in id_columns}
                reader = pd.read_csv(file, chunksize=chunk_rows, dtype=dtype)
                for chunk in reader:
                    yield file, chunk
            except pd.errors.EmptyDataError:
                raise ValueError(f"{file}: the CSV file is empty.") from None
        elif file.suffix.lower() in (".parquet", ".pq"):
            parquet = _parquet_file(file)
            start = 0
            # one reader per row group: a single reader over the whole file keeps
            # memory of every group it has read (peak RSS grew with the file)
            for group in range(parquet.num_row_groups):
                for batch in parquet.iter_batches(batch_size=chunk_rows, row_groups=[group]):
                    chunk = batch.to_pandas()
                    chunk.index = pd.RangeIndex(start, start + len(chunk))
                    start += len(chunk)
                    yield file, chunk
        else:
            raise ValueError(
                f"{file}: a tidy pose table must be .csv or .parquet; got {file.suffix!r}."
            )


def _table_videos(path, layout, chunk_rows, id_columns, track_column="track"):
    found = None
    done = set()
    pending = []  # chunks of the current video
    current = None
    names = {}  # per file: its columns with keypoint aliases resolved, as the API reads them
    for file, chunk in _table_chunks(path, chunk_rows, id_columns):
        if file not in names:
            names[file] = canonical_keypoint_names(list(chunk.columns), str(file))
        chunk.columns = names[file]
        if found is None:
            found = table_layout(chunk.columns, file, layout)
            if "frame" not in chunk.columns:
                raise ValueError(
                    f"{file}: a tidy pose table needs a 'frame' column (integer frame "
                    f"numbers); its columns are {list(chunk.columns)[:10]} ... Poses "
                    "without frames (skcross data synth --out without --sequences) are "
                    "for skcross train / compare --data, or skcross.load_model()."
                    "predict(table) in Python; skcross data synth --sequences N writes "
                    "frames."
                )
            values = keypoint_columns(found, confidence=True) + BOX_COLUMNS
        if chunk.empty:
            continue
        check_numbers(chunk, [c for c in values if c in chunk], file, finite=True)
        # in place: the chunk is ours, and a copy of it would double the memory
        if "video" not in chunk.columns:
            chunk["video"] = file.stem if not path.is_dir() else path.name
        elif chunk["video"].dtype != object:
            chunk["video"] = chunk["video"].astype(str)
        for column in _INTEGER_COLUMNS:
            if column in chunk.columns:
                _check_integers(chunk, column, file)
        if track_column in chunk.columns:  # the others (a ped_id beside it) are only carried
            _check_track_ids(chunk, track_column, file)
        videos = chunk["video"].to_numpy()
        # positions where the video changes, within the chunk
        starts = np.flatnonzero(np.r_[True, videos[1:] != videos[:-1]])
        for start, stop in zip(starts, np.r_[starts[1:], len(chunk)], strict=True):
            video = videos[start]
            if video != current:
                if current is not None:
                    yield _table_video(pending, current, path, found, id_columns)
                    done.add(current)
                if video in done:
                    raise ValueError(
                        f"{file}: rows of video {video!r} are not together (it appears "
                        "again further on); sort the table by video, frame first."
                    )
                current, pending = video, []
            pending.append(chunk.iloc[start:stop])
    if current is None:
        raise ValueError(f"{path} holds no poses (only a header).")
    yield _table_video(pending, current, path, found, id_columns)


def _whole(numbers):
    """Which of ``numbers`` (NaN where not a number) are finite whole numbers."""
    numbers = np.asarray(numbers, dtype=np.float64)
    return np.isfinite(numbers) & (numbers % 1 == 0)


def _check_integers(chunk, column, file):
    """Every value of ``column`` in a chunk of ``file`` is an integer; else its rows are
    named."""
    # a whole number beyond int64 (a frame of 1e20) would wrap to -2**63
    bad = int64_values(chunk[column])[1]
    if bad.any():
        videos = ", ".join(map(repr, dict.fromkeys(chunk["video"].to_numpy()[bad])))
        raise ValueError(
            f"{file}: video {videos} has {column} values that are not integers (of at most "
            f"{np.iinfo(np.int64).max}) at row(s) "
            f"{format_rows(chunk.index[bad])} (rows count from 0, header excluded), e.g. "
            f"{chunk[column][bad].head(3).tolist()}."
        )


def table_columns(path, *, every=True):
    """The column names of a tidy table, read from its header only; for a folder of
    Parquet files, those every file has (``every=False``: any file has), in the
    order the files give them."""
    path = Path(path)
    if not path.is_dir():
        if path.suffix.lower() == ".csv":
            return _csv_header(path)
        return list(_parquet_file(path).schema_arrow.names)
    names = [list(_parquet_file(file).schema_arrow.names) for file in _parquet_files(path)]
    ordered = list(dict.fromkeys(c for file in names for c in file))
    if not every:
        return ordered
    return [c for c in ordered if all(c in file for file in names)]


def _parquet_file(path):
    """A ``pyarrow.parquet.ParquetFile``; a file that is not Parquet is refused by name."""
    import pyarrow.parquet as pq

    try:
        return pq.ParquetFile(path)
    except ValueError as error:  # pyarrow's ArrowInvalid (e.g. no footer) names no file
        raise ValueError(f"{path}: not a readable Parquet file ({error}).") from None


def _check_track_ids(chunk, column, file):
    """Every id of ``column`` in a chunk of ``file`` is an integer or a text (an
    identifier, such as PIE's ``"5_1_1731"``); a missing id, or a number with a
    fraction (two tracks 1.7 and 1.2 would not be told apart by a tracker's
    integer ids) is refused naming the rows."""
    values = chunk[column]
    missing = values.isna().to_numpy() | values.astype(str).str.strip().eq("").to_numpy()
    numbers = pd.to_numeric(values, errors="coerce").to_numpy(dtype=np.float64)
    fractional = ~np.isnan(numbers) & ~_whole(numbers)
    bad = missing | fractional
    if bad.any():
        raise ValueError(
            f"{file}: column {column!r} has ids that are missing or numbers that are "
            f"not integers at row(s) {format_rows(chunk.index[bad])} (rows count from 0, "
            f"header excluded), e.g. {values[bad].head(3).tolist()}; an id is an "
            "integer or a text such as '5_1_1731'."
        )


def _whole_ids(values):
    """Whether a column holds an id on every row, none a number with a fraction
    (always so for the checked track column; a carried one may have gaps)."""
    if values.isna().any():
        return False
    numbers = pd.to_numeric(values, errors="coerce").to_numpy(dtype=np.float64)
    return bool((np.isnan(numbers) | _whole(numbers)).all())


def _track_ids(values):
    """A video's checked track ids as they are: a column of numbers (whole, checked)
    as integers; a text column as integers only when every id is written as one
    (``"7"``, not ``"007"``), else as the texts themselves ("002" and "2" stay
    two ids)."""
    if is_numeric_dtype(values):
        return values.astype(np.int64)
    text = values.map(lambda v: v if isinstance(v, str) else str(int(v))).astype(str)
    if text.str.fullmatch(r"-?(0|[1-9][0-9]*)").all():
        return text.astype(np.int64)
    return text


def _check_one_row_per_detection(table, video, path):
    """A detection (video, frame, person) is one row: two rows of one person in one
    frame, or two identical rows (without a person column), are refused naming
    them, rows counted in the file (``table``'s index)."""
    by = ["frame", "person"] if "person" in table.columns else list(table.columns)
    twice = table.duplicated(by, keep=False).to_numpy()
    if "person" not in table.columns:  # rows without any keypoint may well be alike
        keypoints = [c for c in table.columns if is_keypoint_column(c)]
        twice = twice & table[keypoints].notna().any(axis=1).to_numpy()
    if twice.any():
        what = "the same frame and person" if "person" in table.columns else "the same values"
        raise ValueError(
            f"{path}: video {video!r} has rows with {what} at row(s) "
            f"{format_rows(table.index[twice])} (rows count from 0, header excluded): one "
            "detection is one row; drop the duplicates, or number the people of a frame "
            "apart (column 'person')."
        )


def _table_video(chunks, video, path, layout, id_columns):
    table = pd.concat(chunks) if len(chunks) > 1 else chunks[0].copy()
    _check_one_row_per_detection(table, video, path)  # by the rows of the file
    table.index = pd.RangeIndex(len(table))
    # checked above; numbers read as text (a Parquet string column) become numbers
    for column in _INTEGER_COLUMNS:
        if column in table.columns:
            table[column] = int64_values(table[column])[0]
    for column in BOX_COLUMNS:
        if column in table.columns:
            table[column] = pd.to_numeric(table[column])
    for column in id_columns:
        if column in table.columns and _whole_ids(table[column]):
            table[column] = _track_ids(table[column])
    if "person" not in table.columns:
        table["person"] = table.groupby("frame").cumcount()
    table.attrs = {"layout": layout, "person_is_track": "track" in table.columns}
    return PoseVideo(str(video), str(path), "table", table=table)
