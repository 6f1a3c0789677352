"""JAAD 2.0 annotations joined with pose-estimator output, labelled C / NC / LONG.

JAAD's annotation files, their attributes and the label mappings ``"paper"`` and
``"cross"`` are described in docs/data.rst (the documentation's *Data* page).
"""

import warnings
import xml.etree.ElementTree as ET
from numbers import Integral, Real
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from ..pose._convert import convert_layout
from ..pose._input import keypoint_xy
from ..pose._layouts import (
    STABLE_KEYPOINTS,
    available_layouts,
    detect_layout,
    get_layout,
    keypoint_columns,
    layout_columns,
)
from ._filters import (
    FilterReport,
    label_counts,
    remove_low_confidence,
    remove_narrow_boxes,
    stable_confidences,
)
from ._formats import read_poses

__all__ = ["MAPPINGS", "load_jaad", "load_jaad_boxes"]

MAPPINGS = ("paper", "cross")
BOX_COLUMNS = ["xtl", "ytl", "xbr", "ybr"]
_BEHAVIOUR = ["action", "cross", "look", "reaction", "occlusion"]


def _video_name(video):
    if isinstance(video, Integral):
        return f"video_{int(video):04d}"
    return str(video)


def _video_names(videos):
    """``video_XXXX`` names of ``videos``; naming a video twice would double its boxes."""
    names, given = [], {}
    for video in videos:
        name = _video_name(video)
        if name in given:
            raise ValueError(
                f"videos names {name} twice ({given[name]!r} and {video!r}); list each video once."
            )
        given[name] = video
        names.append(name)
    return names


def _box_table(rows):
    """The parsed boxes as a typed table (also when there are none)."""
    columns = ["video", "ped_id", "frame", *BOX_COLUMNS, "outside", *_BEHAVIOUR]
    dtypes = {"video": str, "ped_id": str, "frame": np.int64, "outside": bool}
    dtypes.update({c: np.float64 for c in BOX_COLUMNS})
    return pd.DataFrame(rows, columns=columns).astype(dtypes)


def _parse_xml(path):
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"Malformed JAAD XML in {path}: {exc}") from None


def _read_boxes(path, video):
    """The boxes of ``pedestrian`` tracks in one annotation file."""
    rows, seen = [], set()
    for track in _parse_xml(path).iter("track"):
        if track.get("label") != "pedestrian":
            continue
        for box in track.iter("box"):
            attrs = {a.get("name"): (a.text or "") for a in box.iter("attribute")}
            if "id" not in attrs:
                raise ValueError(f"{path}: a pedestrian box at frame {box.get('frame')} has no id.")
            try:
                coords = [float(box.get(k)) for k in BOX_COLUMNS]
                frame = int(box.get("frame"))
            except (TypeError, ValueError):
                raise ValueError(
                    f"{path}: box of {attrs['id']} lacks a numeric frame/xtl/ytl/xbr/ybr."
                ) from None
            if (attrs["id"], frame) in seen:
                raise ValueError(
                    f"{path}: pedestrian {attrs['id']} has two boxes in frame {frame}; "
                    "one box per pedestrian and frame."
                )
            seen.add((attrs["id"], frame))
            rows.append(
                [video, attrs["id"], frame, *coords, box.get("outside", "0") == "1"]
                + [attrs.get(k) for k in _BEHAVIOUR]
            )
    return rows


def _read_motion_directions(path):
    root = _parse_xml(path)
    return {p.get("id"): p.get("motion_direction") for p in root.iter("pedestrian")}


def _map_labels(boxes, mapping):
    """Label per box (None when left out) and the reason a box is left out."""
    action, direction, cross = boxes.action, boxes.motion_direction, boxes.cross
    walking, standing = action == "walking", action == "standing"
    if mapping == "paper":
        label = np.select(
            [standing, walking & (direction == "LAT"), walking & (direction == "LONG")],
            ["NC", "C", "LONG"],
            None,
        )
    else:
        label = np.select(
            [cross == "crossing", walking & (direction == "LONG"), standing],
            ["C", "LONG", "NC"],
            None,
        )

    def shown(name, values, missing="missing"):
        return f"{name}=" + values.fillna(missing).astype(str)

    reason = shown("action", action)
    if mapping == "cross":
        reason = reason + ", " + shown("cross", cross)
    reason = (
        reason + ", " + shown("motion_direction", direction, "missing from the attributes file")
    )
    return label, reason


