"""Read pose-estimator output into tidy pose tables.

The tables every reader returns (columns, ``attrs["layout"]``, ``attrs["frames"]``,
``attrs["empty_poses"]``) and the rules they share (nothing read twice, integer track
ids, frame numbers that fit int64, finite keypoints) are in docs/data.rst (the
documentation's *Data* page); :func:`_table`, :func:`_track_id`, :func:`_frame_number`
and :func:`_check_finite` hold the rules.
"""

import json
import math
import re
import warnings
from numbers import Real
from pathlib import Path

import numpy as np
import pandas as pd

from .._stacklevel import user_stacklevel
from ..pose._layouts import get_layout, keypoint_columns
from ..pose._rules import missing_mask
from ._frames import ProcessedFrames

__all__ = ["read_alphapose", "read_openpose"]

#: Each reader's layouts by keypoint count, resolved once.
_OPENPOSE_LAYOUTS = {found.n_keypoints: found for found in map(get_layout, ("body25", "coco18"))}
_ALPHAPOSE_LAYOUTS = {found.n_keypoints: found for found in map(get_layout, ("coco17", "halpe26"))}
_MAX_FRAME = np.iinfo(np.int64).max
_OPENPOSE_NAME = re.compile(r"^(?P<video>.*?)_?(?P<frame>\d+)_keypoints\.json$")


def _layout_for(count, known, path, forced):
    """The layout (resolved) of a file whose poses have ``count`` keypoints."""
    if forced is not None:
        if forced.n_keypoints != count:
            raise ValueError(
                f"{path}: poses have {count} keypoints but layout {forced.name!r} has "
                f"{forced.n_keypoints}."
            )
        return forced
    if count not in known:
        choices = ", ".join(f"{n} ({found.name})" for n, found in sorted(known.items()))
        raise ValueError(
            f"{path}: poses have {count} keypoints, which fits no supported layout; "
            f"expected {choices}."
        )
    return known[count]


def _keypoint_rows(flat, where, count_known, forced, layout):
    """``(n, K*3)`` array of ``x, y, c`` with NaN where ``c == 0``; checks the layout.

    ``where`` names the file and the entry (person or detection) in errors.
    """
    if not isinstance(flat, (list, tuple)):
        raise ValueError(f"{where}: keypoints must be a list of numbers; got {flat!r:.60}.")
    bad = [v for v in flat if isinstance(v, bool) or not isinstance(v, (int, float))]
    if bad:
        raise ValueError(f"{where}: keypoints must be numbers; got {bad[0]!r:.60} in the list.")
    arr = np.asarray(flat, dtype=np.float64)
    _check_finite(arr, where)
    if arr.size % 3:
        raise ValueError(
            f"{where}: keypoints must be a flat list of x, y, confidence triples; got "
            f"{arr.size} numbers."
        )
    found = _layout_for(arr.size // 3, count_known, where, forced)
    if layout is not None and found.name != layout.name:
        raise ValueError(
            f"{where}: poses in layout {found.name!r} after poses in {layout.name!r}; "
            f"read one layout at a time."
        )
    cube = arr.reshape(-1, 3).copy()
    cube[missing_mask(cube[:, 2]), :2] = np.nan
    return cube.reshape(-1), found


def _frame_number(digits, where):
    """A frame number from its digits (or an integer); it must fit the int64 ``frame``
    column: the one rule of every reader and table (no 1e20 read as -2**63)."""
    frame = int(digits)
    if not -_MAX_FRAME <= frame <= _MAX_FRAME:
        raise ValueError(f"{where}: frame number {digits} is too large (at most {_MAX_FRAME}).")
    return frame


def _track_id(value, where, key="idx"):
    """A tracker's id as an int, None when absent: the one rule of every reader.

    An integer, or a float without a fraction (JSON and text results write
    ``3.0``); a fraction (1.7 and 1.2 would both become track 1 and merge two
    people), a bool, NaN or text is refused naming ``where`` (the file and the
    entry). AlphaPose versions that wrap ``idx`` in a list are unwrapped.
    """
    if isinstance(value, (list, tuple)):
        value = value[0] if value else None
    if value is None:
        return None
    whole = (
        isinstance(value, Real)
        and not isinstance(value, (bool, np.bool_))
        and math.isfinite(value)
        and float(value).is_integer()
        and abs(value) <= _MAX_FRAME
    )
    if not whole:
        why = " (ids with a fraction would merge people)" if isinstance(value, Real) else ""
        raise ValueError(f"{where}: {key!r} must be an integer track id; got {value!r:.60}{why}.")
    return int(value)


def _check_finite(values, where, what="keypoints"):
    """Refuse an infinite keypoint value (``1e999`` in a JSON file, ``inf`` in a
    text line), naming the file and the entry: the one rule of every reader.
    NaN is a missing value and passes."""
    values = np.asarray(values, dtype=np.float64)
    infinite = np.isinf(values)
    if infinite.any():
        raise ValueError(
            f"{where}: {what} must be finite numbers; got {values[infinite][0]} at position "
            f"{int(np.flatnonzero(infinite.ravel())[0])} (a missing keypoint has "
            "confidence 0)."
        )


def _load_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc}).") from None
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start})."
        ) from None


