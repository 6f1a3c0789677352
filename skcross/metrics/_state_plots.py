"""Pictures of predicted states: a track's states over its frames, skeletons
coloured by state (over the frame image, or on a blank canvas), and a run's
summary. What ``skcross predict --plot`` draws.

Every figure is a :class:`matplotlib.figure.Figure` (no pyplot, no global
state), in the colours of :func:`~skcross.metrics.state_colors`; a pose with
no state, or not usable, is drawn white or grey.
"""

import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .._classes import CLASSES, trusted_states, usable_rows
from .._docstrings import fill_doc
from ..pose._input import flatten_pose_array, keypoint_xy
from ..pose._layouts import layout_columns
from ._tte_plots import _legend_outside, _new_axes, state_colors

__all__ = [
    "frame_image_path",
    "plot_skeleton",
    "plot_state_summary",
    "plot_track",
    "plot_track_states",
]

#: The colour of a pose without a state (not usable).
NO_STATE_COLOR = "0.6"
_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def _colors(states):
    known = [s for s in states if isinstance(s, str)]
    return state_colors([*CLASSES, *known])


def _cube(poses, resolved):
    """``poses`` (of the ``resolved`` layout) as ``(n, k, 2)`` coordinates,
    NaN where missing (the rule of :func:`~skcross.pose._input.keypoint_xy`)."""
    layout = resolved.layout
    if not hasattr(poses, "columns"):
        arr, k = np.atleast_2d(np.asarray(poses, dtype=np.float64)), layout.n_keypoints
        if arr.ndim == 2 and arr.shape[0] == k and arr.shape[1] in (2, 3):
            arr = arr[None]  # one pose (k, 2|3)
        cube = arr.ndim == 3 and arr.shape[1] == k and arr.shape[2] in (2, 3)
        if not (cube or (arr.ndim == 2 and arr.shape[1] in layout.widths())):
            raise ValueError(
                f"Expected poses of layout {layout.name!r} as (k, 2|3), (n, k, 2|3) or "
                f"(n, k*2|k*3) with k = {k}; got shape {np.shape(poses)}."
            )
        poses = flatten_pose_array(arr, layout)
    return keypoint_xy(poses, resolved)


@fill_doc
def plot_skeleton(poses, layout, *, states=None, image=None, ax=None, linewidth=2.0):
    """Draw poses as skeletons coloured by state.

    The limbs are the layout's :attr:`~skcross.KeypointLayout.edges`.

    Parameters
    ----------
    poses : DataFrame or array-like
        One pose ``(k, 2|3)``, several ``(n, k, 2|3)`` or ``(n, k*2|k*3)``,
        or a pose table (``<kp>_x``, ``<kp>_y``, ``<kp>_c`` columns) in
        pixels. Missing keypoints (NaN, confidence 0, or (0, 0) without a
        confidence) and their limbs are not drawn.
    layout : str or KeypointLayout
        Layout of the poses.
    states : sequence, optional
        One state per pose (``"C"``, ``"NC"``, ``"LONG"``, None for no
        state); default all grey.
    image : ndarray or str or Path, optional
        The frame to draw over: an image array, or a file (PNG, JPEG) read
        with :func:`matplotlib.image.imread`. Default: a blank canvas around
        the poses.
    %(ax)s
    linewidth : float, default=2.0
        Width of the limbs.

    Returns
    -------
    ax : matplotlib Axes
        The axes drawn on; image coordinates, y pointing down.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.metrics import plot_skeleton
    >>> pose = np.zeros((18, 2))  # COCO-18, every keypoint at (0, 0): missing
    >>> pose[[1, 2, 5, 8, 9, 10]] = [[50, 20], [40, 22], [60, 22], [45, 60], [44, 80], [44, 100]]
    >>> ax = plot_skeleton(pose, "coco18", states=["C"])
    >>> len(ax.lines) > 0, bool(ax.yaxis_inverted())
    (True, True)
    """
    resolved = layout_columns(layout)
    layout, xy = resolved.layout, _cube(poses, resolved)
    if states is None:
        states = [None] * len(xy)
    states = list(states)
    if len(states) != len(xy):
        raise ValueError(f"Got {len(states)} states for {len(xy)} poses.")
    ax = _new_axes(ax, (4, 6))
    colors = _colors(states)
    if image is not None:
        if not hasattr(image, "shape"):
            from matplotlib.image import imread

            image = imread(str(image))
        ax.imshow(image)
    for pose, state in zip(xy, states, strict=True):
        color = colors.get(state, NO_STATE_COLOR) if state is not None else NO_STATE_COLOR
        for a, b in layout.edge_indices():
            if not np.isnan(pose[[a, b]]).any():
                ax.plot(
                    pose[[a, b], 0],
                    pose[[a, b], 1],
                    color=color,
                    linewidth=linewidth,
                    solid_capstyle="round",
                )
        present = ~np.isnan(pose).any(axis=1)
        ax.plot(pose[present, 0], pose[present, 1], "o", color=color, markersize=3)
    if image is None:
        present = xy[~np.isnan(xy).any(axis=2)]
        if not _limit_to(ax, present, 0.15, 1.0) and not ax.yaxis_inverted():
            ax.invert_yaxis()
        ax.set_facecolor("white")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    return ax


