"""Read ultralytics YOLO-pose results (``save_txt`` text or ``to_csv``) into a pose table.

The two ways ultralytics saves pose results (text lines normalized to the image size, or
CSV tables in pixels), both COCO-17, are described in docs/data.rst (the documentation's
*Data* page).
"""

import ast
import re

import numpy as np
import pandas as pd

from ..pose._layouts import get_layout
from ._mmpose import BOX_COLUMNS
from ._readers import _check_finite, _input_files, _table, _track_id

__all__ = ["read_ultralytics"]

_NAME = re.compile(r"^(?P<video>.*?)[_-]?(?P<frame>\d+)$")
_K = 17


def read_ultralytics(path, *, image_size=None, video=None, save_conf=None):
    """Read ultralytics YOLO-pose results saved as text or CSV.

    Parameters
    ----------
    path : str, Path or iterable of paths
        A folder of ``.txt`` (or ``.csv``) files, searched recursively, one
        such file, or several.
    image_size : (width, height), optional
        The frames' size in pixels. Required for text results (their
        coordinates are fractions of the image size); for CSV written with
        ``normalize=True``.
    video : str, optional
        Video name for every row; default the part of each file name before
        its frame number (``clip_000123.txt`` -> ``clip``), else its folder.
    save_conf : bool, optional
        Whether text lines carry the box confidence. By default it follows
        the number of values per line; when that is ambiguous (17 keypoints
        with visibility and one extra value, which may be a confidence or a
        track id) the extra value is a confidence if every one in the file
        lies in ``[0, 1]`` and some is not a whole number, a track id if all
        are whole numbers above 1; otherwise pass it.

    Returns
    -------
    DataFrame
        ``video``, ``frame`` (the last number of the file name), ``person``
        (the track id when tracked, else the line's rank), ``score`` (box
        confidence, NaN when not saved), the box ``xtl, ytl, xbr, ybr`` in
        pixels, then COCO-17 ``<kp>_x, <kp>_y`` and (with visibility)
        ``<kp>_c`` columns in skcross's names; a keypoint with visibility
        0, or at ``(0, 0)`` (how ultralytics writes an undetected one), is
        NaN. ``attrs`` as for :func:`read_mmpose`.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist or a folder has no ``.txt`` / ``.csv``.
    ValueError
        If text results come without ``image_size``, a file name has no
        frame number, a line or row does not hold a COCO-17 pose of finite
        numbers, its track id is not an integer, or one file holds the same
        track twice (the message names the file and the line or row).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from skcross.datasets import read_ultralytics
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> line = "0 0.5 0.5 0.1 0.4 " + "0.5 0.5 0.9 " * 17
    >>> _ = (folder / "clip_7.txt").write_text(line + "\\n")
    >>> df = read_ultralytics(folder, image_size=(1920, 1080))
    >>> df[["video", "frame", "person", "xtl", "ybr", "nose_x"]].to_dict("records")
    [{'video': 'clip', 'frame': 7, 'person': 0, 'xtl': 864.0, 'ybr': 756.0, 'nose_x': 960.0}]
    """
    files = _files(path)
    if image_size is not None:
        image_size = _check_size(image_size)
    kinds = {f.suffix.lower() for f in files}
    if len(kinds) > 1:
        raise ValueError(f"{path}: holds both .txt and .csv results; read one kind at a time.")
    reader = _read_txt if kinds == {".txt"} else _read_csv
    if reader is _read_txt and image_size is None:
        raise ValueError(
            f"{path}: ultralytics text results are normalized to the image size; pass "
            "image_size=(width, height) (--image-size WxH on the command line)."
        )
    meta, rows, frames, tracked, has_vis, sources = [], [], [], None, None, []
    for file in files:
        name, frame = _video_frame(file, video)
        frames.append((name, frame))
        for entry, person, tracked_here, score, box, cube in reader(file, image_size, save_conf):
            if tracked is None:
                tracked = tracked_here
            if has_vis is None:
                has_vis = cube.shape[1] == 3
            if tracked != tracked_here or has_vis != (cube.shape[1] == 3):
                raise ValueError(
                    f"{file}: its lines differ from the earlier files' in track ids or "
                    "keypoint visibility; read one kind of result at a time."
                )
            meta.append((name, frame, person, score, *box))
            rows.append(cube.ravel())
            sources.append((file, entry))
    layout = get_layout("coco17")
    columns = ["video", "frame", "person", "score", *BOX_COLUMNS]
    table = _table(meta, rows, layout, frames, columns, confidence=has_vis is not False,
                   sources=sources)  # fmt: skip
    table.attrs["person_is_track"] = bool(tracked)
    return table


