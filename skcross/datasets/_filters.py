"""The paper's pose filters (box width, mean and per-keypoint confidence), for any pose table.

:func:`load_jaad` applies them to the poses it joins with JAAD's boxes, and
:func:`filter_poses` to any pose table (the shared JAAD AlphaPose set, a
reader's table, a ``skcross data jaad`` output): one rule, counted the same
way in a :class:`FilterReport`.
"""

from numbers import Real

import numpy as np
import pandas as pd
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from .._classes import CLASSES
from ..pose._convert import convert_layout
from ..pose._layouts import (
    STABLE_KEYPOINTS,
    available_layouts,
    detect_layout,
    keypoint_column,
    keypoint_columns,
)

__all__ = ["FilterReport", "filter_poses"]

#: The box columns a pose table's box width is read from (``xbr - xtl``).
WIDTH_COLUMNS = ("xtl", "xbr")


class FilterReport:
    """How many items a chain of filters started with, removed and kept.

    Parameters
    ----------
    what : str
        What is counted, e.g. ``"annotated pedestrian boxes"``.
    total : int
        How many there were before the first filter.

    Attributes
    ----------
    steps : list of (str, int)
        Each filter's description and how many it removed, in order.
    labels : dict
        Label counts of what was kept (set by the loader).
    notes : list of str
        What else the loader left out that is not counted in ``total``,
        printed after the counts (e.g. pose detections in no box).

    Examples
    --------
    >>> from skcross.datasets import FilterReport
    >>> report = FilterReport("boxes", 10)
    >>> report.remove("box width <= 60 px", 3)
    >>> report.kept
    7
    >>> print(report)
    10 boxes
      - 3 removed: box width <= 60 px
      = 7 kept
    """

    def __init__(self, what, total):
        self.what = what
        self.total = int(total)
        self.steps = []
        self.labels = {}
        self.notes = []

    def remove(self, reason, count):
        """Record that the filter ``reason`` removed ``count`` items.

        Parameters
        ----------
        reason : str
            What the filter removes, e.g. ``"box width <= 60 px"``.
        count : int
            How many items it removed.
        """
        self.steps.append((reason, int(count)))

    @property
    def kept(self):
        """Items left after every filter."""
        return self.total - sum(n for _, n in self.steps)

    @property
    def removed(self):
        """``{reason: count}`` for every filter, in order."""
        return dict(self.steps)

    def to_frame(self):
        """Return the report as a DataFrame.

        Returns
        -------
        DataFrame
            One row per filter: ``step``, ``removed``, ``remaining``.
        """
        remaining = self.total - np.cumsum([n for _, n in self.steps], dtype=int)
        return pd.DataFrame(
            {
                "step": [reason for reason, _ in self.steps],
                "removed": [n for _, n in self.steps],
                "remaining": remaining,
            }
        )

    def __str__(self):
        lines = [f"{self.total} {self.what}"]
        lines += [f"  - {n} removed: {reason}" for reason, n in self.steps]
        kept = f"  = {self.kept} kept"
        if self.labels:
            kept += " (" + ", ".join(f"{k} {v}" for k, v in self.labels.items()) + ")"
        return "\n".join(lines + [kept] + [f"  ({note})" for note in self.notes])

    def __repr__(self):
        return f"<FilterReport: {self.kept} of {self.total} {self.what} kept>"


def remove_narrow_boxes(boxes, min_box_width, report):
    """Mask of the rows of ``boxes`` whose box is wider than ``min_box_width`` pixels.

    The paper keeps boxes wider than 60 px. The removed rows are counted in
    ``report``; a row without a box width (``xtl`` or ``xbr`` missing) is
    removed and counted apart, never kept unmeasured.
    """
    width = (boxes["xbr"] - boxes["xtl"]).to_numpy(dtype=float)
    unknown = np.isnan(width)
    with np.errstate(invalid="ignore"):
        narrow = ~unknown & (width <= min_box_width)
    report.remove(f"box width <= {min_box_width:g} px", narrow.sum())
    if unknown.any():
        report.remove("no box width (xtl or xbr missing)", unknown.sum())
    return ~(narrow | unknown)