def _strip(ax, frames, states, row, colors):
    """One row of cells, a cell per frame coloured by its state (white: no state)."""
    fill = [colors.get(s, NO_STATE_COLOR) if isinstance(s, str) else "white" for s in states]
    ax.bar(frames, 0.8, width=1.0, bottom=row - 0.4, align="center", linewidth=0, color=fill)


@fill_doc
def plot_track_states(result, *, labels=None, ax=None):
    """Plot one track's states over its frames: per pose, smoothed, and the labels.

    Above, each state's probability per pose (thin lines, dots; ``p_<state>``
    columns) and smoothed (thick lines; ``p_<state>_smoothed``, from
    ``skcross predict --smooth``); below, a strip per kind of answer with a
    cell per frame in the state's colour: the labels (when given), the
    per-pose states and the smoothed ones. A pose with no state, or not
    usable (``usable`` False: the model's answer is not to be trusted), leaves
    a white cell in the per-pose strip and a gap in its lines; the smoothed
    strip shows the track's belief, carried over such frames.

    Parameters
    ----------
    result : DataFrame
        The rows of one track from :func:`skcross.deploy` output (``skcross
        predict``): ``frame``, ``state``, ``p_*`` and optionally ``usable``,
        ``state_smoothed``, ``p_*_smoothed``.
    labels : str or array-like, optional
        The true states: a column of ``result``, or one per row.
    %(ax)s

    %(returns_ax)s

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import plot_track_states
    >>> track = pd.DataFrame({"frame": [0, 1, 2, 3], "state": ["NC", "NC", None, "C"],
    ...                       "p_C": [0.2, 0.3, None, 0.8], "p_NC": [0.7, 0.6, None, 0.1],
    ...                       "p_LONG": [0.1, 0.1, None, 0.1]})
    >>> ax = plot_track_states(track, labels=["NC", "NC", "C", "C"])
    >>> [t.get_text() for t in ax.get_yticklabels()]
    ['state', 'label', 'p = 0', 'p = 1']
    """
    missing = [c for c in ("frame", "state") if c not in result.columns]
    if missing:
        raise ValueError(f"The track's rows lack the columns {missing} (skcross predict output).")
    result = result.sort_values("frame", kind="stable")
    frames = result["frame"].to_numpy()
    if isinstance(labels, str):
        labels = result[labels].tolist()
    elif labels is not None:
        labels = list(labels)
        if len(labels) != len(result):
            raise ValueError(f"Got {len(labels)} labels for {len(result)} rows.")
    states = [
        str(p[2:]) for p in result.columns if p.startswith("p_") and not p.endswith("_smoothed")
    ]
    states = [c for c in CLASSES if c in states] + [c for c in states if c not in CLASSES]
    ax = _new_axes(ax, (8, 3.5))
    colors = _colors([*states, *result["state"].tolist(), *(labels or [])])
    trusted = usable_rows(result)
    rows = []
    if labels is not None:
        rows.append(("label", labels))
    rows.append(("state", trusted_states(result)))
    if "state_smoothed" in result.columns:
        rows.append(("smoothed", result["state_smoothed"].tolist()))
    rows = rows[::-1]  # the first on top
    for i, (_, values) in enumerate(rows):
        _strip(ax, frames, values, i, colors)
    # the probabilities above the strips, from len(rows) to len(rows) + 2
    base, height = len(rows) - 0.3, 2.0
    for state in states:
        color = colors.get(state, NO_STATE_COLOR)
        p = result[f"p_{state}"].to_numpy(dtype=float, na_value=np.nan)
        if trusted is not None:
            p = np.where(trusted, p, np.nan)
        ax.plot(
            frames, base + height * p, "o-", color=color, linewidth=0.8, markersize=2, alpha=0.7
        )
        smoothed = f"p_{state}_smoothed"
        if smoothed in result.columns:
            ps = result[smoothed].to_numpy(dtype=float, na_value=np.nan)
            ax.plot(frames, base + height * ps, "-", color=color, linewidth=2.2)
    ax.axhline(base, color="0.8", linewidth=0.6)
    ax.axhline(base + height, color="0.8", linewidth=0.6, linestyle=":")
    ax.set_yticks([*range(len(rows)), base, base + height])
    ax.set_yticklabels([name for name, _ in rows] + ["p = 0", "p = 1"])
    ax.set_ylim(-0.6, base + height + 0.2)
    if len(frames):
        ax.set_xlim(frames.min() - 0.5, frames.max() + 0.5)
    ax.set_xlabel("frame")
    handles = [Patch(color=colors[s], label=s) for s in states if s in colors]
    handles.append(Patch(facecolor="white", edgecolor="0.5", label="no state"))
    _legend_outside(ax, handles)
    return ax


