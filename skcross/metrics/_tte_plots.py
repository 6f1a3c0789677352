"""Figures of the TTE test: the RF histogram (paper Fig. 7) and the
per-sequence strip of ground truth vs prediction (paper Fig. 6)."""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle

from .._docstrings import fill_doc
from ..pose._layouts import STABLE_KEYPOINTS, keypoint_columns
from ..pose._normalization import normalize_poses
from ..pose._selection import StablePoseSelector

__all__ = ["plot_rf_histogram", "plot_tte_sequence", "state_colors"]

# the paper's colours: green for C, red for NC; LONG gets blue
_PAPER_COLORS = {"C": "#2ca02c", "NC": "#d62728", "LONG": "#1f77b4"}
_OTHER_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")

# limbs between the 9 stable keypoints, by index into STABLE_KEYPOINTS
_LIMBS = tuple(
    (STABLE_KEYPOINTS.index(a), STABLE_KEYPOINTS.index(b))
    for a, b in [
        ("neck", "r_shoulder"),
        ("neck", "l_shoulder"),
        ("neck", "r_hip"),
        ("neck", "l_hip"),
        ("r_hip", "l_hip"),
        ("r_hip", "r_knee"),
        ("r_knee", "r_ankle"),
        ("l_hip", "l_knee"),
        ("l_knee", "l_ankle"),
    ]
)