def _files(path):
    missing, empty = "ultralytics results not found", "No .txt or .csv ultralytics results"
    return _input_files(path, "*", missing, empty, suffixes=(".txt", ".csv"))


def _check_size(image_size):
    try:
        width, height = (float(v) for v in image_size)
    except (TypeError, ValueError):
        raise ValueError(f"image_size must be (width, height); got {image_size!r}.") from None
    if not (width > 0 and height > 0):
        raise ValueError(f"image_size must be positive; got {image_size!r}.")
    return width, height


def _video_frame(file, video):
    match = _NAME.match(file.stem)
    if match is None:
        raise ValueError(
            f"{file}: the file name has no frame number (expected e.g. 'clip_000123{file.suffix}')."
        )
    return video or match["video"] or file.parent.name, int(match["frame"])


def _keypoint_cube(values, scale):
    """``(17, 2|3)`` pixels; undetected keypoints (v == 0 or at 0, 0) NaN."""
    cube = values.reshape(_K, -1).copy()
    undetected = (cube[:, 0] == 0) & (cube[:, 1] == 0)
    if cube.shape[1] == 3:
        undetected |= cube[:, 2] <= 0
    cube[:, :2] *= scale
    cube[undetected, :2] = np.nan
    return cube


# values per line after `cls cx cy w h`: 17 * (2|3) keypoint values + conf / id
_TXT_WIDTHS = {34: (2, 0), 35: (2, 1), 36: (2, 2), 51: (3, 0), 52: (3, 1), 53: (3, 2)}


def _read_txt(file, image_size, save_conf):
    width, height = image_size
    lines = []
    for number, text in enumerate(file.read_text(encoding="utf-8").splitlines(), start=1):
        if not text.strip():
            continue
        try:
            values = np.array(text.split(), dtype=np.float64)
        except ValueError:
            raise ValueError(
                f"{file}, line {number}: not a line of numbers: {text[:60]!r}"
            ) from None
        _check_finite(values, f"{file}, line {number}", "values")
        lines.append((number, values))
    widths = {values.size for _, values in lines}
    if len(widths) > 1:
        raise ValueError(f"{file}: lines have different numbers of values {sorted(widths)}.")
    if not lines:
        return
    n_extra_values = lines[0][1].size - 5
    if n_extra_values not in _TXT_WIDTHS:
        raise ValueError(
            f"{file}, line {lines[0][0]}: {lines[0][1].size} values fit no COCO-17 pose line "
            "('cls cx cy w h' then 17 keypoints as x y [visibility], then the confidence "
            "with save_conf and the track id when tracking)."
        )
    channels, n_tail = _TXT_WIDTHS[n_extra_values]
    has_conf, has_id = n_tail == 2, n_tail == 2
    if n_tail == 1:
        has_conf = _tail_is_confidence(file, [v[-1] for _, v in lines], save_conf)
        has_id = not has_conf
    elif save_conf is not None and bool(save_conf) != has_conf:
        raise ValueError(
            f"{file}: save_conf={save_conf} but the lines have {lines[0][1].size} values, "
            f"which means save_conf={has_conf}."
        )
    scale = np.array([width, height])
    for rank, (number, values) in enumerate(lines):
        cx, cy, w, h = values[1:5] * [width, height, width, height]
        box = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        cube = _keypoint_cube(values[5 : 5 + _K * channels], scale)
        tail = values[5 + _K * channels :]
        score = float(tail[0]) if has_conf else np.nan
        entry = f"line {number}"
        person = _track_id(float(tail[-1]), f"{file}, {entry}", "track id") if has_id else rank
        yield entry, person, has_id, score, box, cube


