"""The paper's Time-To-Event (TTE) test (Sec. IV-D): how soon after a
pedestrian changes state does a per-frame classifier follow?

The definitions, exactly as implemented, are in the Notes of :func:`tte_report`.
"""

from numbers import Integral, Real

import numpy as np
import pandas as pd
from numpy.lib.stride_tricks import sliding_window_view
from sklearn.utils._param_validation import HasMethods, Interval, validate_params

from ..pose._layouts import keypoint_columns

__all__ = ["TTEReport", "find_transitions", "response_frame", "tte_report"]

# skip reasons, in the order they are checked and reported
SKIP_REASONS = ("short_before", "short_after")

_WINDOW_CONSTRAINTS = {
    "before": [Interval(Integral, 0, None, closed="left")],
    "after": [Interval(Integral, 1, None, closed="left")],
}
_TABLE_CONSTRAINTS = {
    "frames": [pd.DataFrame],
    "label": [str],
    "by": [str, list, tuple],
    "frame": [str],
}
_RESPONSE_CONSTRAINTS = {
    "min_correct": [Interval(Integral, 1, None, closed="left")],
    "horizon": [Interval(Integral, 0, None, closed="left")],
}


def _as_columns(by):
    return [by] if isinstance(by, str) else list(by)


def _sort_frames(frames, *, label, by, frame):
    """Rows sorted by pedestrian then frame, after checking the table.

    Returns the sorted copy (index reset) and, for each sorted row, its
    position in ``frames``.
    """
    by = check_frames(frames, label=label, by=by, frame=frame)
    positions = np.arange(len(frames))
    keyed = frames[[*by, frame]].assign(_position=positions)
    order = keyed.sort_values([*by, frame], kind="stable")["_position"].to_numpy()
    return frames.iloc[order].reset_index(drop=True), order


def check_frames(frames, *, label, by, frame):
    """The checks of :func:`_sort_frames`, without the sort; returns ``by`` as a
    list of columns. Internal (not exported): also ``skcross tte``'s check of --data."""
    by = _as_columns(by)
    if not by:
        raise ValueError("by must name at least one column identifying a pedestrian.")
    needed = [*by, frame, label]
    missing = [c for c in needed if c not in frames.columns]
    if missing:
        raise ValueError(
            f"frames has no column {', '.join(map(repr, missing))}; its columns are "
            f"{list(frames.columns)[:10]}{' ...' if frames.shape[1] > 10 else ''}."
        )
    for column in needed:
        n_missing = int(frames[column].isna().sum())
        if n_missing:
            first = frames.index[frames[column].isna().to_numpy()][0]
            raise ValueError(
                f"Column {column!r} has {n_missing} missing value(s) (first at index "
                f"{first!r}); every row needs a pedestrian, a frame number and a label."
            )
    frame_numbers = frames[frame].to_numpy()
    if not (pd.api.types.is_numeric_dtype(frames[frame]) and np.all(np.mod(frame_numbers, 1) == 0)):
        raise ValueError(f"Column {frame!r} must hold integer frame numbers.")
    duplicated = frames.duplicated([*by, frame])
    if duplicated.any():
        row = frames.loc[duplicated.to_numpy()].iloc[0]
        who = ", ".join(f"{c}={row[c]!r}" for c in by)
        raise ValueError(
            f"{int(duplicated.sum())} row(s) repeat a (pedestrian, frame) pair, e.g. "
            f"{who}, {frame}={row[frame]!r}; each pedestrian needs one row per frame."
        )
    return by