def stable_confidences(view):
    """The confidences of the 9 stable keypoints of each row of ``view``, missing as 0.

    ``view`` is a table in a layout with a neck (COCO-18, BODY_25, Halpe-26;
    COCO-17 poses are converted to COCO-18 first, its neck the lower of the
    shoulders' confidences).
    """
    columns = [keypoint_column(kp, "c") for kp in STABLE_KEYPOINTS]
    return np.nan_to_num(view[columns].to_numpy(dtype=float))


def remove_low_confidence(conf, min_mean_confidence, min_keypoint_confidence, report):
    """Mask of the rows of ``conf`` (from :func:`stable_confidences`) that pass the
    paper's confidence filters, in order: the mean of the 9 stable keypoints'
    confidences at least ``min_mean_confidence``, then every one of them at
    least ``min_keypoint_confidence`` (None skips a filter). Each filter's
    removals are counted in ``report``, a row once, by the first filter it fails.
    """
    keep = np.ones(len(conf), dtype=bool)
    if min_mean_confidence is not None:
        low_mean = conf.mean(axis=1) < min_mean_confidence
        report.remove(
            f"mean confidence of the 9 stable keypoints < {min_mean_confidence:g}", low_mean.sum()
        )
        keep &= ~low_mean
    if min_keypoint_confidence is not None:
        low_kp = keep & (conf < min_keypoint_confidence).any(axis=1)
        report.remove(f"a stable keypoint's confidence < {min_keypoint_confidence:g}", low_kp.sum())
        keep &= ~low_kp
    return keep


def _stable_view(poses, spec):
    """``poses`` (of layout ``spec``) in a layout with a neck, for :func:`stable_confidences`."""
    if "neck" in spec.keypoints:
        return poses
    # the confidences it has; filter_poses names the stable ones it lacks
    columns = [c for c in keypoint_columns(spec, confidence=True) if c in poses]
    if not len(poses):
        return pd.DataFrame(columns=keypoint_columns("coco18", confidence=True), dtype=float)
    return convert_layout(poses[columns], spec, "coco18")


