"""Read MMPose's JSON predictions into a tidy pose table.

MMPose's demos (``topdown_demo_with_mmdet.py --save-predictions``,
``inferencer_demo.py --pred-out-dir``) write, per input, JSON of the form::

    {"meta_info": {...},                       # dataset_meta (optional)
     "instance_info": [                        # one entry per video frame
        {"frame_id": 1,
         "instances": [{"keypoints": [[x, y], ...],     # K pairs, pixels
                        "keypoint_scores": [s, ...],    # K scores
                        "bbox": [[x1, y1, x2, y2]],     # or a flat list
                        "bbox_score": 0.98}, ...]},
        ...]}

For a single image ``instance_info`` (or the whole file) is the list of
instances itself. 17 keypoints are COCO-17 (MMPose's ``coco`` models).
"""

import re
from pathlib import Path

import numpy as np

from ..pose._layouts import get_layout
from ._readers import _load_json, _table

__all__ = ["read_mmpose"]

_MMPOSE_LAYOUTS = {17: "coco17"}
BOX_COLUMNS = ["xtl", "ytl", "xbr", "ybr"]


def read_mmpose(path, *, video=None):
    """Read an MMPose predictions JSON (``--save-predictions`` output).

    Parameters
    ----------
    path : str or Path
        The predictions file.
    video : str, optional
        Video name for every row; default the file's stem (a trailing
        ``results_`` prefix, as MMPose names image predictions, is dropped).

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
        If the file does not exist.
    ValueError
        If the file is not JSON of the form above, or an entry's keypoints
        are not 17 pairs with 17 scores (the message names the file, the
        frame and the instance).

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
    if not path.is_file():
        raise FileNotFoundError(f"MMPose predictions not found: {path}")
    data = _load_json(path)
    frames_in = data.get("instance_info") if isinstance(data, dict) else data
    if not isinstance(frames_in, list):
        raise ValueError(
            f"{path}: expected MMPose predictions: an object with an 'instance_info' "
            "list, or a list of instances."
        )
    name = video or re.sub(r"^results_", "", path.stem)
    if frames_in and all(isinstance(f, dict) and "instances" in f for f in frames_in):
        per_frame = [
            (f.get("frame_id"), f["instances"], f"frame entry {i}") for i, f in enumerate(frames_in)
        ]
    else:  # one image: the list of its instances
        numbers = re.findall(r"\d+", path.stem)
        per_frame = [(int(numbers[-1]) if numbers else 0, frames_in, "the image")]
    layout = get_layout("coco17")
    k = layout.n_keypoints
    meta, rows, frames, tracked = [], [], [], None
    for frame, instances, where in per_frame:
        if not isinstance(frame, (int, np.integer)) or isinstance(frame, bool):
            raise ValueError(f"{path}: {where} has no integer 'frame_id' (got {frame!r}).")
        frames.append((name, int(frame)))
        if not isinstance(instances, list):
            raise ValueError(f"{path}: {where} (frame {frame}): 'instances' is not a list.")
        for rank, inst in enumerate(instances):
            entry = f"{where} (frame {frame}), instance {rank}"
            if not isinstance(inst, dict) or "keypoints" not in inst:
                raise ValueError(f"{path}: {entry} has no 'keypoints'.")
            xy = np.asarray(inst["keypoints"], dtype=np.float64)
            scores = np.asarray(inst.get("keypoint_scores", np.ones(len(xy))), dtype=np.float64)
            if xy.shape != (k, 2) or scores.shape != (k,):
                raise ValueError(
                    f"{path}: {entry}: expected {k} keypoints as [x, y] pairs with {k} "
                    f"keypoint_scores (COCO-17); got keypoints of shape {xy.shape} and "
                    f"{scores.size} scores."
                )
            has_track = inst.get("track_id") is not None
            if tracked is None:
                tracked = has_track
            elif tracked != has_track:
                raise ValueError(f"{path}: {entry}: some instances have a 'track_id', some not.")
            person = int(inst["track_id"]) if has_track else rank
            box = _box(inst.get("bbox"), path, entry)
            cube = np.column_stack([xy, scores])
            cube[scores <= 0, :2] = np.nan
            meta.append((name, int(frame), person, float(inst.get("bbox_score", np.nan)), *box))
            rows.append(cube.ravel())
    table = _table(meta, rows, layout, frames, ["video", "frame", "person", "score", *BOX_COLUMNS])
    table.attrs["person_is_track"] = bool(tracked)
    return table


def _box(bbox, path, entry):
    """``(x1, y1, x2, y2)`` from MMPose's ``[[x1, y1, x2, y2]]`` or flat list; NaN if absent."""
    if bbox is None:
        return (np.nan,) * 4
    box = np.asarray(bbox, dtype=np.float64).ravel()
    if box.size != 4:
        raise ValueError(f"{path}: {entry}: 'bbox' must hold x1, y1, x2, y2; got {bbox!r}.")
    return tuple(box.tolist())