def _transitions(sorted_frames, *, label, by, frame, before, after):
    """Transition table of sorted frames, and each TTEF's row position."""
    by = _as_columns(by)
    pedestrian = sorted_frames.groupby(by, sort=False, dropna=False).ngroup().to_numpy()
    frames = sorted_frames[frame].to_numpy(dtype=np.int64)
    labels = sorted_frames[label].to_numpy()
    same_pedestrian = np.r_[False, pedestrian[1:] == pedestrian[:-1]]
    contiguous = same_pedestrian & np.r_[False, np.diff(frames) == 1]
    changed = same_pedestrian & np.r_[False, labels[1:] != labels[:-1]]
    run_id = np.cumsum(~contiguous | changed) - 1
    run_length = np.bincount(run_id)

    ttef = np.flatnonzero(changed)
    n_after = run_length[run_id[ttef]]
    n_before = np.where(contiguous[ttef], run_length[run_id[ttef - 1]], 0)
    short = {"short_before": n_before < before, "short_after": n_after < after}
    skip_reason = ["+".join(r for r in SKIP_REASONS if short[r][i]) for i in range(len(ttef))]
    table = sorted_frames.loc[ttef, by].reset_index(drop=True)
    table["from_state"] = labels[ttef - 1]
    table["to_state"] = labels[ttef]
    table["ttef"] = frames[ttef]
    table["n_before"] = n_before
    table["n_after"] = n_after
    table["evaluated"] = np.array([r == "" for r in skip_reason], dtype=bool)
    table["skip_reason"] = pd.Series(skip_reason, dtype=str)
    return table, ttef


@validate_params({**_TABLE_CONSTRAINTS, **_WINDOW_CONSTRAINTS}, prefer_skip_nested_validation=True)
def find_transitions(frames, *, label="label", by="ped_id", frame="frame", before=5, after=15):
    """Every change of state in a tidy per-frame table, with the skip rule.

    A transition is a change of ``label`` between two consecutive rows of
    one pedestrian (rows sorted by ``frame``); its TTE frame (TTEF) is the
    first frame of the new state. It is evaluated by the TTE test when the
    old state holds for ``before`` consecutive frames right before the TTEF
    and the new state for ``after`` consecutive frames from the TTEF
    (see the Notes of :func:`tte_report` for the exact definitions); otherwise
    it is listed with its skip reason, never dropped.

    Parameters
    ----------
    frames : DataFrame
        One row per pedestrian and frame.
    label : str, default="label"
        Column of ground-truth states.
    by : str or list of str, default="ped_id"
        Column(s) identifying a pedestrian, e.g. ``["video", "ped_id"]``.
    frame : str, default="frame"
        Column of integer frame numbers; a missing number breaks a run.
    before : int, default=5
        Frames of the old state needed before the TTEF.
    after : int, default=15
        Frames of the new state needed from the TTEF on.

    Returns
    -------
    transitions : DataFrame
        One row per transition, in pedestrian then frame order, with the
        ``by`` columns, ``from_state``, ``to_state``, ``ttef`` (frame number
        of the TTEF), ``n_before``, ``n_after`` (lengths of the old and new
        runs around the TTEF), ``evaluated`` and ``skip_reason`` (``""``,
        ``"short_before"``, ``"short_after"`` or both joined by ``"+"``).

    Raises
    ------
    ValueError
        If a column is missing, has missing values, frame numbers are not
        integers, or a pedestrian has two rows for one frame.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import find_transitions
    >>> frames = pd.DataFrame({
    ...     "ped_id": [1] * 30,
    ...     "frame": range(30),
    ...     "label": ["NC"] * 10 + ["C"] * 17 + ["NC"] * 3,
    ... })
    >>> find_transitions(frames)[["from_state", "to_state", "ttef", "skip_reason"]]
      from_state to_state  ttef   skip_reason
    0         NC        C    10
    1          C       NC    27   short_after
    """
    sorted_frames, _ = _sort_frames(frames, label=label, by=by, frame=frame)
    table, _ = _transitions(
        sorted_frames, label=label, by=by, frame=frame, before=before, after=after
    )
    return table


