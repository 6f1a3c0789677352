"""Link per-frame pose detections without pedestrian ids into tracks.

The linking is norfair's multi-object tracker (one :class:`norfair.Tracker`
per video, a constant-velocity Kalman filter per keypoint) with a
scale-free pose distance: the mean distance, over the keypoints found both in
the detection and in the track's last detection, between the detection's
keypoints and the track's predicted ones, divided by the detection's pose
height (the vertical extent of its keypoints). A detection and a track are
linked when that distance is below ``max_distance``, closest pairs first
(norfair's greedy matching); a detection linked to no track starts a new one.
"""

from numbers import Integral, Real

import numpy as np
import pandas as pd
from norfair import Detection, Tracker
from norfair.distances import Distance
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from ..pose._layouts import available_layouts, get_layout

__all__ = ["link_tracks"]

# below this pose height (pixels) distances are measured against 1 pixel
_MIN_POSE_HEIGHT = 1.0


class _PoseDistance(Distance):
    """Mean keypoint distance in pose heights, detections x tracks (norfair's ABC)."""

    def get_distances(self, objects, candidates):
        distances = np.full((len(candidates), len(objects)), np.inf)
        if not objects or not candidates:
            return distances
        points = np.stack([c.points for c in candidates])  # (n, K, 2)
        found = np.stack([c.scores > 0 for c in candidates])  # (n, K)
        height = np.array([c.data[1] for c in candidates])
        predicted = np.stack([o.estimate for o in objects])  # (m, K, 2)
        tracked = np.stack([o.last_detection.scores > 0 for o in objects])  # (m, K)
        gap = np.linalg.norm(points[:, None] - predicted[None], axis=-1)  # (n, m, K)
        shared = found[:, None] & tracked[None]
        count = shared.sum(axis=-1)
        total = np.where(shared, gap, 0.0).sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = total / count / height[:, None]
        distances[count > 0] = mean[count > 0]
        return distances


def _detect_layout(poses, layout):
    if layout is not None:
        return get_layout(layout)
    if "layout" in poses.attrs:
        return get_layout(poses.attrs["layout"])
    columns = set(poses.columns)
    fits = [
        get_layout(name)
        for name in available_layouts()
        if {f"{kp}_{axis}" for kp in get_layout(name).keypoints for axis in "xy"} <= columns
    ]
    if not fits:
        raise ValueError(
            "The pose table has the <keypoint>_x/_y columns of no known layout; pass "
            f"layout (one of {list(available_layouts())})."
        )
    return max(fits, key=lambda found: found.n_keypoints)


def _keypoints(poses, layout):
    """``(n, K, 2)`` coordinates and ``(n, K)`` found mask (finite, confidence > 0)."""
    missing = [
        f"{kp}_{axis}"
        for kp in layout.keypoints
        for axis in "xy"
        if f"{kp}_{axis}" not in poses.columns
    ]
    if missing:
        raise ValueError(
            f"The pose table lacks the {layout.name!r} keypoint columns {missing[:6]}"
            f"{' ...' if len(missing) > 6 else ''}."
        )
    xy = np.stack(
        [poses[[f"{kp}_x", f"{kp}_y"]].to_numpy(dtype=float) for kp in layout.keypoints], axis=1
    )
    found = np.isfinite(xy).all(axis=2)
    for k, kp in enumerate(layout.keypoints):
        if f"{kp}_c" in poses.columns:
            found[:, k] &= poses[f"{kp}_c"].to_numpy(dtype=float) > 0
    return np.where(found[..., None], xy, 0.0), found


def _frames(poses):
    frames = pd.to_numeric(poses["frame"], errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(frames) | (frames != np.round(frames))
    if bad.any():
        rows = np.flatnonzero(bad)[:5].tolist()
        raise ValueError(f"Column 'frame' must hold integer frame numbers; rows {rows} do not.")
    return frames.astype(np.int64)


def _link_video(points, found, frames, max_distance, max_gap):
    """Norfair track ids (per video, from 1) for one video's detections."""
    tracker = Tracker(
        # a placeholder: the pose distance replaces it below, since the
        # constructor takes only names or scalar callables (and the scalar path
        # configures the root logger through logging.warning)
        distance_function="euclidean",
        distance_threshold=max_distance,
        hit_counter_max=max_gap,
        initialization_delay=0,  # every detection gets an id at once
        pointwise_hit_counter_max=max_gap + 1,
    )
    tracker.distance_function = _PoseDistance()
    ids = np.zeros(len(frames), dtype=np.int64)
    order = np.argsort(frames, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(frames[order]) > 0])
    previous = None
    for block in np.split(order, starts[1:]):
        frame = frames[block[0]]
        if previous is not None:
            # frames without detections advance the tracks; past max_gap + 1
            # every track is dead and further empty frames change nothing
            for _ in range(min(frame - previous - 1, max_gap + 1)):
                tracker.update(None)
        previous = frame
        usable = [i for i in block if found[i].any()]
        detections = []
        for i in usable:
            y = points[i, found[i], 1]
            height = max(float(y.max() - y.min()), _MIN_POSE_HEIGHT)
            detections.append(Detection(points[i], scores=found[i].astype(float), data=(i, height)))
        tracker.update(detections or None)
        # each detection is the last detection of exactly one track (matched or new)
        linked = {o.last_detection.data[0]: o.id for o in tracker.tracked_objects}
        ids[usable] = [linked[i] for i in usable]
    return ids