@validate_params(
    {
        "jaad_root": [str, Path],
        "mapping": [StrOptions(set(MAPPINGS))],
        "videos": ["array-like", None],
        "return_report": ["boolean"],
    },
    prefer_skip_nested_validation=True,
)
def load_jaad_boxes(jaad_root, *, mapping="paper", videos=None, return_report=False):
    """Labelled pedestrian boxes of JAAD 2.0, without poses.

    Parses ``annotations/video_XXXX.xml`` and
    ``annotations_attributes/video_XXXX_attributes.xml`` (see the documentation's
    *Data* page, ``docs/data.rst``, for the attribute values) and applies a label mapping.

    Parameters
    ----------
    jaad_root : str or Path
        The JAAD folder holding ``annotations/`` and ``annotations_attributes/``.
    mapping : {"paper", "cross"}, default="paper"
        How JAAD's attributes become C / NC / LONG (``docs/data.rst``).
    videos : list of str or int, optional
        Videos to read (``"video_0054"`` or ``54``); default every
        annotation file.
    return_report : bool, default=False
        Also return the :class:`FilterReport` (it is always in
        ``df.attrs["filter_report"]``).

    Returns
    -------
    boxes : DataFrame
        One row per kept box: ``video``, ``ped_id``, ``frame``, ``label``,
        ``xtl``, ``ytl``, ``xbr``, ``ybr``, ``action``, ``cross``, ``look``,
        ``reaction``, ``occlusion``, ``motion_direction``.
    report : FilterReport
        Only with ``return_report=True``.

    Raises
    ------
    FileNotFoundError
        If ``annotations/``, ``annotations_attributes/`` or a requested
        video's file is missing (the message names the path).
    ValueError
        If an XML file is malformed or gives a pedestrian two boxes in one
        frame (the message names the file), ``videos`` names a video twice
        (``54`` and ``"video_0054"``), or the mapping is unknown (it lists
        the choices).

    Notes
    -----
    No box at all (an empty ``annotations/``, ``videos=[]``, only bystanders)
    gives an empty table with the same columns and dtypes, and its report.
    """
    root = Path(jaad_root)
    ann_dir, attr_dir = root / "annotations", root / "annotations_attributes"
    for folder in (ann_dir, attr_dir):
        if not folder.is_dir():
            raise FileNotFoundError(f"JAAD folder not found: {folder}")
    if videos is None:
        names = sorted(p.stem for p in ann_dir.glob("video_*.xml"))
    else:
        names = _video_names(videos)
    rows, directions = [], {}
    for name in names:
        ann, attr = ann_dir / f"{name}.xml", attr_dir / f"{name}_attributes.xml"
        for path in (ann, attr):
            if not path.is_file():
                raise FileNotFoundError(f"JAAD annotation file not found: {path}")
        rows += _read_boxes(ann, name)
        directions.update({(name, k): v for k, v in _read_motion_directions(attr).items()})
    boxes = _box_table(rows)
    boxes["motion_direction"] = pd.Series(
        [directions.get(key) for key in zip(boxes.video, boxes.ped_id, strict=True)],
        index=boxes.index,
        dtype=object,
    )
    report = FilterReport("annotated pedestrian boxes", len(boxes))
    report.remove("outside the image (outside=1)", boxes.outside.sum())
    boxes = boxes[~boxes.outside].drop(columns="outside")
    label, reason = _map_labels(boxes, mapping)
    boxes.insert(3, "label", pd.array(label, dtype=object))
    left_out = boxes.label.isna()
    for why, count in reason[left_out].value_counts(sort=False).sort_index().items():
        report.remove(f"no label under mapping {mapping!r} ({why})", count)
    boxes = boxes[~left_out].reset_index(drop=True)
    report.labels = label_counts(boxes.label)
    boxes.attrs["filter_report"] = report
    return (boxes, report) if return_report else boxes


def _convert(poses, source, layout):
    """``convert_layout`` that also takes a table without detections."""
    if len(poses):
        return convert_layout(poses, source, layout)
    columns = keypoint_columns(layout, confidence=True)
    return pd.DataFrame(np.empty((0, len(columns))), columns=columns).assign(
        video=pd.Series(dtype=object), frame=pd.Series(dtype=np.int64)
    )


def _frame_numbers(frame):
    """The pose table's ``frame`` column as int64, or an error naming the bad rows."""
    if pd.api.types.is_integer_dtype(frame) and not frame.isna().any():
        return frame.astype(np.int64)
    values = pd.to_numeric(frame, errors="coerce")
    with np.errstate(invalid="ignore"):
        bad = values.isna() | (values % 1 != 0) | (values < 0)
    if bad.any():
        rows = np.flatnonzero(bad.to_numpy())
        raise ValueError(
            f"The pose table's 'frame' column must hold frame numbers (integers from 0); "
            f"{rows.size} row(s) do not, e.g. row {rows[0]} (from 0): {frame.iloc[rows[0]]!r}."
        )
    return values.astype(np.int64)