@validate_params(
    {
        "predictions": ["array-like"],
        "new_state": "no_validation",
        "before": _WINDOW_CONSTRAINTS["before"],
        **_RESPONSE_CONSTRAINTS,
    },
    prefer_skip_nested_validation=True,
)
def response_frame(predictions, new_state, *, before=5, min_correct=9, horizon=30):
    """Response frame of one transition from its per-frame predictions.

    Parameters
    ----------
    predictions : array-like of shape (n_frames,)
        Predicted states of consecutive frames, the first at offset
        ``-before`` from the TTEF, as far as the new state lasts.
    new_state : object
        The state the pedestrian changed to.
    before : int, default=5
        Offset of the first prediction is ``-before``.
    min_correct : int, default=9
        Consecutive new-state predictions that make a confident estimation.
    horizon : int, default=30
        Latest offset at which a response may start.

    Returns
    -------
    rf : int or None
        Offset (from the TTEF) of the first frame of the first run of
        ``min_correct`` consecutive ``new_state`` predictions starting
        between ``-before`` and ``horizon``; None when there is no such run.

    Examples
    --------
    >>> from skcross.metrics import response_frame
    >>> preds = ["NC", "NC", "C", "C"] + ["C"] * 16   # offsets -5 ... 14
    >>> response_frame(preds, "C", before=5)
    -3
    >>> response_frame(["NC"] * 20, "C") is None
    True
    """
    hits = np.array([p == new_state for p in predictions], dtype=bool)
    n_starts = min(len(hits) - min_correct + 1, before + horizon + 1)
    if n_starts <= 0:
        return None
    starts = np.flatnonzero(sliding_window_view(hits, min_correct)[:n_starts].all(axis=1))
    return int(starts[0]) - before if starts.size else None


