"""Link per-frame pose detections without pedestrian ids into tracks.

Each video's frames are taken in order, and each frame's detections are
assigned to the live tracks one to one (an optimal assignment, ``lap``'s
Jonker-Volgenant solver), by a scale-free pose distance: the mean
distance, over the keypoints found both in the detection and in the track's
last detection, between the detection's keypoints and the track's predicted
ones, divided by the detection's pose size (the longer side of its
keypoints' bounding box: the height of a standing pedestrian, the width of
a detection with only the shoulders). The prediction shifts the track's
last detection by the pose's velocity: the mean shift, per frame, of the
keypoints found in both of the track's last two detections (constant
velocity; zero for a track detected once).
One velocity for the whole pose, not one per keypoint: the limbs swing back
and forth within the gait while the pose as a whole moves on, and per
keypoint velocities lost more tracks than no prediction on synthetic scenes.
With ``constant_velocity=False`` a track is compared where it was last seen.
Pairs farther apart than ``max_distance`` are never linked (the gate), and a
track that missed frames takes a detection only within 0.7 of it: after a
gap, a detection near where a pedestrian was lost is as often another one
stepping out from behind (in JAAD's crowds a track lost behind others took
over the next pedestrian to appear there: 9 pedestrians of the sample, all
boxes joined, came out in 6 tracks' main parts, now 8; on the synthetic
scenes of ``benchmarks/eval_tracks.py`` the agreement stays 0.980 / 0.982
(0.983 before), with 16 tracks instead of 17 holding more than one
pedestrian). Among the rest, the assignment links
as many pairs as it can, then the closest. A
detection linked to no track starts a new one; a track without a detection
survives a number of missed frames (``max_gap``) and then ends.

The videos are independent and are linked side by side: each step takes
the next frame of every video, with the distances of all its detection x
track pairs in one numpy array and an assignment solved only for the videos
where a detection or a track has more than one pair within the gate.

A library tracker was not used: norfair, the pose-aware one, requires
``numpy<2`` (and its per-object Kalman updates in Python ran at a few
thousand detections per second).
"""

from numbers import Integral, Real

import numpy as np
import pandas as pd

from ..pose._input import read_keypoints
from ..pose._layouts import available_layouts, detect_layout, layout_columns
from ..pose._validation import int64_values

__all__ = ["NO_TRACK", "link_table", "link_tracks"]

#: The track of a detection without any usable keypoint: it belongs to no track.
NO_TRACK = -1

# below this pose size (pixels) distances are measured against 1 pixel
_MIN_POSE_SIZE = 1.0
# cost of a pair beyond the gate: more than any number of pairs within it
_GATED = 1e9
# the gate of a track that missed frames, as a share of max_distance (module docs)
_GAP_GATE = 0.7


def _pose_distances(points, found, size, predicted, tracked):
    """Mean distance of the shared keypoints in pose sizes, pair by pair.

    Detection ``i`` (``points[i]``, ``found[i]``, ``size[i]``) against track
    ``i`` (``predicted[i]``, ``tracked[i]``); ``inf`` where they share no keypoint.
    """
    diff = points - predicted  # (pairs, K, 2)
    gap = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2)
    shared = found & tracked
    count = shared.sum(axis=1)
    mean = (gap * shared).sum(axis=1) / (np.maximum(count, 1) * size)
    mean[count == 0] = np.inf
    return mean


def _pose_sizes(boxes):
    """Longer side of each detection's keypoint box (at least ``_MIN_POSE_SIZE``)."""
    sides = np.maximum(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1])
    return np.maximum(sides, _MIN_POSE_SIZE)


def _assignment(cost):
    """Rows and columns of a minimum-cost one-to-one assignment of a dense cost
    matrix (as many pairs as its smaller side), by ``lap``'s Jonker-Volgenant
    solver (scipy's ``linear_sum_assignment`` solves the same problem, but
    ``scipy.optimize`` takes most of a second to import)."""
    import lap

    _, row_to_col, _ = lap.lapjv(np.ascontiguousarray(cost, dtype=np.float64), extend_cost=True)
    rows = np.flatnonzero(row_to_col >= 0)
    return rows, row_to_col[rows].astype(np.int64)