def _tail_is_confidence(file, tail, save_conf):
    if save_conf is not None:
        return bool(save_conf)
    tail = np.asarray(tail)
    whole = tail == np.round(tail)
    if ((tail >= 0) & (tail <= 1)).all() and not whole.all():
        return True
    if whole.all() and (tail >= 1).all() and (tail > 1).any():
        return False
    raise ValueError(
        f"{file}: the last value of each line may be the box confidence (save_conf=True) "
        "or a track id; pass save_conf=True or False (--save-conf / --no-save-conf)."
    )


def _literal(text, file, row, column):
    try:
        value = ast.literal_eval(text) if isinstance(text, str) else text
    except (ValueError, SyntaxError):
        value = None
    if not isinstance(value, dict):
        raise ValueError(
            f"{file}, row {row}: column {column!r} is not a dict as ultralytics writes "
            f"it; got {str(text)[:60]!r}."
        )
    return value


def _read_csv(file, image_size, save_conf):
    try:
        frame = pd.read_csv(file)
    except pd.errors.EmptyDataError:  # an image without detections
        return
    frame = frame.drop(columns=[c for c in frame.columns if str(c).startswith("Unnamed")])
    absent = [c for c in ("box", "keypoints") if c not in frame.columns]
    if absent and len(frame):
        raise ValueError(
            f"{file}: lacks the column(s) {absent}; expected ultralytics Results.to_csv() "
            "output of a pose model (name, class, confidence, box, keypoints)."
        )
    tracked = "track_id" in frame.columns
    for rank, row in enumerate(frame.itertuples(index=False)):
        record = row._asdict()
        box = _literal(record["box"], file, rank, "box")
        points = _literal(record["keypoints"], file, rank, "keypoints")
        try:
            xyxy = np.array([box[k] for k in ("x1", "y1", "x2", "y2")], dtype=np.float64)
            xs = np.asarray(points["x"], dtype=np.float64)
            ys = np.asarray(points["y"], dtype=np.float64)
            visible = points.get("visible")
            if visible is not None:
                visible = np.asarray(visible, dtype=np.float64)
        except KeyError as missing:
            raise ValueError(f"{file}, row {rank}: no {missing} in 'box' / 'keypoints'.") from None
        except (TypeError, ValueError):
            raise ValueError(
                f"{file}, row {rank}: 'box' and 'keypoints' must hold numbers; got "
                f"{record['box']!r:.60} and {record['keypoints']!r:.60}."
            ) from None
        columns = [xs, ys]
        if visible is not None:
            columns.append(visible)
        if any(c.shape != (_K,) for c in columns):
            raise ValueError(
                f"{file}, row {rank}: expected {_K} keypoints (COCO-17); got "
                f"{[c.size for c in columns]} values in x, y[, visible]."
            )
        scale = np.ones(2)
        if xyxy.max() <= 1 and np.nanmax(np.abs(np.r_[xs, ys])) <= 1:  # normalize=True
            if image_size is None:
                raise ValueError(
                    f"{file}: coordinates are normalized (to_csv(normalize=True)); pass "
                    "image_size=(width, height)."
                )
            scale = np.asarray(image_size)
        _check_finite(np.r_[xyxy, np.column_stack(columns).ravel()], f"{file}, row {rank}",
                      "'box' and 'keypoints'")  # fmt: skip
        cube = _keypoint_cube(np.column_stack(columns).ravel(), scale)
        xyxy = xyxy * np.tile(scale, 2)
        entry = f"row {rank}"
        person = _track_id(record["track_id"], f"{file}, {entry}", "track_id") if tracked else rank
        score = pd.to_numeric(record.get("confidence", np.nan), errors="coerce")
        if (
            record.get("confidence") is not None
            and np.isnan(score)
            and not pd.isna(record.get("confidence"))
        ):
            raise ValueError(
                f"{file}, {entry}: 'confidence' must be a number; got {record['confidence']!r:.60}."
            )
        yield entry, person, tracked, float(score), tuple(xyxy.tolist()), cube