class TTEReport:
    """Result of :func:`tte_report`: per-transition table, summary, figures.

    Built by :func:`tte_report`, not by hand.

    Parameters
    ----------
    transitions : DataFrame
        Stored as :attr:`transitions`.
    frames : DataFrame
        Stored as :attr:`frames`.
    predictions : ndarray
        Stored as :attr:`predictions`.
    ttef_rows : ndarray of int
        Position in ``frames`` of each transition's TTEF.
    params : dict
        Stored as :attr:`params`.

    Attributes
    ----------
    transitions : DataFrame
        Every transition (see :func:`find_transitions`) with, for evaluated
        ones, ``rf`` (Int64, NA for no response), ``crt`` (seconds),
        ``responded``, ``within`` (RF <= ``after``), ``late``
        (RF > ``after``), ``before_ttef`` (RF < 0), ``censored`` (no
        response and the new state ended too soon to see a later one) and
        ``last_offset`` (offset of the last prediction read). These columns
        are NA for skipped transitions.
    frames : DataFrame
        The input rows sorted by pedestrian and frame.
    predictions : ndarray
        The prediction of each row of ``frames``.
    params : dict
        ``label``, ``by``, ``frame``, ``before``, ``after``, ``min_correct``,
        ``horizon``, ``fps`` and ``layout`` used.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import tte_report
    >>> frames = pd.DataFrame({
    ...     "ped_id": 1, "frame": range(40),
    ...     "label": ["NC"] * 10 + ["C"] * 30,
    ...     "pred": ["NC"] * 13 + ["C"] * 27,   # follows 3 frames late
    ... })
    >>> report = tte_report(None, frames, predictions="pred")
    >>> report.summary()["n_within"], report.by_transition()["rf_median"].tolist()
    (1, [3.0])
    >>> window = report.window(0)
    >>> window.loc[window.offset.between(-1, 1), ["offset", "label", "predicted"]].values.tolist()
    [[-1, 'NC', 'NC'], [0, 'C', 'NC'], [1, 'C', 'NC']]
    """

    def __init__(self, transitions, frames, predictions, ttef_rows, params):
        self.transitions = transitions
        self.frames = frames
        self.predictions = predictions
        self.params = params
        self._ttef_rows = ttef_rows

    def __repr__(self):
        s = self.summary()
        return (
            f"<TTEReport: {s['n_sequences']} sequences, {s['n_within']} CE within "
            f"{self.params['after']} frames, {s['n_late']} late, {s['n_no_response']} "
            f"without response, {s['n_skipped']} transitions skipped>"
        )

    def __str__(self):
        return self.to_text()

    def summary(self):
        """The paper's TTE figures, as a dict.

        Returns
        -------
        summary : dict
            ``n_transitions`` found, ``n_skipped`` and ``skipped`` (count per
            skip reason), ``n_sequences`` evaluated, ``n_within`` (CE with
            RF <= ``after``), ``n_late``, ``n_no_response`` and
            ``n_censored`` (of those without response), ``n_before_ttef``
            (RF < 0); ``rf_mean``, ``rf_median``, ``crt_mean``,
            ``crt_median`` over CEs within ``after`` (the paper ignores late
            ones there); ``rf_mean_all``, ``crt_mean_all``, ``rf_min``,
            ``rf_max``, ``crt_min``, ``crt_max`` over all CEs, late ones
            included; ``late_rf``, the sorted late RFs. Statistics of an
            empty set are NaN.
        """
        t = self.transitions
        done = t[t["evaluated"]]
        rf = done["rf"].dropna().to_numpy(dtype=float)
        within = done.loc[done["within"].to_numpy(dtype=bool), "rf"].to_numpy(dtype=float)
        fps = self.params["fps"]

        def stat(fn, values):
            return float(fn(values)) if values.size else float("nan")

        reasons = [r.split("+") for r in t.loc[~t["evaluated"], "skip_reason"]]
        return {
            "n_transitions": len(t),
            "n_skipped": int((~t["evaluated"]).sum()),
            "skipped": {r: sum(r in parts for parts in reasons) for r in SKIP_REASONS},
            "n_sequences": len(done),
            "n_within": int(within.size),
            "n_late": int(rf.size - within.size),
            "n_no_response": int(len(done) - rf.size),
            "n_censored": int(done["censored"].sum()),
            "n_before_ttef": int((rf < 0).sum()),
            "rf_mean": stat(np.mean, within),
            "rf_median": stat(np.median, within),
            "crt_mean": stat(np.mean, within) / fps,
            "crt_median": stat(np.median, within) / fps,
            "rf_mean_all": stat(np.mean, rf),
            "crt_mean_all": stat(np.mean, rf) / fps,
            "rf_min": stat(np.min, rf),
            "rf_max": stat(np.max, rf),
            "crt_min": stat(np.min, rf) / fps,
            "crt_max": stat(np.max, rf) / fps,
            "late_rf": sorted(int(v) for v in done.loc[done["late"].to_numpy(dtype=bool), "rf"]),
        }

    def by_transition(self):
        """Count transitions and take the median RF per kind (``from -> to``).

        Returns
        -------
        table : DataFrame
            Indexed by ``from_state`` and ``to_state``: ``n_found``,
            ``n_sequences`` evaluated, ``n_within``, ``n_late``,
            ``n_no_response``, ``rf_median`` (CEs within ``after``).
        """
        t = self.transitions.assign(
            _within=lambda d: d["within"].fillna(False).astype(bool),
            _late=lambda d: d["late"].fillna(False).astype(bool),
            _none=lambda d: (d["evaluated"] & ~d["responded"].fillna(False)).astype(bool),
            _rf=lambda d: d["rf"].astype("Float64").where(d["_within"]),
        )
        grouped = t.groupby(["from_state", "to_state"], sort=True)
        return pd.DataFrame(
            {
                "n_found": grouped.size(),
                "n_sequences": grouped["evaluated"].sum(),
                "n_within": grouped["_within"].sum(),
                "n_late": grouped["_late"].sum(),
                "n_no_response": grouped["_none"].sum(),
                "rf_median": grouped["_rf"].median(),
            }
        )

    def to_text(self):
        """Summarize the test in plain text, in the paper's terms.

        Returns
        -------
        str
            The lines ``print(report)`` shows.
        """
        s, p = self.summary(), self.params
        skipped = ", ".join(f"{n} {r}" for r, n in s["skipped"].items() if n)
        late = f" (RF {', '.join(map(str, s['late_rf']))})" if s["late_rf"] else ""
        lines = [
            f"TTE test: {s['n_sequences']} sequences of {p['before']} + {p['after']} frames "
            f"around the TTEF; CE = {p['min_correct']} consecutive correct predictions; "
            f"{p['fps']:g} fps",
            f"  transitions found: {s['n_transitions']}, skipped: {s['n_skipped']}"
            + (f" ({skipped})" if skipped else ""),
            f"  CE within {p['after']} frames of the TTEF: {s['n_within']} / {s['n_sequences']}",
            f"  late CE (RF > {p['after']}, up to {p['horizon']}): {s['n_late']}{late}",
            f"  no response: {s['n_no_response']} ({s['n_censored']} with the new state "
            "ending before the horizon)",
            f"  RF over CE within {p['after']}: mean {s['rf_mean']:.3f}, median "
            f"{s['rf_median']:g} frames; CRT mean {s['crt_mean']:.3f} s, median "
            f"{s['crt_median']:.3f} s",
            f"  all CE incl. late: RF range [{s['rf_min']:g}, {s['rf_max']:g}] frames, CRT "
            f"[{s['crt_min']:.2f} s, {s['crt_max']:.2f} s], mean {s['crt_mean_all']:.2f} s",
            f"  responded before the TTEF (RF < 0): {s['n_before_ttef']}",
        ]
        return "\n".join(lines)

    def transition(self, transition):
        """One row of :attr:`transitions`, or a ValueError naming the rows there are.

        Parameters
        ----------
        transition : int
            Row label in :attr:`transitions`.

        Returns
        -------
        row : Series
            The transition's row.
        """
        try:
            return self.transitions.loc[transition]
        except (KeyError, TypeError):
            n = len(self.transitions)
            there = f"rows 0 to {n - 1}" if n else "none"
            raise ValueError(
                f"No transition {transition!r}: the report has {n} transitions ({there} of "
                "transitions)."
            ) from None

    def window(self, transition):
        """Return the rows and predictions around one transition, with their offsets.

        Parameters
        ----------
        transition : int
            Row label in :attr:`transitions`.

        Returns
        -------
        window : DataFrame
            Rows of :attr:`frames` from offset ``-min(before, n_before)`` to
            the last offset read (``last_offset``; for a skipped transition
            the end of its new-state run), with columns ``offset`` and
            ``predicted`` added.
        """
        row = self.transition(transition)
        at = int(self._ttef_rows[self.transitions.index.get_loc(transition)])
        start = at - min(self.params["before"], int(row["n_before"]))
        stop = at + int(row["n_after"])
        if bool(row["evaluated"]):
            stop = at + int(row["last_offset"]) + 1
        window = self.frames.iloc[start:stop].copy()
        window["offset"] = np.arange(start - at, stop - at)
        window["predicted"] = self.predictions[start:stop]
        return window

    def plot_histogram(self, ax=None):
        """Plot the histogram of RF like the paper's Fig. 7; see :func:`plot_rf_histogram`.

        Parameters
        ----------
        ax : matplotlib Axes, default=None
            Where to draw; a new figure when None.

        Returns
        -------
        ax : matplotlib Axes
            The axes drawn on.
        """
        from ._tte_plots import plot_rf_histogram

        return plot_rf_histogram(self, ax=ax)

    def plot_sequence(self, transition=None, ax=None, **kwargs):
        """Plot one transition as a strip like the paper's Fig. 6.

        See :func:`plot_tte_sequence`, which this calls.

        Parameters
        ----------
        transition : int, default=None
            Row label in :attr:`transitions`; default as in
            :func:`plot_tte_sequence`.
        ax : matplotlib Axes, default=None
            Where to draw; a new figure when None.
        **kwargs
            Passed to :func:`plot_tte_sequence` (``show_poses``).

        Returns
        -------
        ax : matplotlib Axes
            The axes drawn on.
        """
        from ._tte_plots import plot_tte_sequence

        return plot_tte_sequence(self, transition, ax=ax, **kwargs)