def _check_unique_detections(poses, layout):
    """Each detection once: a repeated one would be joined to two pedestrians."""
    keys = ["video", "frame", "person"] if "person" in poses.columns else []
    kp = [c for c in keypoint_columns(layout) if c in poses.columns]
    for key, what in ((keys, "(video, frame, person)"), (["video", "frame", *kp], "detection")):
        if not key:
            continue
        repeated = poses.duplicated(key, keep=False)
        if what == "detection":  # people with no keypoint at all are alike, not repeats
            repeated &= poses[kp].notna().any(axis=1)
        if repeated.any():
            group = poses.groupby(key, dropna=False, sort=False).ngroup().to_numpy()
            position = np.flatnonzero(repeated.to_numpy())[0]
            first, rows = poses.iloc[position], np.flatnonzero(group == group[position])
            raise ValueError(
                f"The pose table holds {int((repeated & poses.duplicated(key)).sum())} repeated "
                f"{what} row(s), e.g. rows {rows.tolist()[:2]} (from 0; {first['video']} frame "
                f"{first['frame']}); two copies of a run merged? Each detection must "
                "appear once, or it could be joined to two pedestrians."
            )


def _match(boxes, poses, layout, min_keypoints_in_box, margin):
    """Assign each box at most one pose of its frame, each pose at most one box.

    A pose is a candidate for a box when at least ``min_keypoints_in_box``
    of its 9 stable keypoints lie in the box widened by ``margin`` of its
    size on each side; candidates are taken greedily by that count, ties by
    the overlap (IoU) of the box with the stable keypoints' bounding box.
    """
    stable = keypoint_xy(poses, layout_columns(layout), STABLE_KEYPOINTS)
    pose_key = pd.DataFrame({"video": poses.video.to_numpy(), "frame": poses.frame.to_numpy(),
                             "pose_row": np.arange(len(poses))})  # fmt: skip
    box_key = pd.DataFrame({"video": boxes.video.to_numpy(), "frame": boxes.frame.to_numpy(),
                            "box_row": np.arange(len(boxes))})  # fmt: skip
    pairs = box_key.merge(pose_key, on=["video", "frame"])
    match = np.full(len(boxes), -1)
    if pairs.empty:
        return match
    b, p = pairs.box_row.to_numpy(), pairs.pose_row.to_numpy()
    x1, y1, x2, y2 = (boxes[c].to_numpy(dtype=float)[b] for c in BOX_COLUMNS)
    mx, my = margin * (x2 - x1), margin * (y2 - y1)
    pts = stable[p]
    with np.errstate(invalid="ignore"):
        inside = (
            (pts[:, :, 0] >= (x1 - mx)[:, None]) & (pts[:, :, 0] <= (x2 + mx)[:, None])
            & (pts[:, :, 1] >= (y1 - my)[:, None]) & (pts[:, :, 1] <= (y2 + my)[:, None])
        )  # fmt: skip
    n_in = inside.sum(axis=1)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        # a pose without any stable keypoint has no extent; its IoU is 0 below
        warnings.simplefilter("ignore", RuntimeWarning)
        px1, py1 = np.nanmin(pts[:, :, 0], axis=1), np.nanmin(pts[:, :, 1], axis=1)
        px2, py2 = np.nanmax(pts[:, :, 0], axis=1), np.nanmax(pts[:, :, 1], axis=1)
        iw = np.clip(np.minimum(x2, px2) - np.maximum(x1, px1), 0, None)
        ih = np.clip(np.minimum(y2, py2) - np.maximum(y1, py1), 0, None)
        union = (x2 - x1) * (y2 - y1) + (px2 - px1) * (py2 - py1) - iw * ih
        iou = np.nan_to_num(iw * ih / union)
    ok = n_in >= min_keypoints_in_box
    order = np.lexsort((-iou[ok], -n_in[ok]))
    used_pose = set()
    for box_row, pose_row in zip(b[ok][order], p[ok][order], strict=True):
        if match[box_row] < 0 and pose_row not in used_pose:
            match[box_row] = pose_row
            used_pose.add(pose_row)
    return match