def state_colors(states):
    """Colour per state: the paper's green C and red NC, blue LONG, then others.

    Parameters
    ----------
    states : iterable
        State labels.

    Returns
    -------
    colors : dict
        State -> matplotlib colour.

    Examples
    --------
    >>> from skcross.metrics import state_colors
    >>> state_colors(["NC", "C", "LONG"])["C"]
    '#2ca02c'
    """
    others = iter(_OTHER_COLORS * (len(set(states)) // len(_OTHER_COLORS) + 1))
    colors = {}
    for state in sorted(set(states), key=str):
        colors[state] = _PAPER_COLORS.get(str(state)) or next(others)
    return colors


def _new_axes(ax, figsize):
    if ax is None:
        ax = Figure(figsize=figsize, layout="constrained").subplots()
    return ax


def _legend_outside(ax, handles=None, fontsize="small"):
    """The legend right of the axes, without a frame."""
    kwargs = {} if handles is None else {"handles": handles}
    ax.legend(
        loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False, fontsize=fontsize, **kwargs
    )


@fill_doc
def plot_rf_histogram(report, *, ax=None):
    """Histogram of response frames, like the paper's Fig. 7.

    One bar per RF value (frames from the TTEF), CEs within the window in
    blue, late ones (RF > ``after``) in orange; the top axis gives CRT in
    seconds. Sequences without a response are counted in the title.

    Parameters
    ----------
    report : TTEReport
        Result of :func:`tte_report`.
    %(ax)s

    %(returns_ax)s

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import tte_report, plot_rf_histogram
    >>> frames = pd.DataFrame({
    ...     "ped_id": 1, "frame": range(40),
    ...     "label": ["NC"] * 10 + ["C"] * 30,
    ...     "pred": ["NC"] * 13 + ["C"] * 27,
    ... })
    >>> report = tte_report(None, frames, predictions="pred")
    >>> ax = plot_rf_histogram(report)
    >>> ax.get_title()
    'TTE test: 1 sequences, 1 CE within 15 frames, 0 late, 0 without response'
    """
    p, s = report.params, report.summary()
    ax = _new_axes(ax, (7, 3.6))
    t = report.transitions
    rf = t.loc[t["evaluated"], "rf"].dropna().to_numpy(dtype=int)
    lo = -p["before"]
    hi = max(p["after"], int(rf.max()) if rf.size else p["after"])
    values = np.arange(lo, hi + 1)
    counts = np.array([(rf == v).sum() for v in values])
    late = values > p["after"]
    within_label, late_label = f"CE, RF ≤ {p['after']}", f"late CE, RF > {p['after']}"
    ax.bar(values[~late], counts[~late], width=0.8, color="#1f77b4", label=within_label)
    if late.any():
        ax.bar(values[late], counts[late], width=0.8, color="#ff7f0e", label=late_label)
    ax.axvline(-0.5, color="k", linestyle="--", linewidth=1)
    ax.text(-0.4, 1.0, " TTEF", transform=ax.get_xaxis_transform(), va="top", fontsize=8)
    ax.axvspan(p["after"] + 0.5, hi + 0.5, color="0.92", zorder=0)
    ax.set_xlim(lo - 0.5, hi + 0.5)
    ax.set_xlabel("response frame RF (frames from the TTEF)")
    ax.set_ylabel("sequences")
    ax.yaxis.get_major_locator().set_params(integer=True)
    fps = p["fps"]
    top = ax.secondary_xaxis("top", functions=(lambda f: f / fps, lambda c: c * fps))
    top.set_xlabel("CRT (s)")
    ax.set_title(
        f"TTE test: {s['n_sequences']} sequences, {s['n_within']} CE within {p['after']} "
        f"frames, {s['n_late']} late, {s['n_no_response']} without response",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper right")
    return ax


def _default_transition(report):
    """The first transition answered before its TTEF but after the window's
    first frame (like the paper's Fig. 6), else the first evaluated one."""
    t = report.transitions
    evaluated = t.index[t["evaluated"]]
    if not len(evaluated):
        raise ValueError("The report has no evaluated transition to plot.")
    rf = t["rf"].astype("Float64")
    early = t.index[((rf < 0) & (rf > -report.params["before"])).fillna(False).astype(bool)]
    return early[0] if len(early) else evaluated[0]


def _stable_poses(window, layout):
    """Normalized 9-keypoint poses of the window rows, or None without poses."""
    for confidence in (True, False):
        columns = keypoint_columns(layout, confidence=confidence)
        if set(columns) <= set(window.columns):
            X = window[columns]
            stable = StablePoseSelector(layout=layout).fit_transform(X)
            return normalize_poses(stable)[0].reshape(len(window), -1, 2)
    return None


def _draw_poses(ax, poses, bottom, height):
    """One stick figure per frame, in an inset with a true aspect ratio."""
    for i, pose in enumerate(poses):
        inset = ax.inset_axes([i - 0.45, bottom, 0.9, height], transform=ax.transData)
        x, y = pose[:, 0], -pose[:, 1]  # image y points down
        # a stride may reach past the cell: draw it unclipped
        for a, b in _LIMBS:
            inset.plot([x[a], x[b]], [y[a], y[b]], color="0.25", linewidth=1, clip_on=False)
        inset.plot(x, y, "o", color="0.25", markersize=1.5, clip_on=False)
        inset.set_ylim(-1.05, 0.1)
        inset.set_xlim(-0.3, 0.3)
        inset.set_aspect("equal", adjustable="box")  # same scale in every frame
        inset.set_axis_off()


@fill_doc
def plot_tte_sequence(report, transition=None, *, show_poses="auto", ax=None):
    """Plot ground truth vs prediction per frame around a transition, like Fig. 6.

    The top bar row is the ground truth, the bottom one the prediction, one
    cell per frame from offset ``-before``; the TTEF column is outlined and
    the confident estimation (the ``min_correct`` predictions from the RF)
    is bracketed. The strip covers the 20-frame window, longer when a late
    response needs it. With pose columns in the frames, each frame's
    normalized 9-keypoint stick figure is drawn above its cells.

    Parameters
    ----------
    report : TTEReport
        Result of :func:`tte_report`.
    transition : int, default=None
        Row label in ``report.transitions`` of an evaluated transition;
        default the first one answered before its TTEF yet after offset
        ``-before`` (as in the paper's figure), else the first evaluated one.
    show_poses : bool or "auto", default="auto"
        Draw stick figures; "auto" draws them when the frames have the
        ``report.params["layout"]`` keypoint columns.
    %(ax)s

    %(returns_ax)s

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import tte_report, plot_tte_sequence
    >>> frames = pd.DataFrame({
    ...     "ped_id": 1, "frame": range(40),
    ...     "label": ["NC"] * 10 + ["C"] * 30,
    ...     "pred": ["NC"] * 13 + ["C"] * 27,
    ... })
    >>> report = tte_report(None, frames, predictions="pred")
    >>> ax = plot_tte_sequence(report)
    >>> ax.figure is not None
    True
    """
    p = report.params
    if transition is None:
        transition = _default_transition(report)
    row = report.transition(transition)
    if not row["evaluated"]:
        raise ValueError(
            f"Transition {transition!r} was skipped by the TTE test ({row['skip_reason']}); "
            "choose an evaluated one."
        )
    window = report.window(transition)
    rf = None if pd.isna(row["rf"]) else int(row["rf"])
    last = p["after"] - 1 if rf is None else max(p["after"] - 1, rf + p["min_correct"] - 1)
    window = window[window["offset"] <= last]
    offsets = window["offset"].to_numpy()
    truth = window[p["label"]].to_numpy()
    predicted = window["predicted"].to_numpy()
    colors = state_colors([*truth, *predicted])

    if show_poses not in (True, False, "auto"):
        raise ValueError(f"show_poses must be True, False or 'auto'; got {show_poses!r}.")
    poses = _stable_poses(window, p["layout"]) if show_poses else None
    if poses is None and show_poses is True:
        raise ValueError(
            f"show_poses=True but the frames lack the {p['layout']!r} keypoint columns."
        )
    ax = _new_axes(ax, (max(6.0, 0.45 * len(window)), 3.2 if poses is not None else 2.0))
    for i, (gt, pr) in enumerate(zip(truth, predicted, strict=True)):
        ax.add_patch(Rectangle((i - 0.45, 1.05), 0.9, 0.8, color=colors[gt]))
        ax.add_patch(Rectangle((i - 0.45, 0.05), 0.9, 0.8, color=colors[pr]))
    top = 1.9
    if poses is not None:
        _draw_poses(ax, poses, bottom=2.0, height=1.6)
        top = 3.7
    ttef = int(np.flatnonzero(offsets == 0)[0])
    ax.add_patch(Rectangle((ttef - 0.5, 0.0), 1.0, top, fill=False, edgecolor="k", linewidth=2))
    if rf is not None:
        start = int(np.flatnonzero(offsets == rf)[0])
        end = start + p["min_correct"] - 1
        ax.plot([start - 0.4, end + 0.4], [-0.12, -0.12], color="k", linewidth=2)
        ax.text(
            (start + end) / 2,
            -0.2,
            f"CE: RF = {rf} (CRT {rf / p['fps']:.2f} s)",
            ha="center",
            va="top",
            fontsize=8,
        )
        response = f"RF = {rf}"
    else:
        response = "no response"
    ax.set_xlim(-0.6, len(window) - 0.4)
    ax.set_ylim(-0.75, top + 0.05)
    ax.set_xticks(range(len(window)), [str(o) for o in offsets], fontsize=7)
    ax.set_yticks([0.45, 1.45], ["prediction", "ground truth"], fontsize=8)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    who = ", ".join(f"{c}={row[c]}" for c in p["by"])
    ax.set_title(
        f"{who}: {row['from_state']} → {row['to_state']} at frame {row['ttef']} (offset 0), "
        f"{response}",
        fontsize=9,
    )
    ax.set_xlabel("frame offset from the TTEF", fontsize=8)
    _legend_outside(ax, [Patch(color=c, label=str(s)) for s, c in colors.items()], fontsize=7)
    return ax