def _model_columns(estimator, frames, columns, layout):
    """Columns of ``frames`` to feed to ``estimator.predict``."""
    if columns is None:
        names = getattr(estimator, "feature_names_in_", None)
        if names is not None:
            columns = list(names)
        else:
            n_features = getattr(estimator, "n_features_in_", None)
            for confidence in (True, False):
                candidate = keypoint_columns(layout, confidence=confidence)
                if set(candidate) <= set(frames.columns) and n_features in (None, len(candidate)):
                    columns = candidate
                    break
            else:
                raise ValueError(
                    f"Cannot tell which columns to predict from: the estimator was not fitted "
                    f"on a DataFrame and frames lacks the {layout!r} keypoint columns "
                    f"({n_features} features expected); pass columns=[...]."
                )
    missing = [c for c in columns if c not in frames.columns]
    if missing:
        raise ValueError(
            f"frames lacks {len(missing)} column(s) the estimator needs, e.g. {missing[:3]}."
        )
    return list(columns)


def _frame_predictions(estimator, predictions, frames, sorted_frames, order, columns, layout):
    """Prediction for each sorted row, from the estimator or as given."""
    if (estimator is None) == (predictions is None):
        raise ValueError(
            "Pass either a fitted estimator or predictions=..., not "
            + ("both." if estimator is not None else "neither.")
        )
    if estimator is not None:
        X = sorted_frames[_model_columns(estimator, sorted_frames, columns, layout)]
        if getattr(estimator, "feature_names_in_", None) is None:
            X = X.to_numpy()  # fitted on an array: columns go by position
        predicted = np.asarray(estimator.predict(X))
    elif isinstance(predictions, str):
        if predictions not in frames.columns:
            raise ValueError(f"predictions={predictions!r} is not a column of frames.")
        predicted = sorted_frames[predictions].to_numpy()
    else:
        given = np.asarray(predictions)
        if given.shape != (len(frames),):
            raise ValueError(
                f"predictions has shape {given.shape}; expected one per row of frames "
                f"({len(frames)},), in the order of frames."
            )
        predicted = given[order]
    n_missing = int(pd.isna(predicted).sum())
    if n_missing:
        raise ValueError(f"{n_missing} frame(s) have no prediction (NaN/None).")
    return predicted


