"""Read MMPose's JSON predictions into a tidy pose table.

The JSON MMPose's demos and ``MMPoseInferencer`` write is shown in docs/data.rst (the
documentation's *Data* page); 17 keypoints are COCO-17 (MMPose's ``coco`` models).
"""

import re
from pathlib import Path

import numpy as np

from ..pose._layouts import get_layout
from ..pose._rules import missing_mask
from ._readers import _check_finite, _frame_number, _load_json, _table, _track_id, _visible_files

__all__ = ["read_mmpose"]

_MMPOSE_LAYOUTS = {17: "coco17"}
BOX_COLUMNS = ["xtl", "ytl", "xbr", "ybr"]


def read_mmpose(path, *, video=None):
    """Read MMPose predictions: one JSON file, or a folder of them.

    A folder is what ``MMPoseInferencer(...)(images, pred_out_dir=...)``
    writes for a folder of images: one ``<image>.json`` per image (a list of
    instances), whose frame number is the last number of the file name;
    such files are one video named after their folder. A video's file (a
    list of ``frame_id`` entries, or ``instance_info``) is its own video,
    named after the file. Hidden files (names starting with ``.``) are
    skipped with a warning.

    Parameters
    ----------
    path : str or Path
        The predictions file, or a folder searched recursively for
        ``*.json``.
    video : str, optional
        Video name for every row; default the file's stem (a trailing
        ``results_`` prefix, as MMPose names image predictions, is dropped),
        or for per-image files in a folder, the folder's name.

    Returns
    -------
    DataFrame
        ``video``, ``frame`` (MMPose's ``frame_id``; 0 for a single image,
        else the last number of the file name), ``person`` (the instance's
        ``track_id`` when present, else its rank in the frame), ``score``
        (``bbox_score``), the box ``xtl, ytl, xbr, ybr`` (NaN when an
        instance has none), then COCO-17 ``<kp>_x, <kp>_y, <kp>_c`` columns
        in skcross's names (``l_shoulder`` ...), ``c`` being MMPose's
        ``keypoint_scores``. ``attrs["layout"]`` is ``"coco17"``,
        ``attrs["frames"]`` the ``(video, frame)`` pairs read and
        ``attrs["person_is_track"]`` whether ``person`` came from MMPose's
        tracker.

    Raises
    ------
    FileNotFoundError
        If the file or folder does not exist, or the folder holds no JSON.
    ValueError
        If a file is not JSON of MMPose's form (``docs/data.rst``), an entry's
        keypoints are not 17 pairs of finite numbers with 17 scores (the message
        names the file, the frame and the instance), a ``track_id`` is not an integer
        (1.7 and 1.2 would merge two people), one frame holds the same person
        twice, an image file in a folder has no frame number, or two files
        hold the same video and frame.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from skcross.datasets import read_mmpose
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "clip.json"
    >>> inst = {"keypoints": [[5.0, 6.0]] * 17, "keypoint_scores": [0.9] * 17,
    ...         "bbox": [[0.0, 0.0, 10.0, 20.0]], "bbox_score": 0.97}
    >>> _ = path.write_text(json.dumps(
    ...     {"instance_info": [{"frame_id": 3, "instances": [inst]}]}))
    >>> df = read_mmpose(path)
    >>> df[["video", "frame", "person", "score", "ybr", "l_hip_c"]].to_dict("records")
    [{'video': 'clip', 'frame': 3, 'person': 0, 'score': 0.97, 'ybr': 20.0, 'l_hip_c': 0.9}]
    """
    path = Path(path)
    if path.is_dir():
        files = _json_files(path)
        per_frame = []
        source = {}  # (video, frame) -> the file it came from
        for file in files:
            for frame, instances, where, name in _file_frames(file, video, in_folder=True):
                if (name, frame) in source and source[name, frame] != file:
                    raise ValueError(
                        f"{file} and {source[name, frame]} both hold {name} frame {frame}; "
                        "read one copy of each (pass a folder without the other)."
                    )
                source[name, frame] = file
                per_frame.append((frame, instances, f"{file}: {where}", name, file))
    elif path.is_file():
        per_frame = [
            (frame, instances, f"{path}: {where}", name, path)
            for frame, instances, where, name in _file_frames(path, video, in_folder=False)
        ]
    else:
        raise FileNotFoundError(f"MMPose predictions not found: {path}")
    layout = get_layout("coco17")
    k = layout.n_keypoints
    meta, rows, frames, tracked, sources = [], [], [], None, []
    for frame, instances, where, name, file in per_frame:
        if not isinstance(frame, (int, np.integer)) or isinstance(frame, bool):
            raise ValueError(f"{where} has no integer 'frame_id' (got {frame!r:.60}).")
        frame = _frame_number(frame, where)
        frames.append((name, frame))
        if not isinstance(instances, list):
            raise ValueError(f"{where} (frame {frame}): 'instances' is not a list.")
        for rank, inst in enumerate(instances):
            entry = f"{where} (frame {frame}), instance {rank}"
            if not isinstance(inst, dict) or "keypoints" not in inst:
                raise ValueError(f"{entry} has no 'keypoints'.")
            xy = _numbers(inst["keypoints"], entry, "keypoints")
            scores = _numbers(inst.get("keypoint_scores", np.ones(len(xy))), entry,
                              "keypoint_scores")  # fmt: skip
            if xy.shape != (k, 2) or scores.shape != (k,):
                raise ValueError(
                    f"{entry}: expected {k} keypoints as [x, y] pairs with {k} "
                    f"keypoint_scores (COCO-17); got keypoints of shape {xy.shape} and "
                    f"{scores.size} scores."
                )
            has_track = inst.get("track_id") is not None
            if tracked is None:
                tracked = has_track
            elif tracked != has_track:
                raise ValueError(f"{entry}: some instances have a 'track_id', some not.")
            person = _track_id(inst["track_id"], entry, "track_id") if has_track else rank
            box = _box(inst.get("bbox"), entry)
            score = _numbers(inst.get("bbox_score", np.nan), entry, "bbox_score")
            if score.shape != ():
                raise ValueError(
                    f"{entry}: 'bbox_score' must be a number; got {score.tolist()!r:.60}."
                )
            cube = np.column_stack([xy, scores])
            _check_finite(cube, entry, "'keypoints' and 'keypoint_scores'")
            cube[missing_mask(scores), :2] = np.nan
            meta.append((name, frame, person, float(score), *box))
            rows.append(cube.ravel())
            sources.append((file, f"frame {frame}, instance {rank}"))
    columns = ["video", "frame", "person", "score", *BOX_COLUMNS]
    table = _table(meta, rows, layout, frames, columns, sources=sources)
    table.attrs["person_is_track"] = bool(tracked)
    return table