def _segments(starts, lengths):
    """Indices ``starts[i] + arange(lengths[i])``, concatenated."""
    offsets = np.repeat(starts - np.cumsum(lengths) + lengths, lengths)
    return offsets + np.arange(lengths.sum())


def _link(points, found, boxes, frames, videos, max_distance, max_gap, constant_velocity):
    """Track ids (from 1, unique over all videos; 0 for detections without keypoints).

    The videos are independent, so they are linked side by side: step ``k``
    takes the ``k``-th frame with detections of every video at once, the
    distances of all its detection x live-track pairs in one array, and one
    assignment per video.
    """
    ids = np.zeros(len(frames), dtype=np.int64)
    usable = np.flatnonzero(found.any(axis=1))
    usable = usable[np.lexsort((usable, frames[usable], videos[usable]))]
    if not len(usable):
        return ids
    new_frame = np.r_[True, (np.diff(frames[usable]) != 0) | (np.diff(videos[usable]) != 0)]
    new_video = np.r_[True, np.diff(videos[usable]) != 0]
    frame_count = np.cumsum(new_frame)
    step = frame_count - np.maximum.accumulate(np.where(new_video, frame_count, 0))
    order = usable[np.argsort(step, kind="stable")]  # by step, then video, frame, row
    points, found, frames, videos = points[order], found[order], frames[order], videos[order]
    size = _pose_sizes(boxes[order])
    track = np.zeros(len(order), dtype=np.int64)  # of each ordered detection
    # the live tracks (those that may still continue), sorted by video: id,
    # video, keypoints and found mask of the last detection, velocity of the
    # pose as a whole (pixels per frame; 0 if unknown), last frame, detections
    live = np.zeros(0, dtype=np.int64)
    live_video = videos[:0]
    last, tracked = points[:0], found[:0]
    velocity = np.zeros((0, 2))
    last_frame, hits = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    n_tracks = 0
    bounds = np.flatnonzero(np.r_[True, np.diff(np.sort(step)) != 0, True])
    for begin, stop in zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True):
        step_videos, first = np.unique(videos[begin:stop], return_index=True)
        n_detections = np.diff(first, append=stop - begin)
        step_frames = frames[begin + first]
        # a video without a k-th frame is done; a track detected in h frames
        # survives min(h, max_gap) missed frames
        where = np.minimum(np.searchsorted(step_videos, live_video), len(step_videos) - 1)
        now = step_frames[where]
        alive = (step_videos[where] == live_video) & (
            now - last_frame - 1 <= np.minimum(hits, max_gap)
        )
        if not alive.all():
            live, live_video, now = live[alive], live_video[alive], now[alive]
            last, tracked, velocity = last[alive], tracked[alive], velocity[alive]
            last_frame, hits = last_frame[alive], hits[alive]
        unmatched = np.ones(stop - begin, dtype=bool)
        if len(live):
            steps = now - last_frame
            predicted = last
            if constant_velocity:
                predicted = last + (velocity * steps[:, None])[:, None]
            t_first = np.searchsorted(live_video, step_videos)
            n_live = np.searchsorted(live_video, step_videos, side="right") - t_first
            # every pair of a detection and a live track of its video, by video then detection
            per_detection = np.repeat(n_live, n_detections)
            pair_detection = np.repeat(np.arange(stop - begin), per_detection)
            pair_track = _segments(np.repeat(t_first, n_detections), per_detection)
            cost = _pose_distances(
                points[begin + pair_detection],
                found[begin + pair_detection],
                size[begin + pair_detection],
                predicted[pair_track],
                tracked[pair_track],
            )
            # a track that missed frames is continued within a tighter gate
            gate = np.where(steps > 1, _GAP_GATE * max_distance, max_distance)
            allowed = cost <= gate[pair_track]
            p_first = np.cumsum(n_detections * n_live) - n_detections * n_live
            # where each detection and each track has at most one allowed
            # pair, those pairs are the assignment; elsewhere solve it
            video_of_detection = np.repeat(np.arange(len(step_videos)), n_detections)
            per_row = np.bincount(pair_detection, weights=allowed, minlength=stop - begin)
            per_col = np.bincount(pair_track, weights=allowed, minlength=len(live))
            ambiguous = (
                np.bincount(video_of_detection, weights=per_row > 1, minlength=len(step_videos))
                + np.bincount(
                    np.repeat(np.arange(len(step_videos)), n_live),
                    weights=per_col > 1,
                    minlength=len(step_videos),
                )
            ) > 0
            direct = allowed & ~ambiguous[video_of_detection[pair_detection]]
            rows_found, cols_found = [pair_detection[direct]], [pair_track[direct]]
            for v in np.flatnonzero(ambiguous).tolist():
                n, m, p = int(n_detections[v]), int(n_live[v]), int(p_first[v])
                gate = allowed[p : p + n * m].reshape(n, m)
                # pairs beyond the gate cost more than any set of allowed pairs
                block = np.where(gate, cost[p : p + n * m].reshape(n, m), _GATED)
                rows, cols = _assignment(block)
                keep = gate[rows, cols]
                rows_found.append(first[v] + rows[keep])
                cols_found.append(t_first[v] + cols[keep])
            rows, cols = np.concatenate(rows_found), np.concatenate(cols_found)
            detections = begin + rows
            unmatched[rows] = False
            if constant_velocity:
                # the mean shift of the keypoints found in both: a pose's limbs
                # swing within the gait, the pose as a whole moves on
                both = found[detections] & tracked[cols]
                shift = (points[detections] - last[cols]) * both[..., None]
                count = np.maximum(both.sum(axis=1), 1) * steps[cols]
                velocity[cols] = shift.sum(axis=1) / count[:, None]
            track[detections] = live[cols]
            last[cols] = points[detections]
            tracked[cols] = found[detections]
            last_frame[cols] = frames[detections]
            hits[cols] += 1
        if unmatched.any():
            new = begin + np.flatnonzero(unmatched)
            new_tracks = np.arange(n_tracks, n_tracks + len(new))
            n_tracks += len(new)
            track[new] = new_tracks
            live_video = np.concatenate([live_video, videos[new]])
            by_video = np.argsort(live_video, kind="stable")
            live_video = live_video[by_video]
            live = np.concatenate([live, new_tracks])[by_video]
            last = np.concatenate([last, points[new]])[by_video]
            tracked = np.concatenate([tracked, found[new]])[by_video]
            velocity = np.concatenate([velocity, np.zeros((len(new), 2))])[by_video]
            last_frame = np.concatenate([last_frame, frames[new]])[by_video]
            hits = np.concatenate([hits, np.ones(len(new), dtype=np.int64)])[by_video]
    ids[order] = track + 1
    return ids