@validate_params(
    {
        "estimator": [HasMethods(["predict"]), None],
        **_TABLE_CONSTRAINTS,
        "predictions": [str, "array-like", None],
        "columns": [list, tuple, None],
        **_WINDOW_CONSTRAINTS,
        **_RESPONSE_CONSTRAINTS,
        "fps": [Interval(Real, 0, None, closed="neither")],
        "layout": [str],
    },
    prefer_skip_nested_validation=True,
)
def tte_report(
    estimator,
    frames,
    *,
    predictions=None,
    columns=None,
    label="label",
    by="ped_id",
    frame="frame",
    before=5,
    after=15,
    min_correct=9,
    horizon=30,
    fps=30,
    layout="coco18",
):
    """Run the paper's Time-To-Event test on a tidy per-frame table.

    Finds every transition (:func:`find_transitions`), skips those without
    ``before`` frames of the old and ``after`` frames of the new state, and
    measures for each remaining one the response frame RF: the offset from
    the TTEF of the first frame of the first run of ``min_correct``
    consecutive new-state predictions starting at or after offset
    ``-before`` (and at or before ``horizon``); ``CRT = RF / fps``.
    Predictions past the window are read while the new state lasts, up to
    offset ``horizon + min_correct - 1``, so late responses are measured.
    The exact definitions are in the Notes below.

    Parameters
    ----------
    estimator : fitted classifier or None
        Its ``predict`` is called once on the pose columns of all rows,
        sorted by pedestrian and frame (a single-pose model needs no more
        context). None when ``predictions`` are given.
    frames : DataFrame
        One row per pedestrian and frame: ``by``, ``frame``, ``label`` and,
        with an estimator, pose columns.
    predictions : str or array-like of shape (n_rows,), default=None
        Precomputed predictions: a column of ``frames`` or one value per row
        in the order of ``frames``.
    columns : list of str, default=None
        Columns to predict from; default the estimator's
        ``feature_names_in_``, else the ``layout`` keypoint columns (with
        ``_c`` confidences when present and expected).
    label : str, default="label"
        Ground-truth column.
    by : str or list of str, default="ped_id"
        Column(s) identifying a pedestrian, e.g. ``["video", "ped_id"]``.
    frame : str, default="frame"
        Integer frame numbers.
    before : int, default=5
        Old-state frames in the window; RF is searched from ``-before``.
    after : int, default=15
        New-state frames in the window; a CE *within* the window has
        RF <= ``after``.
    min_correct : int, default=9
        Consecutive correct predictions that make a confident estimation.
    horizon : int, default=30
        Latest RF measured (RF > ``after`` is *late*); must be >= ``after``.
    fps : float, default=30
        Frame rate, for CRT in seconds (JAAD is 30 fps).
    layout : str, default="coco18"
        Keypoint layout, for choosing pose columns and drawing poses.

    Returns
    -------
    report : TTEReport
        ``report.transitions`` (per-transition DataFrame), ``summary()``,
        ``to_text()``, ``by_transition()``, ``plot_histogram()``,
        ``plot_sequence()``.

    Notes
    -----
    Definitions, exactly as implemented:

    - A pedestrian's *sequence* is their rows of a tidy per-frame table, sorted
      by frame number. A *transition* is a change of label between two
      consecutive rows of one sequence. Its *TTE frame* (TTEF) is the first
      frame of the new state; offsets count frames from it (TTEF = offset 0,
      the frame before it is offset -1).
    - A *run* is a stretch of rows with the same label and consecutive frame
      numbers (a missing frame ends a run). ``n_before`` is the length of the
      old-state run that ends right before the TTEF (0 when the frame before
      the TTEF is missing) and ``n_after`` the length of the new-state run that
      starts at the TTEF.
    - An *evaluation window* is ``before`` frames of the old state followed by
      ``after`` frames of the new state (the paper's 5 + 15 = 20 frames). A
      transition with ``n_before < before`` or ``n_after < after`` is skipped
      and counted under the reason ``"short_before"`` / ``"short_after"``.
    - A *confident estimation* (CE) is a run of ``min_correct`` consecutive
      predictions of the new state. The *response frame* (RF) is the offset of
      the first frame of the first such run that starts at or after offset
      ``-before`` and at or before offset ``horizon``. Predictions are read from
      offset ``-before`` on, for as long as the new state lasts, up to offset
      ``horizon + min_correct - 1``: a response that starts after the window's
      last frame (RF > ``after``, *late*, like the paper's RF = 19 and 22) is
      still measured when the sequence goes on. No such run means *no
      response*; it is *censored* when the new state ended before offset
      ``horizon + min_correct - 1``, so a later response could not be seen.
    - The classifier's response time is ``CRT = RF / fps`` seconds. A CE
      *within* the window has RF <= ``after``; a response *before the TTEF* has
      RF < 0.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import tte_report
    >>> frames = pd.DataFrame({
    ...     "ped_id": 1, "frame": range(40),
    ...     "label": ["NC"] * 10 + ["C"] * 30,
    ...     "pred": ["NC"] * 8 + ["C"] * 32,   # follows 2 frames early
    ... })
    >>> report = tte_report(None, frames, predictions="pred")
    >>> report.transitions[["from_state", "to_state", "rf", "crt", "before_ttef"]]
      from_state to_state  rf       crt  before_ttef
    0         NC        C  -2 -0.066667         True
    >>> report.summary()["n_within"]
    1
    """
    if horizon < after:
        raise ValueError(f"horizon={horizon} must be at least after={after}.")
    sorted_frames, order = _sort_frames(frames, label=label, by=by, frame=frame)
    predicted = _frame_predictions(
        estimator, predictions, frames, sorted_frames, order, columns, layout
    )
    table, ttef_rows = _transitions(
        sorted_frames, label=label, by=by, frame=frame, before=before, after=after
    )

    n = len(table)
    rf = pd.array([pd.NA] * n, dtype="Int64")
    last_offset = pd.array([pd.NA] * n, dtype="Int64")
    for i in np.flatnonzero(table["evaluated"].to_numpy()):
        at = ttef_rows[i]
        n_read = min(int(table.at[i, "n_after"]), horizon + min_correct)
        found = response_frame(
            predicted[at - before : at + n_read],
            table.at[i, "to_state"],
            before=before,
            min_correct=min_correct,
            horizon=horizon,
        )
        rf[i] = pd.NA if found is None else found
        last_offset[i] = n_read - 1

    evaluated = pd.array(table["evaluated"].to_numpy(), dtype="boolean")
    skipped_na = ~evaluated  # metric columns are NA for skipped transitions

    def flag(values):
        values = pd.array(values, dtype="boolean")
        values[skipped_na] = pd.NA
        return values

    responded = flag(~rf.isna())
    table["rf"] = rf
    table["crt"] = rf.astype("Float64") / fps
    table["responded"] = responded
    table["within"] = flag((rf <= after).fillna(False))
    table["late"] = flag((rf > after).fillna(False))
    table["before_ttef"] = flag((rf < 0).fillna(False))
    table["censored"] = flag(
        ~responded.fillna(True) & (last_offset < horizon + min_correct - 1).fillna(False)
    )
    table["last_offset"] = last_offset
    params = {
        "label": label,
        "by": _as_columns(by),
        "frame": frame,
        "before": before,
        "after": after,
        "min_correct": min_correct,
        "horizon": horizon,
        "fps": fps,
        "layout": layout,
    }
    return TTEReport(table, sorted_frames, predicted, ttef_rows, params)