@validate_params(
    {
        "poses": [pd.DataFrame],
        "layout": [StrOptions(set(available_layouts())), None],
        "max_distance": [Interval(Real, 0, None, closed="neither")],
        "max_gap": [Interval(Integral, 1, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def link_tracks(poses, *, layout=None, max_distance=0.3, max_gap=15):
    """Link pose detections into tracks, one pedestrian per track.

    For pose tables without pedestrian ids (OpenPose): each video's
    detections are linked frame by frame with norfair's tracker (module
    docs). Every row gets a track; no row is dropped or reordered.

    Parameters
    ----------
    poses : DataFrame
        A pose table as the readers give it (:func:`skcross.datasets.read_openpose`):
        ``video``, ``frame`` (integer frame numbers of the video; a missing
        number is a frame without detections) and ``<kp>_x``, ``<kp>_y``
        and optionally ``<kp>_c`` columns. A keypoint is used when its
        coordinates are finite and its confidence, if given, is above 0.
        Other columns are carried through.
    layout : str, optional
        Layout of the keypoint columns; default ``poses.attrs["layout"]``,
        else the largest layout whose columns are all present.
    max_distance : float, default=0.3
        Largest mean keypoint distance, in pose heights, between a detection
        and a track's predicted pose for the two to be linked.
    max_gap : int, default=15
        Most frames a track may go without a detection and still be
        continued. A track detected in ``n`` frames so far survives
        ``min(n, max_gap)`` missed frames (norfair's hit counter), so that
        one-off false detections die quickly.

    Returns
    -------
    DataFrame
        ``poses`` with an integer ``track`` column (replaced if present):
        numbered from 0 in order of first appearance (videos in the order
        they first appear, then frame, then row), unique across the table,
        so no track spans two videos. A detection without any usable
        keypoint gets a track of its own.

    Raises
    ------
    ValueError
        If ``video``, ``frame`` or keypoint columns are missing, or a frame
        number is not an integer (naming the rows).

    Examples
    --------
    Two pedestrians, 300 px apart, walking right for three frames:

    >>> import numpy as np, pandas as pd
    >>> from skcross import keypoint_columns
    >>> from skcross.tracking import link_tracks
    >>> rng = np.random.default_rng(0)
    >>> shape = rng.uniform(0, 200, size=(18, 2))
    >>> rows = [np.r_[frame, (shape + [x + 5 * frame, 0]).ravel()]
    ...         for frame in range(3) for x in (0, 300)]
    >>> poses = pd.DataFrame(rows, columns=["frame", *keypoint_columns("coco18")])
    >>> poses.insert(0, "video", "clip")
    >>> link_tracks(poses, layout="coco18")["track"].tolist()
    [0, 1, 0, 1, 0, 1]
    """
    missing = [c for c in ("video", "frame") if c not in poses.columns]
    if missing:
        raise ValueError(f"The pose table lacks the columns {missing}.")
    found_layout = _detect_layout(poses, layout)
    points, found = _keypoints(poses, found_layout)
    frames = _frames(poses)
    if poses["video"].isna().any():
        rows = np.flatnonzero(poses["video"].isna())[:5].tolist()
        raise ValueError(f"Column 'video' has missing values in rows {rows}.")
    videos = poses["video"].to_numpy()
    tracks = np.empty(len(poses), dtype=np.int64)
    next_track = 0
    for rows in pd.Series(np.arange(len(poses))).groupby(videos, sort=False).indices.values():
        ids = _link_video(points[rows], found[rows], frames[rows], max_distance, max_gap)
        # unusable detections (id 0) become singletons; then renumber by first appearance
        singles = ids == 0
        ids[singles] = -1 - np.arange(singles.sum())
        order = np.lexsort((rows, frames[rows]))
        _, first, inverse = np.unique(ids[order], return_index=True, return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first, kind="stable")] = np.arange(len(first))
        tracks[rows[order]] = next_track + rank[inverse]
        next_track += len(first)
    linked = poses.copy()
    linked["track"] = tracks
    return linked
