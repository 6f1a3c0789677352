"""The HMM forward filter of per-frame class probabilities, with numpy and pandas alone.

The arithmetic and the checks of :class:`~skcross.tracking.CrossingStateFilter`
(its docstring states the model), without scikit-learn, so that ``skcross
predict --smooth`` runs it without importing scikit-learn: the estimator
validates its parameters and calls :func:`filter_tracks`.
"""

from numbers import Real

import numpy as np
import pandas as pd

from .._classes import format_rows

__all__ = [
    "DEFAULT_SWITCH_PROBABILITY",
    "check_probabilities",
    "filter_tracks",
    "forward_step",
    "frame_order",
    "n_filter_classes",
]

#: CrossingStateFilter's default per-frame switch probability.
DEFAULT_SWITCH_PROBABILITY = 0.001

# rows of probabilities must sum to 1 within this (float32 softmax outputs do)
SUM_TOLERANCE = 1e-3


def _plain(value):
    """A numpy scalar as the Python value it holds (``3``, not ``np.float64(3.0)``)."""
    value = value.item() if isinstance(value, np.generic) else value
    return int(value) if isinstance(value, float) and value.is_integer() else value


def n_filter_classes(classes, switch_probability):
    """The number of classes, once ``classes`` and ``switch_probability`` are checked.

    ``switch_probability`` must lie in ``(0, 1)`` (the estimator's parameter
    constraint, checked here too for callers without scikit-learn) and be large
    enough that the filter's arithmetic does not underflow.
    """
    classes = list(classes)
    if len(classes) < 2 or len(set(classes)) != len(classes):
        raise ValueError(f"classes must name at least 2 distinct classes; got {classes}.")
    s = switch_probability
    if isinstance(s, bool) or not isinstance(s, Real) or not 0 < s < 1:
        raise ValueError(f"switch_probability must be a number in (0, 1); got {s!r}.")
    k = len(classes)
    # the smallest belief a frame gives a class it switches to, s / (K - 1) times
    # a probability of at least 1 / K, must stay a normal float: below, a
    # switch underflows to 0 and a change of state gives 0 / 0 rows of NaN
    floor = np.finfo(np.float64).tiny * k * (k - 1)
    if s < floor:
        raise ValueError(
            f"switch_probability={s!r} is so small that the filter's arithmetic "
            f"underflows; use at least {floor:.3g} (for {k} classes), e.g. 1e-9."
        )
    return k


def check_probabilities(proba, classes, where):
    """``proba`` as float rows of one column per class, and its rows of all NaN
    (frames without a usable pose); a row that is not probabilities is an error."""
    n_classes = len(classes)
    proba = np.array(proba, dtype=float, ndmin=2)
    if proba.ndim != 2 or proba.shape[1] != n_classes:
        raise ValueError(
            f"{where} must have one column per class {list(classes)}; got shape {np.shape(proba)}."
        )
    unusable = np.isnan(proba).all(axis=1)
    known = proba[~unusable]
    bad = (
        ~np.isfinite(known).all(axis=1)
        | (known < 0).any(axis=1)
        | (known > 1).any(axis=1)
        | (np.abs(known.sum(axis=1) - 1) > SUM_TOLERANCE)
    )
    if bad.any():
        rows = np.flatnonzero(~unusable)[bad]
        raise ValueError(
            f"{where}: {bad.sum()} row(s) are not probabilities (finite, in [0, 1], "
            f"summing to 1, or all NaN for an unusable frame), e.g. row {rows[0]}: "
            f"{proba[rows[0]].tolist()}."
        )
    return proba, unusable


def forward_step(previous, proba, unusable, switch_probability):
    """Filtered rows from the previous ones (NaN rows: no usable pose yet)."""
    s, k = switch_probability, proba.shape[1]
    first = np.isnan(previous[:, 0])
    predicted = (1 - s) * previous + s / (k - 1) * (1 - previous)
    predicted[first] = 1.0 / k
    posterior = predicted * np.where(unusable[:, None], 1.0, proba)
    posterior /= posterior.sum(axis=1, keepdims=True)
    # no evidence yet: no belief (the uniform prior carries over unchanged,
    # since the transition keeps it uniform)
    posterior[first & unusable] = np.nan
    return posterior


def frame_order(track, tracks, frames, n):
    """Rows sorted by track, then frame; a frame twice in one track is an error."""
    try:
        frames = np.asarray(frames, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("frames must hold frame numbers.") from None
    if frames.shape != (n,):
        raise ValueError(f"frames must have one value per row of proba ({n},); got {frames.shape}.")
    if np.isnan(frames).any():
        rows = format_rows(np.flatnonzero(np.isnan(frames)))
        raise ValueError(f"frames has missing values at rows {rows}.")
    order = np.lexsort((frames, track))
    repeated = (np.diff(track[order]) == 0) & (np.diff(frames[order]) == 0)
    if repeated.any():
        twice = np.zeros(n, dtype=bool)
        twice[order[1:][repeated]] = twice[order[:-1][repeated]] = True
        first = order[np.flatnonzero(repeated)[0]]
        who = "the track" if tracks is None else f"track {_plain(tracks[first])!r}"
        raise ValueError(
            f"{who} has frame {_plain(frames[first])} in more than one row; a track has one "
            f"row per frame. Rows with a repeated track and frame: "
            f"{format_rows(np.flatnonzero(twice))}."
        )
    return order


def filter_tracks(
    proba, tracks=None, frames=None, *, classes, switch_probability=DEFAULT_SWITCH_PROBABILITY
):
    """:meth:`CrossingStateFilter.filter <skcross.tracking.CrossingStateFilter.filter>`
    of ``proba`` (columns in the order of ``classes``), each track on its own."""
    n_classes = n_filter_classes(classes, switch_probability)
    proba, unusable = check_probabilities(proba, list(classes), "proba")
    n = len(proba)
    if tracks is None:
        track = np.zeros(n, dtype=np.int64)
    else:
        tracks = np.asarray(tracks)
        if tracks.shape != (n,):
            raise ValueError(
                f"tracks must have one value per row of proba ({n},); got {tracks.shape}."
            )
        track = pd.factorize(tracks)[0]
        if (track < 0).any():
            raise ValueError(
                f"tracks has missing values at rows {np.flatnonzero(track < 0)[:5].tolist()}."
            )
    # position of each row within its track: step t updates every track's row t at once
    if frames is None:
        order = np.argsort(track, kind="stable")
    else:
        order = frame_order(track, tracks, frames, n)
    starts = np.r_[0, np.flatnonzero(np.diff(track[order])) + 1]
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n) - np.repeat(starts, np.diff(np.r_[starts, n]))
    filtered = np.empty_like(proba)
    state = np.full((track.max() + 1 if n else 0, n_classes), np.nan)
    by_rank = np.argsort(rank, kind="stable")
    bounds = np.r_[0, np.flatnonzero(np.diff(rank[by_rank])) + 1, n]
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        rows = by_rank[lo:hi]
        state[track[rows]] = forward_step(
            state[track[rows]], proba[rows], unusable[rows], switch_probability
        )
        filtered[rows] = state[track[rows]]
    return filtered