def _check_one_detection_each(meta, sources):
    """One row per (video, frame, person): the one rule of every reader. A person
    twice in one frame (a repeated track id, a frame entry repeated) is refused
    naming both entries; ``sources`` gives each row's ``(file, entry)``."""
    twice = np.flatnonzero(meta.duplicated(["video", "frame", "person"], keep=False))
    if not twice.size:
        return
    video, frame, person = meta.loc[twice[0], ["video", "frame", "person"]]
    same = meta.index[(meta["video"] == video) & (meta["frame"] == frame)
                      & (meta["person"] == person)]  # fmt: skip
    (file0, entry0), (file1, entry1) = sources[same[0]], sources[same[1]]
    first = entry0 if file0 == file1 else f"{file0}, {entry0}"
    raise ValueError(
        f"{file1}, {entry1} repeats person {person} of {video} frame {frame} ({first}); "
        f"one detection per person and frame ({len(twice)} such rows in all)."
    )


def _table(meta_rows, pose_rows, layout, frames, meta_columns, *, confidence=True, sources=None):
    """The tidy table of a reader; ``sources`` (each row's ``(file, entry)``) name the
    entries of a refused duplicate."""
    names = keypoint_columns(layout, confidence=confidence)
    meta = pd.DataFrame(meta_rows, columns=meta_columns)
    if sources is not None:
        _check_one_detection_each(meta, sources)
    meta["frame"] = meta["frame"].astype(np.int64)
    values = np.vstack(pose_rows) if pose_rows else np.empty((0, len(names)))
    df = pd.concat([meta, pd.DataFrame(values, columns=names)], axis=1)
    df = df.sort_values(["video", "frame", "person"], kind="stable", ignore_index=True)
    df.attrs["layout"] = layout.name
    df.attrs["frames"] = ProcessedFrames(frames)
    return df


def _visible_files(folder, pattern, suffixes=None):
    """The files matching ``pattern`` (and ``suffixes``, lower case) under ``folder`` and
    how many hidden ones were skipped (with a warning naming them): macOS '._*'
    AppleDouble files, copies under '.ipynb_checkpoints'... are not pose output."""
    files, hidden = [], []
    for file in sorted(folder.rglob(pattern)):
        if suffixes is not None and file.suffix.lower() not in suffixes:
            continue
        is_hidden = any(part.startswith(".") for part in file.relative_to(folder).parts)
        (hidden if is_hidden else files).append(file)
    if hidden:
        warnings.warn(
            f"Skipped {len(hidden)} hidden file{'s' if len(hidden) > 1 else ''} "
            f"(names starting with '.', e.g. macOS '._' files) under {folder}: "
            f"{', '.join(str(f.relative_to(folder)) for f in hidden[:3])}"
            f"{' ...' if len(hidden) > 3 else ''}.",
            UserWarning,
            stacklevel=user_stacklevel(),
        )
    return files, len(hidden)


def _input_files(dir_or_files, pattern, missing, empty, suffixes=None):
    """The files a reader reads: one file, the files given, or the visible files of a
    folder matching ``pattern`` (and ``suffixes``); ``missing`` begins the error for a
    path that is not there, ``empty`` the one for a folder without such files."""
    if not isinstance(dir_or_files, (str, Path)):  # several files
        files = [Path(f) for f in dir_or_files]
        for f in files:
            if not f.is_file():
                raise FileNotFoundError(f"{missing}: {f}")
        return files
    path = Path(dir_or_files)
    if not path.exists():
        raise FileNotFoundError(f"{missing}: {path}")
    if path.is_file():
        return [path]
    files, hidden = _visible_files(path, pattern, suffixes)
    if not files:
        skipped = f" (only {hidden} hidden ones, skipped)" if hidden else ""
        raise FileNotFoundError(f"{empty} under {path}{skipped}")
    return files