@validate_params(
    {
        "poses": [pd.DataFrame],
        "layout": [StrOptions(set(available_layouts())), None],
        "min_box_width": [Interval(Real, 0, None, closed="left"), None],
        "min_mean_confidence": [Interval(Real, 0, 1, closed="both"), None],
        "min_keypoint_confidence": [Interval(Real, 0, 1, closed="both"), None],
        "return_report": ["boolean"],
    },
    prefer_skip_nested_validation=True,
)
def filter_poses(
    poses,
    *,
    layout=None,
    min_box_width=60,
    min_mean_confidence=0.6,
    min_keypoint_confidence=0.5,
    return_report=False,
):
    """The rows of a pose table that pass the paper's JAAD filters, each filter counted.

    The filters of :func:`load_jaad`, in its order and counted as it counts
    them, for any pose table (e.g. the JAAD AlphaPose set, a reader's table,
    a ``skcross data jaad`` output):

    1. the box (``xtl``, ``xbr`` columns) wider than ``min_box_width``
       pixels (the paper keeps boxes wider than 60 px); a row without a box
       width is removed and counted apart;
    2. the mean confidence of the 9 stable keypoints at least
       ``min_mean_confidence`` (0.6), then
    3. every stable keypoint's confidence at least
       ``min_keypoint_confidence`` (0.5), as in the paper.

    A missing confidence counts as 0. COCO-17 poses' neck is the lower of
    the shoulders' confidences (:func:`skcross.convert_layout`).

    Parameters
    ----------
    poses : DataFrame
        A pose table: ``<kp>_x, <kp>_y, <kp>_c`` columns of one layout and,
        for the box filter, ``xtl`` and ``xbr`` (pixels).
    layout : str, optional
        Layout of ``poses``; default ``poses.attrs["layout"]`` or the largest
        layout whose columns (with confidences) are all present.
    min_box_width : float or None, default=60
        Keep boxes wider than this (pixels); None skips the filter (and
        needs no box columns).
    min_mean_confidence : float or None, default=0.6
        Minimum mean confidence of the 9 stable keypoints; None skips.
    min_keypoint_confidence : float or None, default=0.5
        Minimum confidence of every stable keypoint; None skips.
    return_report : bool, default=False
        Also return the :class:`FilterReport` (it is always in
        ``kept.attrs["filter_report"]``).

    Returns
    -------
    kept : DataFrame
        The rows of ``poses`` that pass, with their index and every column;
        ``attrs`` as ``poses``'s plus ``"filter_report"``. Its ``labels`` are
        the counts of a ``label`` column, when there is one.
    report : FilterReport
        Only with ``return_report=True``.

    Raises
    ------
    ValueError
        If the box filter is on and ``xtl`` / ``xbr`` are missing, or a
        confidence filter is on and the stable keypoints' ``_c`` columns are
        missing (naming them), or the table has the columns of no layout.

    See Also
    --------
    load_jaad : JAAD's boxes joined with poses, through the same filters.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.datasets import filter_poses
    >>> from skcross import keypoint_columns
    >>> columns = keypoint_columns("coco18", confidence=True)
    >>> poses = pd.DataFrame([[100.0] * len(columns)] * 3, columns=columns)
    >>> poses[[c for c in columns if c.endswith("_c")]] = 0.9
    >>> poses.loc[1, "neck_c"] = 0.3  # mean still >= 0.6, one keypoint < 0.5
    >>> poses["xtl"], poses["xbr"] = 0.0, [80.0, 80.0, 50.0]
    >>> kept = filter_poses(poses)
    >>> kept.index.tolist()
    [0]
    >>> print(kept.attrs["filter_report"])
    3 poses
      - 1 removed: box width <= 60 px
      - 0 removed: mean confidence of the 9 stable keypoints < 0.6
      - 1 removed: a stable keypoint's confidence < 0.5
      = 1 kept
    """
    report = FilterReport("poses", len(poses))
    keep = np.ones(len(poses), dtype=bool)
    if min_box_width is not None:
        absent = [c for c in WIDTH_COLUMNS if c not in poses]
        if absent:
            raise ValueError(
                f"The pose table lacks the box columns {absent} that the box-width filter "
                "reads (xbr - xtl, pixels); add them or pass min_box_width=None."
            )
        keep &= remove_narrow_boxes(poses, min_box_width, report)
    if min_mean_confidence is not None or min_keypoint_confidence is not None:
        spec = detect_layout(poses, layout, parameter="layout")
        view = _stable_view(poses[keep], spec)
        absent = [keypoint_column(kp, "c") for kp in STABLE_KEYPOINTS]
        absent = [c for c in absent if c not in view]
        if absent:
            raise ValueError(
                f"The pose table lacks the confidence columns {absent} that the confidence "
                "filters read; pass min_mean_confidence=None, min_keypoint_confidence=None "
                "for poses without confidences."
            )
        passed = remove_low_confidence(
            stable_confidences(view), min_mean_confidence, min_keypoint_confidence, report
        )
        keep[np.flatnonzero(keep)[~passed]] = False
    kept = poses[keep]
    if "label" in kept:
        report.labels = label_counts(kept["label"])
    kept.attrs = {**poses.attrs, "filter_report": report}
    return (kept, report) if return_report else kept


def label_counts(labels):
    """``{class: count}`` of ``labels`` for every crossing state, in :data:`CLASSES` order."""
    counts = pd.Series(labels).value_counts()
    return {k: int(counts.get(k, 0)) for k in CLASSES}