def frame_image_path(folder, video, frame):
    """Return the image file of one frame of a video in a folder of frames.

    Looked for as ``folder/<video>/<n>.<png|jpg|jpeg>`` and then
    ``folder/<n>.<...>``, where the file's last number is the frame number
    (any zero padding and prefix: ``00012.png``, ``frame_12.jpg``). Each
    folder is listed once.

    Parameters
    ----------
    folder : str or Path
        The folder of frames.
    video : str
        The video's name (a subfolder of ``folder``, when it has one).
    frame : int
        The frame number.

    Returns
    -------
    Path or None
        The image, or None when there is none.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from skcross.metrics import frame_image_path
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> (folder / "video_0001").mkdir()
    >>> _ = (folder / "video_0001" / "00012.png").write_bytes(b"")
    >>> frame_image_path(folder, "video_0001", 12).name
    '00012.png'
    >>> frame_image_path(folder, "video_0001", 13) is None
    True
    """
    folder = Path(folder)
    for place in (folder / str(video), folder):
        index = _frame_index(place)
        if int(frame) in index:
            return index[int(frame)]
    return None


_INDEXES = {}


def _frame_index(place):
    """``{frame number: path}`` of the images in a folder (read once per folder)."""
    key = str(place.resolve()) if place.is_dir() else None
    if key is None:
        return {}
    if key not in _INDEXES:
        index = {}
        for path in sorted(place.iterdir()):
            numbers = re.findall(r"\d+", path.stem)
            if path.suffix.lower() in _IMAGE_SUFFIXES and numbers:
                index.setdefault(int(numbers[-1]), path)
        _INDEXES[key] = index
    return _INDEXES[key]


def plot_track(result, poses, *, layout, frames=None, labels=None, n_poses=6):
    """One track's figure: its states over the frames, and skeletons of some frames.

    The states panel is :func:`plot_track_states`; below it, ``n_poses``
    frames spread over the track, each pose drawn by :func:`plot_skeleton` in
    its state's colour (the smoothed state when there is one), over its
    frame image when ``frames`` is a folder holding it, on a blank canvas
    otherwise.

    Parameters
    ----------
    result : DataFrame
        One track's rows of ``skcross predict`` output.
    poses : DataFrame
        The same rows of the pose table the states were predicted from (its
        keypoint columns, in pixels).
    layout : str or KeypointLayout
        Layout of ``poses``.
    frames : str or Path, optional
        Folder of frame images (:func:`frame_image_path`).
    labels : str or array-like, optional
        The true states (see :func:`plot_track_states`).
    n_poses : int, default=6
        How many skeletons to draw.

    Returns
    -------
    figure : matplotlib Figure
        The states panel above, the skeletons below.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from skcross import keypoint_columns
    >>> from skcross.metrics import plot_track
    >>> pose = np.zeros((18, 2))
    >>> pose[[1, 2, 5, 8, 11]] = [[50, 20], [40, 22], [60, 22], [45, 60], [55, 60]]
    >>> poses = pd.DataFrame([pose.ravel()] * 2, columns=keypoint_columns("coco18"))
    >>> result = pd.DataFrame({"video": "v", "frame": [0, 1], "track": 0, "state": ["C", "NC"],
    ...                        "p_C": [0.9, 0.2], "p_NC": [0.1, 0.8], "p_LONG": [0.0, 0.0]})
    >>> figure = plot_track(result, poses, layout="coco18")
    >>> len(figure.axes)
    3
    """
    if len(result) != len(poses):
        raise ValueError(f"Got {len(poses)} poses for {len(result)} rows of states.")
    order = np.argsort(result["frame"].to_numpy(), kind="stable")
    result = result.iloc[order].reset_index(drop=True)
    poses = poses.iloc[order].reset_index(drop=True)
    shown = np.unique(
        np.linspace(0, len(result) - 1, min(n_poses, len(result))).round().astype(int)
    )
    figure = Figure(figsize=(max(8, 1.6 * len(shown)), 6.5), layout="constrained")
    grid = figure.add_gridspec(2, len(shown), height_ratios=[1, 1.6])
    plot_track_states(result, labels=labels, ax=figure.add_subplot(grid[0, :]))
    column = "state_smoothed" if "state_smoothed" in result.columns else "state"
    video = result["video"].iloc[0] if "video" in result.columns else ""
    resolved = layout_columns(layout)
    for j, i in enumerate(shown):
        ax = figure.add_subplot(grid[1, j])
        image = None
        if frames is not None:
            image = frame_image_path(frames, video, result["frame"].iloc[i])
        pose, state = poses.iloc[[i]], result[column].iloc[i]
        plot_skeleton(pose, resolved.layout, states=[state], image=image, ax=ax)
        if image is not None:
            _zoom(ax, pose, resolved)
        ax.set_title(
            f"frame {result['frame'].iloc[i]}: {state if isinstance(state, str) else 'no state'}",
            fontsize="small",
        )
    track = result["track"].iloc[0] if "track" in result.columns else ""
    figure.suptitle(f"{video} track {track}: {len(result)} poses".strip())
    return figure