def _openpose_files(dir_or_files):
    return _input_files(
        dir_or_files, "*_keypoints.json", "OpenPose output not found", "No *_keypoints.json files"
    )


def read_openpose(dir_or_files, *, layout=None):
    """Read OpenPose ``*_keypoints.json`` files (``--write_json`` output).

    OpenPose writes one file per frame, ``<video>_<frame>_keypoints.json``
    (e.g. ``video_0054_000000000193_keypoints.json``), holding
    ``{"people": [{"pose_keypoints_2d": [x0, y0, c0, x1, ...], ...}]}`` in
    pixels; the BODY_25 model gives 25 keypoints, the COCO model 18. The
    video name and frame number come from the file name (a file named only
    ``<frame>_keypoints.json`` takes its folder's name as video).

    Parameters
    ----------
    dir_or_files : str, Path or iterable of paths
        A directory (searched recursively for ``*_keypoints.json``; hidden
        files and folders, whose names start with ``.``, such as macOS
        ``._*`` files, are skipped with a warning), one file, or several
        files.
    layout : {"body25", "coco18"}, optional
        Force the layout; by default it follows the keypoint count.

    Returns
    -------
    DataFrame
        ``video``, ``frame``, ``person`` (index in the file's ``people``),
        then the layout's ``<kp>_x, <kp>_y, <kp>_c`` columns; ``attrs`` as the
        documentation's *Data* page (``docs/data.rst``) says.

    Raises
    ------
    FileNotFoundError
        If the directory or a file does not exist.
    ValueError
        If a file is not valid UTF-8 JSON or not an object with a ``people``
        list, its name has no frame number, an
        entry is not a list of numbers, its keypoint count fits no layout, or
        two files hold the same video and frame (the message names the file,
        the person and, for duplicates, both files).

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from skcross.datasets import read_openpose
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> pose = [10.0, 20.0, 0.9] * 18
    >>> _ = (tmp / "clip_000000000007_keypoints.json").write_text(
    ...     json.dumps({"people": [{"pose_keypoints_2d": pose}]}))
    >>> df = read_openpose(tmp)
    >>> df[["video", "frame", "person", "nose_x", "nose_c"]].to_dict("records")
    [{'video': 'clip', 'frame': 7, 'person': 0, 'nose_x': 10.0, 'nose_c': 0.9}]
    >>> df.attrs["layout"]
    'coco18'
    """
    layout = None if layout is None else get_layout(layout)
    meta, rows, frames, found, empty = [], [], [], None, []
    source = {}  # (video, frame) -> the file it came from
    for path in _openpose_files(dir_or_files):
        match = _OPENPOSE_NAME.match(path.name)
        if match is None:
            raise ValueError(
                f"{path}: an OpenPose file name must end in '_<frame>_keypoints.json'."
            )
        video = match["video"] or path.parent.name
        frame = _frame_number(match["frame"], path)
        if (video, frame) in source:
            # two copies of a run (e.g. a backup folder under the searched one)
            raise ValueError(
                f"{path} and {source[video, frame]} both hold {video} frame {frame}; read "
                "one copy of each run (pass the files or a folder without the copy)."
            )
        source[video, frame] = path
        frames.append((video, frame))
        data = _load_json(path)
        # OpenPose writes "people" in every file, [] for a frame without anybody
        if not isinstance(data, dict) or "people" not in data:
            got = (
                f"an object with keys {list(data)[:5]}"
                if isinstance(data, dict)
                else (f"a JSON {type(data).__name__}")
            )
            raise ValueError(f"{path}: expected a JSON object with a 'people' list; got {got}.")
        people = data["people"]
        if not isinstance(people, list):
            raise ValueError(
                f"{path}: 'people' must be a list of person entries; got "
                f"{'null' if people is None else type(people).__name__}."
            )
        for person, entry in enumerate(people):
            where = f"{path}, person {person}"
            if not isinstance(entry, dict) or "pose_keypoints_2d" not in entry:
                raise ValueError(f"{where}: has no 'pose_keypoints_2d'.")
            flat = entry["pose_keypoints_2d"]
            if isinstance(flat, (list, tuple)) and len(flat) == 0:  # face/hand-only (--body 0)
                empty.append(f"{path.name}#{person}")
                continue
            row, found = _keypoint_rows(flat, where, _OPENPOSE_LAYOUTS, layout, found)
            meta.append((video, frame, person))
            rows.append(row)
    if found is None:
        found = layout or get_layout("body25")
    table = _table(meta, rows, found, frames, ["video", "frame", "person"])
    table.attrs["empty_poses"] = len(empty)
    if empty:
        warnings.warn(
            f"Skipped {len(empty)} OpenPose person entr{'y' if len(empty) == 1 else 'ies'} "
            f"with an empty 'pose_keypoints_2d' (OpenPose run without the body model?), "
            f"e.g. {', '.join(empty[:3])}.",
            UserWarning,
            stacklevel=2,
        )
    return table