@validate_params(
    {
        "jaad_root": [str, Path],
        "poses": [str, Path, pd.DataFrame],
        "mapping": [StrOptions(set(MAPPINGS))],
        "min_box_width": [Interval(Real, 0, None, closed="left"), None],
        "drop_occluded": [StrOptions({"full", "part"}), None],
        "min_mean_confidence": [Interval(Real, 0, 1, closed="both"), None],
        "min_keypoint_confidence": [Interval(Real, 0, 1, closed="both"), None],
        "layout": [StrOptions(set(available_layouts()))],
        "pose_layout": [StrOptions(set(available_layouts())), None],
        "videos": ["array-like", None],
        "min_keypoints_in_box": [Interval(Integral, 1, len(STABLE_KEYPOINTS), closed="both")],
        "box_margin": [Interval(Real, 0, None, closed="left")],
        "return_report": ["boolean"],
    },
    prefer_skip_nested_validation=True,
)
def load_jaad(
    jaad_root,
    poses,
    *,
    mapping="paper",
    min_box_width=60,
    drop_occluded="full",
    min_mean_confidence=0.6,
    min_keypoint_confidence=0.5,
    layout="coco18",
    pose_layout=None,
    videos=None,
    min_keypoints_in_box=5,
    box_margin=0.1,
    return_report=False,
):
    """JAAD pedestrian boxes joined with their poses, labelled C / NC / LONG.

    The steps, each counted in the report:

    1. :func:`load_jaad_boxes`: parse the annotations, drop boxes outside
       the image, apply the label ``mapping`` (``docs/data.rst``);
    2. drop boxes whose width is not greater than ``min_box_width`` pixels
       (the paper keeps boxes wider than 60 px), then boxes JAAD marks as
       hidden (``drop_occluded``: ``occlusion="full"`` by default; a fully
       occluded pedestrian's box holds at best the occluder's pose);
    3. join each box with the pose of its frame that belongs to it: at
       least ``min_keypoints_in_box`` of the pose's 9 stable keypoints lie
       in the box (widened by ``box_margin`` of its size), most such
       keypoints first, ties by overlap; one pose per box and one box per
       pose. Boxes of frames the pose estimator never processed and boxes
       with no pose are counted separately, never invented;
    4. drop poses whose 9 stable keypoints have a mean confidence below
       ``min_mean_confidence`` (0.6), then those with any stable keypoint
       below ``min_keypoint_confidence`` (0.5), as in the paper.

    The box-width and confidence filters are :func:`filter_poses`'s, which
    applies them to any pose table, counted the same way.

    Parameters
    ----------
    jaad_root : str or Path
        The JAAD folder with ``annotations/`` and ``annotations_attributes/``.
    poses : str, Path or DataFrame
        The pose estimator's output for the JAAD frames, in any format of
        :func:`read_poses` (read with it): a folder of OpenPose JSON, an
        AlphaPose results JSON (image ids such as
        ``"video_0054/00193.jpg"``), an MMPose predictions JSON or folder,
        ultralytics results, or a tidy pose table; or a table a reader
        returned (``video``, ``frame`` and keypoint columns). Video names
        like ``"video_0054"``, frame numbers as in JAAD, from 0. The same
        poses give the same table whichever format holds them.
    mapping : {"paper", "cross"}, default="paper"
        Label mapping (``docs/data.rst``).
    min_box_width : float or None, default=60
        Keep boxes wider than this (pixels); None keeps all.
    drop_occluded : {"full", "part"} or None, default="full"
        Drop boxes with ``occlusion="full"``; ``"part"`` also drops
        ``occlusion="part"``; None keeps all.
    min_mean_confidence : float or None, default=0.6
        Minimum mean confidence of the 9 stable keypoints; None skips.
    min_keypoint_confidence : float or None, default=0.5
        Minimum confidence of every stable keypoint; None skips.
    layout : {"coco18", "coco17", "body25", "halpe26"}, default="coco18"
        Layout of the returned keypoint columns (converted with
        :func:`skcross.convert_layout`; COCO-17 gets a mid-shoulder neck).
    pose_layout : str, optional
        Layout of ``poses``; default ``poses.attrs["layout"]`` or the
        largest layout whose columns are all present.
    videos : list of str or int, optional
        Restrict to these videos.
    min_keypoints_in_box : int, default=5
        Stable keypoints that must lie in a box for a pose to belong to it.
    box_margin : float, default=0.1
        Widening of the box, as a fraction of its width and height, for that
        test (ankles often stick out of JAAD boxes).
    return_report : bool, default=False
        Also return the :class:`FilterReport`.

    Returns
    -------
    data : DataFrame
        ``video``, ``ped_id``, ``frame``, ``label``, ``xtl``, ``ytl``,
        ``xbr``, ``ybr``, then ``keypoint_columns(layout, confidence=True)``;
        ``X = data[keypoint_columns(layout, confidence=True)]``,
        ``y = data.label``, ``groups = data.ped_id``.
        ``data.attrs["filter_report"]`` holds the report and
        ``data.attrs["pose_index"]`` the index label, in ``poses`` (or in
        :func:`read_openpose`'s table of the folder), of each row's pose, to
        join a row back to its detection (e.g. its ``person`` or ``track``).
    report : FilterReport
        Only with ``return_report=True``.

    Raises
    ------
    FileNotFoundError
        If a JAAD folder/file or the pose folder is missing (naming it).
    ValueError
        If an XML file is malformed, a pose file fits no layout, an option
        is unknown (listing the choices), the pose table's ``frame`` column
        holds something other than integer frame numbers (naming a row), or
        the pose table repeats a detection: a repeated ``(video, frame,
        person)`` or identical keypoints in one frame (two copies of a run
        merged), which could otherwise be joined to two pedestrians, or an
        infinite keypoint value (naming its rows).

    Notes
    -----
    When no box survives (or there is none), the result is an empty table
    with the usual columns and the report says where they went; callers for
    which that is an error (``skcross data jaad``, ``skcross compare
    --jaad``) raise with the report.
    """
    boxes, report = load_jaad_boxes(jaad_root, mapping=mapping, videos=videos, return_report=True)
    report.what = "annotated pedestrian boxes"
    if min_box_width is not None:
        boxes = boxes[remove_narrow_boxes(boxes, min_box_width, report)].reset_index(drop=True)
    if drop_occluded is not None:
        hidden = ["full"] if drop_occluded == "full" else ["part", "full"]
        occluded = boxes.occlusion.isin(hidden)
        report.remove(f"occlusion={'/'.join(hidden)}", occluded.sum())
        boxes = boxes[~occluded].reset_index(drop=True)

    if not isinstance(poses, pd.DataFrame):
        path = Path(poses)
        if not path.exists():
            raise FileNotFoundError(f"Pose output not found: {path}")
        poses = read_poses(path)
    missing = [c for c in ("video", "frame") if c not in poses.columns]
    if missing:
        raise ValueError(f"The pose table lacks the columns {missing}.")
    poses = poses.assign(frame=_frame_numbers(poses["frame"]))
    source = detect_layout(poses, pose_layout, confidence=True, parameter="pose_layout")
    _check_unique_detections(poses, source)
    layout = get_layout(layout)  # resolved once: the conversion, the columns, the attrs
    converted = _convert(poses, source, layout)
    kp_columns = keypoint_columns(layout, confidence=True)
    # the stable keypoints (with a neck) decide the join and the filters
    if "neck" in layout.keypoints:
        stable_view, stable_layout = converted, layout
    else:
        stable_view, stable_layout = _convert(poses, source, "coco18"), "coco18"

    processed = set(map(tuple, poses.attrs.get("frames", [])))
    processed |= set(zip(poses.video, poses.frame, strict=True))
    has_output = np.array(
        [(v, f) in processed for v, f in zip(boxes.video, boxes.frame, strict=True)], dtype=bool
    )
    # without the reader's list of frames (e.g. a table read back from CSV), a
    # processed frame in which nobody was detected looks unprocessed: say so
    unprocessed = "frame not processed by the pose estimator"
    if "frames" not in poses.attrs:
        unprocessed += " (or nobody detected: the pose table has no attrs['frames'])"
    report.remove(unprocessed, (~has_output).sum())
    boxes_videos = boxes.video.unique()
    boxes = boxes[has_output].reset_index(drop=True)

    match = _match(boxes, stable_view, stable_layout, min_keypoints_in_box, box_margin)
    report.remove("no pose in the box", (match < 0).sum())
    boxes, match = boxes[match >= 0].reset_index(drop=True), match[match >= 0]
    in_videos = int(poses.video.isin(set(boxes_videos)).sum())
    if in_videos > len(match):  # never silently: the people JAAD did not annotate
        report.notes.append(
            f"{in_videos - len(match)} of the {in_videos} pose detections in these videos "
            "lie in no box kept above: people not annotated as pedestrians, or in boxes "
            "removed; they are not in the table"
        )
    keypoints = converted[kp_columns].iloc[match].reset_index(drop=True)
    conf = stable_confidences(stable_view.iloc[match])
    keep = remove_low_confidence(conf, min_mean_confidence, min_keypoint_confidence, report)

    data = pd.concat(
        [boxes[["video", "ped_id", "frame", "label", *BOX_COLUMNS]], keypoints], axis=1
    )[keep].reset_index(drop=True)
    report.labels = label_counts(data.label)
    data.attrs = {
        "filter_report": report,
        "layout": layout.name,
        "pose_index": poses.index[match][keep],
    }
    return (data, report) if return_report else data