def _limit_to(ax, points, share, least):
    """Set the limits around ``points`` (m, 2), y down, with a margin of ``share``
    times their extent (at least ``least``); False when there are no points."""
    if not len(points):
        return False
    low, high = points.min(axis=0), points.max(axis=0)
    margin = share * max(float((high - low).max()), least)
    ax.set_xlim(low[0] - margin, high[0] + margin)
    ax.set_ylim(high[1] + margin, low[1] - margin)
    return True


def _zoom(ax, pose, resolved):
    """Zoom a frame image in on the pose (with a margin), keeping the image's aspect."""
    xy = _cube(pose, resolved)[0]
    _limit_to(ax, xy[~np.isnan(xy).any(axis=1)], 0.4, 20.0)


@fill_doc
def plot_state_summary(results, *, ax=None, max_tracks=40):
    """A run's summary: each track's share of states, one bar per track.

    Parameters
    ----------
    results : DataFrame or list of DataFrame
        ``skcross predict`` output (``video``, ``track``, ``state`` and
        optionally ``usable`` (a pose not usable counts as no state) and
        ``state_smoothed``, which is shown when present).
    %(ax)s
    max_tracks : int, default=40
        Draw the longest tracks, at most this many (the title says how many
        of all).

    %(returns_ax)s

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import plot_state_summary
    >>> result = pd.DataFrame({"video": "v", "track": [0, 0, 1], "state": ["C", None, "NC"]})
    >>> ax = plot_state_summary(result)
    >>> len(ax.patches)  # 2 tracks x (C, NC, no state)
    6
    """
    import pandas as pd

    table = pd.concat(results, ignore_index=True) if isinstance(results, list) else results
    smoothed = "state_smoothed" in table.columns
    states = table["state_smoothed"].tolist() if smoothed else trusted_states(table)
    keys = table["video"].astype(str) + " / " + table["track"].astype(str)
    state = pd.Series([s if isinstance(s, str) else "no state" for s in states], index=table.index)
    counts = pd.crosstab(keys, state)
    order = counts.sum(axis=1).sort_values(ascending=False, kind="stable").index[:max_tracks]
    counts = counts.loc[order]
    shares = counts.div(counts.sum(axis=1), axis=0)
    colors = _colors(list(counts.columns))
    kinds = [c for c in CLASSES if c in shares.columns]
    kinds += [c for c in shares.columns if c not in kinds and c != "no state"]
    kinds += ["no state"] * ("no state" in shares.columns)
    ax = _new_axes(ax, (8, 1.0 + 0.28 * len(shares)))
    left = np.zeros(len(shares))
    for kind in kinds:
        color = NO_STATE_COLOR if kind == "no state" else colors.get(kind, NO_STATE_COLOR)
        values = shares[kind].to_numpy() if kind in shares.columns else np.zeros(len(shares))
        ax.barh(range(len(shares)), values, left=left, color=color, label=kind, height=0.8)
        left += values
    ax.set_yticks(range(len(shares)))
    ax.set_yticklabels(
        [f"{k} ({n})" for k, n in zip(shares.index, counts.sum(axis=1), strict=True)],
        fontsize="small",
    )
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel(f"share of the track's poses ({'smoothed ' if smoothed else ''}state)")
    n_all = keys.nunique()
    shown = f"{len(shares)} of {n_all} tracks" if n_all > len(shares) else f"{n_all} tracks"
    ax.set_title(f"{len(table):,} poses, {shown}")
    _legend_outside(ax)
    return ax