def read_alphapose(path, *, video=None, layout=None):
    """Read an AlphaPose results JSON (``alphapose-results.json``).

    AlphaPose writes a list of detections, ``{"image_id": "00193.jpg",
    "category_id": 1, "keypoints": [x0, y0, c0, ...], "score": s, "box": [x,
    y, w, h], "idx": track}``; 17 keypoints are COCO-17 (the default model),
    26 are Halpe-26. The frame number is the last number in the image file
    name's stem.

    Parameters
    ----------
    path : str or Path
        The results file.
    video : str, optional
        Video name for every row. By default the image id's folder when it
        has one (``"video_0054/00193.jpg"``), else the results file's stem.
    layout : {"coco17", "halpe26"}, optional
        Force the layout; by default it follows the keypoint count.

    Returns
    -------
    DataFrame
        ``video``, ``frame``, ``person`` (the detection's ``idx`` when
        present, else its rank within the image), ``score``, then the
        layout's ``<kp>_x, <kp>_y, <kp>_c`` columns; ``attrs`` as
        ``docs/data.rst`` says.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a list of detections, an image id has no frame number,
        an ``idx`` / ``score`` / keypoint is not a number, a keypoint count
        fits no layout, or one image holds the same person twice (the
        message names the file and the detection).

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from skcross.datasets import read_alphapose
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "alphapose-results.json"
    >>> det = {"image_id": "12.jpg", "category_id": 1, "score": 2.5,
    ...        "keypoints": [5.0, 6.0, 0.8] * 17, "box": [0, 0, 10, 20], "idx": 3}
    >>> _ = path.write_text(json.dumps([det]))
    >>> df = read_alphapose(path, video="clip")
    >>> df[["video", "frame", "person", "score", "l_hip_y"]].to_dict("records")
    [{'video': 'clip', 'frame': 12, 'person': 3, 'score': 2.5, 'l_hip_y': 6.0}]
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"AlphaPose results not found: {path}")
    data = _load_json(path)
    if not isinstance(data, list):
        raise ValueError(f"{path}: expected a JSON list of detections.")
    layout = None if layout is None else get_layout(layout)
    meta, rows, frames, found, sources = [], [], [], None, []
    rank = {}  # detections per image
    for i, det in enumerate(data):
        where = f"{path}, detection {i}"
        if not isinstance(det, dict) or "image_id" not in det or "keypoints" not in det:
            raise ValueError(f"{where}: lacks 'image_id' or 'keypoints'.")
        image = Path(str(det["image_id"]))
        numbers = re.findall(r"\d+", image.stem)
        if not numbers:
            raise ValueError(f"{where}: image id {det['image_id']!r} has no frame number.")
        name = video or (image.parent.name if image.parent.name else path.stem)
        frame = _frame_number(numbers[-1], where)
        frames.append((name, frame))
        row, found = _keypoint_rows(det["keypoints"], where, _ALPHAPOSE_LAYOUTS, layout, found)
        person = _track_id(det.get("idx"), where)
        if person is None:
            person = rank.get((name, frame), 0)
        rank[(name, frame)] = rank.get((name, frame), 0) + 1
        sources.append((path, f"detection {i}"))
        score = det.get("score", np.nan)
        if isinstance(score, bool) or not isinstance(score, (int, float)):
            raise ValueError(f"{where}: 'score' must be a number; got {score!r:.60}.")
        meta.append((name, frame, person, float(score)))
        rows.append(row)
    if found is None:
        found = layout or get_layout("coco17")
    return _table(meta, rows, found, frames, ["video", "frame", "person", "score"],
                  sources=sources)  # fmt: skip