def _check_link_params(params):
    """scikit-learn's parameter validation of :func:`link_tracks`' arguments
    (imported only here: ``skcross predict`` links without scikit-learn)."""
    from sklearn.utils._param_validation import (
        Interval,
        StrOptions,
        validate_parameter_constraints,
    )

    constraints = {
        "poses": [pd.DataFrame],
        "layout": [StrOptions(set(available_layouts())), None],
        "max_distance": [Interval(Real, 0, None, closed="neither")],
        "max_gap": [Interval(Integral, 1, None, closed="left")],
        "constant_velocity": ["boolean"],
    }
    validate_parameter_constraints(constraints, params, caller_name="link_tracks")


def link_tracks(poses, *, layout=None, max_distance=0.3, max_gap=15, constant_velocity=True):
    """Link pose detections into tracks, one pedestrian per track.

    For pose tables without pedestrian ids (OpenPose): each video's
    detections are linked frame by frame, each frame's detections to the
    live tracks by an optimal one-to-one assignment (module docs). Every
    row gets a track; no row is dropped or reordered.

    Parameters
    ----------
    poses : DataFrame
        A pose table as the readers give it (:func:`skcross.datasets.read_openpose`):
        ``video``, ``frame`` (integer frame numbers of the video; a missing
        number is a frame without detections) and ``<kp>_x``, ``<kp>_y``
        and optionally ``<kp>_c`` columns. A keypoint is used when its
        coordinates are not NaN and its confidence, if given, is above 0 (the
        pipelines' rule); an infinite value is an error, as in the pipelines.
        Other columns are carried through.
    layout : str, optional
        Layout of the keypoint columns; default ``poses.attrs["layout"]``,
        else the largest layout whose columns are all present.
    max_distance : float, default=0.3
        Largest mean keypoint distance, in pose sizes (a standing
        pedestrian's height; module docs), between a detection
        and a track's predicted pose for the two to be linked; 0.7 of it
        for a track that missed the frames before.
    max_gap : int, default=15
        Most frames a track may go without a detection and still be
        continued. A track detected in ``n`` frames so far survives
        ``min(n, max_gap)`` missed frames, so that one-off false detections
        die quickly.
    constant_velocity : bool, default=True
        Predict a track's keypoints from the velocity between its last two
        detections; if False, a track is compared where it was last seen.

    Returns
    -------
    DataFrame
        ``poses`` with an integer ``track`` column (replaced if present):
        numbered from 0 within each video, in order of first appearance
        (frame, then row), as ``skcross predict`` numbers them, so a track is
        identified by ``(video, track)``. A detection without any usable
        keypoint belongs to no track: :data:`NO_TRACK` (-1).

    Raises
    ------
    ValueError
        If ``video``, ``frame`` or keypoint columns are missing, a frame
        number is not an integer or a keypoint value is infinite (naming the
        rows).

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
    params = dict(max_distance=max_distance, max_gap=max_gap, constant_velocity=constant_velocity)
    _check_link_params({"poses": poses, "layout": layout, **params})
    keypoints = read_keypoints(poses, layout_columns(detect_layout(poses, layout)))
    return poses.assign(track=link_table(poses, keypoints, **params))


def link_table(poses, keypoints, *, max_distance=0.3, max_gap=15, constant_velocity=True):
    """:func:`link_tracks`' numbers as an int64 array, for valid arguments (``skcross
    predict`` checks its own) and the table's keypoints read (``keypoints``, a
    ``TableKeypoints``): without scikit-learn's parameter validation or the table's copy."""
    missing = [c for c in ("video", "frame") if c not in poses.columns]
    if missing:
        raise ValueError(f"The pose table lacks the columns {missing}.")
    # pandas deep-copies attrs (e.g. a reader's list of frames) on every column access
    table = poses[["video", "frame"]]
    table.attrs = {}
    found = keypoints.present
    points = np.where(found[..., None], keypoints.xy, 0.0)
    # as integers end to end: through float64, frames beyond 2**53 would merge
    frames, bad = int64_values(table["frame"])
    if bad.any():
        rows = np.flatnonzero(bad)[:5].tolist()
        raise ValueError(
            f"Column 'frame' must hold integer frame numbers; rows {rows} do not (whole "
            f"numbers of at most {2**63 - 1})."
        )
    if table["video"].isna().any():
        rows = np.flatnonzero(table["video"].isna())[:5].tolist()
        raise ValueError(f"Column 'video' has missing values in rows {rows}.")
    videos = pd.factorize(table["video"], sort=False)[0]  # by first appearance
    ids = _link(points, found, keypoints.boxes(), frames, videos, max_distance, max_gap,
                constant_velocity)  # fmt: skip
    return _numbered_by_video(ids, frames, videos)


def _numbered_by_video(ids, frames, videos):
    """Track ids numbered from 0 within each video by first appearance (frame,
    then row); :data:`NO_TRACK` for the detections that no track holds (id 0)."""
    tracks = np.full(len(ids), NO_TRACK, dtype=np.int64)
    held = np.flatnonzero(ids > 0)
    if not len(held):
        return tracks
    order = held[np.lexsort((held, frames[held], videos[held]))]
    _, first, inverse = np.unique(ids[order], return_index=True, return_inverse=True)
    # the tracks in order of first appearance (by video, then frame, then row)
    by_first = np.argsort(first, kind="stable")
    track_video = videos[order[first[by_first]]]
    video_start = np.r_[0, np.flatnonzero(np.diff(track_video)) + 1]
    starts = np.repeat(video_start, np.diff(np.r_[video_start, len(first)]))
    local = np.empty(len(first), dtype=np.int64)
    local[by_first] = np.arange(len(first)) - starts
    tracks[order] = local[inverse]
    return tracks