def _json_files(folder):
    files, _ = _visible_files(folder, "*.json")
    if not files:
        raise FileNotFoundError(
            f"{folder}: no MMPose predictions (*.json) in the folder; expected one JSON per "
            "image (MMPoseInferencer's pred_out_dir) or per video."
        )
    return files


def _file_frames(path, video, *, in_folder):
    """``(frame, instances, where, video)`` for each frame entry of one predictions file."""
    data = _load_json(path)
    frames_in = data.get("instance_info") if isinstance(data, dict) else data
    if not isinstance(frames_in, list):
        raise ValueError(
            f"{path}: expected MMPose predictions: an object with an 'instance_info' "
            "list, or a list of instances."
        )
    stem = re.sub(r"^results_", "", path.stem)
    if frames_in and all(isinstance(f, dict) and "instances" in f for f in frames_in):
        name = video or stem
        return [
            (f.get("frame_id"), f["instances"], f"frame entry {i}", name)
            for i, f in enumerate(frames_in)
        ]
    # one image: the list of its instances; in a folder, one frame of the folder's video
    numbers = re.findall(r"\d+", path.stem)
    if in_folder and not numbers:
        raise ValueError(
            f"{path}: an image's predictions in a folder need a frame number in the file "
            "name (as MMPoseInferencer names them after the images, e.g. 000123.json)."
        )
    name = video or (path.parent.name if in_folder else stem)
    return [(int(numbers[-1]) if numbers else 0, frames_in, "the image", name)]


def _numbers(value, entry, key):
    """``value`` as a float array, or an error naming the entry and the key (an
    object or text where MMPose writes numbers)."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{entry}: {key!r} must hold numbers; got {value!r:.60}.") from None


def _box(bbox, entry):
    """``(x1, y1, x2, y2)`` from MMPose's ``[[x1, y1, x2, y2]]`` or flat list; NaN if absent."""
    if bbox is None:
        return (np.nan,) * 4
    box = _numbers(bbox, entry, "bbox").ravel()
    if box.size != 4:
        raise ValueError(f"{entry}: 'bbox' must hold x1, y1, x2, y2; got {bbox!r}.")
    return tuple(box.tolist())
