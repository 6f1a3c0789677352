"""Causal per-track filtering of per-frame class probabilities (an HMM forward filter)."""

from numbers import Real

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator
from sklearn.utils._param_validation import Interval

from .._classes import CLASSES
from ..pose._validation import format_rows

__all__ = ["CrossingStateFilter"]

# rows of probabilities must sum to 1 within this (float32 softmax outputs do)
_SUM_TOLERANCE = 1e-3


def _plain(value):
    """A numpy scalar as the Python value it holds (``3``, not ``np.float64(3.0)``)."""
    value = value.item() if isinstance(value, np.generic) else value
    return int(value) if isinstance(value, float) and value.is_integer() else value


class CrossingStateFilter(BaseEstimator):
    """Causal filter of per-frame crossing-state probabilities, per track.

    A hidden Markov model's forward filter: the state of a pedestrian stays
    from one frame to the next with probability ``1 - switch_probability``
    and switches to each other state with ``switch_probability / (K - 1)``;
    a frame's class probabilities are taken as the likelihood of each state
    (as if the classifier's training classes were balanced). The filtered
    probability of frame ``t`` uses frames up to ``t`` only:

    ``predicted = (1 - s) * prev + s / (K - 1) * (1 - prev)``,
    ``filtered = predicted * p_t / sum(predicted * p_t)``,

    starting from ``p_0`` on a track's first usable frame (a uniform prior).
    A frame whose probabilities are all NaN (no usable pose) gets the
    predicted probabilities alone: the belief carries over and drifts toward
    uniform. Before a track's first usable pose there is no evidence and no
    belief: those rows are NaN, as pandas' ``ewm`` gives NaN before its first
    observation, so no state can be read from nothing (an ``argmax`` of the
    uniform prior would say ``classes[0]``; test ``np.isnan(row).any()``
    first). The filter is the same for every class, so a permutation of the
    columns permutes the output the same way.

    Parameters
    ----------
    switch_probability : float, default=0.001
        Prior probability, per frame, that a pedestrian changes state, in
        ``(0, 1)``; values so small that the arithmetic underflows (below
        ``K * (K - 1)`` times the smallest normal float, about 1.3e-307 for 3
        classes) are refused. Smaller values suppress more flicker and follow a real
        change later. The default is picked on the synthetic sequences'
        Time-To-Event test (``benchmarks/eval_filter.py``).
    classes : sequence of str, default=("C", "NC", "LONG")
        Names of the probability columns, in order. For a classifier's
        ``predict_proba`` output pass ``classes=model.classes_`` (scikit-learn
        sorts them: ``("C", "LONG", "NC")``).

    Attributes
    ----------
    states_ : dict
        The filtered probabilities of each track's last frame, by track id,
        for :meth:`update` (set by the first :meth:`update`; emptied by
        :meth:`reset`); NaN for a track without a usable pose yet.

    Examples
    --------
    A one-frame blip to LONG is suppressed; a lasting change to C is
    followed:

    >>> import numpy as np
    >>> from skcross.tracking import CrossingStateFilter
    >>> nc, long, c = [0.1, 0.8, 0.1], [0.1, 0.1, 0.8], [0.8, 0.1, 0.1]
    >>> proba = np.array([nc] * 5 + [long] + [nc] * 5 + [c] * 10)
    >>> filtered = CrossingStateFilter().filter(proba)
    >>> classes = np.array(["C", "NC", "LONG"])
    >>> "".join(classes[proba.argmax(axis=1)].astype("U1"))
    'NNNNNLNNNNNCCCCCCCCCC'
    >>> "".join(classes[filtered.argmax(axis=1)].astype("U1"))
    'NNNNNNNNNNNNNNCCCCCCC'

    The online API gives the same numbers, one frame at a time:

    >>> online = CrossingStateFilter()
    >>> rows = [online.update("ped-1", row) for row in proba]
    >>> np.allclose(rows, filtered)
    True

    A track's frames before its first usable pose (rows of NaN) have no
    belief, so no state:

    >>> CrossingStateFilter().update("ped-2", [np.nan] * 3)
    array([nan, nan, nan])
    """

    _parameter_constraints = {
        "switch_probability": [Interval(Real, 0, 1, closed="neither")],
        "classes": ["array-like"],
    }

    def __init__(self, switch_probability=0.001, classes=CLASSES):
        self.switch_probability = switch_probability
        self.classes = classes

    def _n_classes(self):
        self._validate_params()
        classes = list(self.classes)
        if len(classes) < 2 or len(set(classes)) != len(classes):
            raise ValueError(f"classes must name at least 2 distinct classes; got {classes}.")
        k = len(classes)
        # the smallest belief a frame gives a class it switches to, s / (K - 1) times
        # a probability of at least 1 / K, must stay a normal float: below, a
        # switch underflows to 0 and a change of state gives 0 / 0 rows of NaN
        floor = np.finfo(np.float64).tiny * k * (k - 1)
        if self.switch_probability < floor:
            raise ValueError(
                f"switch_probability={self.switch_probability!r} is so small that the "
                f"filter's arithmetic underflows; use at least {floor:.3g} (for "
                f"{k} classes), e.g. 1e-9."
            )
        return k

    def _check_proba(self, proba, n_classes, where):
        proba = np.array(proba, dtype=float, ndmin=2)
        if proba.ndim != 2 or proba.shape[1] != n_classes:
            raise ValueError(
                f"{where} must have one column per class {list(self.classes)}; got shape "
                f"{np.shape(proba)}."
            )
        unusable = np.isnan(proba).all(axis=1)
        known = proba[~unusable]
        bad = (
            ~np.isfinite(known).all(axis=1)
            | (known < 0).any(axis=1)
            | (known > 1).any(axis=1)
            | (np.abs(known.sum(axis=1) - 1) > _SUM_TOLERANCE)
        )
        if bad.any():
            rows = np.flatnonzero(~unusable)[bad]
            raise ValueError(
                f"{where}: {bad.sum()} row(s) are not probabilities (finite, in [0, 1], "
                f"summing to 1, or all NaN for an unusable frame), e.g. row {rows[0]}: "
                f"{proba[rows[0]].tolist()}."
            )
        return proba, unusable

    def _step(self, previous, proba, unusable):
        """Filtered rows from the previous ones (NaN rows: no usable pose yet)."""
        s, k = self.switch_probability, proba.shape[1]
        first = np.isnan(previous[:, 0])
        predicted = (1 - s) * previous + s / (k - 1) * (1 - previous)
        predicted[first] = 1.0 / k
        posterior = predicted * np.where(unusable[:, None], 1.0, proba)
        posterior /= posterior.sum(axis=1, keepdims=True)
        # no evidence yet: no belief (the uniform prior carries over unchanged,
        # since the transition keeps it uniform)
        posterior[first & unusable] = np.nan
        return posterior

    def filter(self, proba, tracks=None, frames=None):
        """Filter a whole table of per-frame probabilities, each track on its own.

        Equivalent to a fresh filter's :meth:`update` called on every row in
        order (in frame order within each track when ``frames`` is given);
        does not touch :attr:`states_`.

        Parameters
        ----------
        proba : array-like of shape (n_frames, n_classes)
            Per-frame probabilities, columns in the order of ``classes``; a
            row of NaN is a frame without a usable pose.
        tracks : array-like of shape (n_frames,), optional
            Track of each row; default one track. Tracks may interleave.
        frames : array-like of shape (n_frames,), optional
            Frame number of each row: each track's rows are filtered in frame
            order whatever the row order (the output stays in the input's
            row order), and a frame that repeats within a track is an error.
            Default: each track's rows are taken in the order given.

        Returns
        -------
        ndarray of shape (n_frames, n_classes)
            Filtered probabilities, rows in the input order; NaN on a
            track's rows before its first usable pose (no evidence).

        Raises
        ------
        ValueError
            If a row is not probabilities (naming the first such row), the
            width is not the number of classes, ``tracks`` or ``frames`` has
            another length, or a track has a frame in more than one row
            (naming the rows).

        Examples
        --------
        Rows in any order, filtered along each track in frame order:

        >>> import numpy as np
        >>> from skcross.tracking import CrossingStateFilter
        >>> proba = np.array([[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.8, 0.1]])
        >>> frames = [2, 1, 0]
        >>> reversed_rows = CrossingStateFilter().filter(proba, frames=frames)
        >>> in_order = CrossingStateFilter().filter(proba[::-1])[::-1]
        >>> np.allclose(reversed_rows, in_order)
        True
        """
        n_classes = self._n_classes()
        proba, unusable = self._check_proba(proba, n_classes, "proba")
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
            order = self._frame_order(track, tracks, frames, n)
        starts = np.r_[0, np.flatnonzero(np.diff(track[order])) + 1]
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n) - np.repeat(starts, np.diff(np.r_[starts, n]))
        filtered = np.empty_like(proba)
        state = np.full((track.max() + 1 if n else 0, n_classes), np.nan)
        by_rank = np.argsort(rank, kind="stable")
        bounds = np.r_[0, np.flatnonzero(np.diff(rank[by_rank])) + 1, n]
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
            rows = by_rank[lo:hi]
            state[track[rows]] = self._step(state[track[rows]], proba[rows], unusable[rows])
            filtered[rows] = state[track[rows]]
        return filtered

    @staticmethod
    def _frame_order(track, tracks, frames, n):
        """Rows sorted by track, then frame; a frame twice in one track is an error."""
        try:
            frames = np.asarray(frames, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError("frames must hold frame numbers.") from None
        if frames.shape != (n,):
            raise ValueError(
                f"frames must have one value per row of proba ({n},); got {frames.shape}."
            )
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

    def update(self, track_id, proba_row):
        """Filter one new frame of one track (online use).

        Parameters
        ----------
        track_id : hashable
            The track the frame belongs to; a new id starts a new track.
        proba_row : array-like of shape (n_classes,)
            The frame's probabilities (all NaN: no usable pose).

        Returns
        -------
        ndarray of shape (n_classes,)
            The track's filtered probabilities at this frame; NaN while the
            track has had no usable pose (no evidence, so no state).
        """
        n_classes = self._n_classes()
        row = np.asarray(proba_row, dtype=float)
        if row.ndim != 1:
            raise ValueError(f"proba_row must be one row of {n_classes}; got shape {row.shape}.")
        proba, unusable = self._check_proba(row, n_classes, f"proba_row of track {track_id!r}")
        if not hasattr(self, "states_"):
            self.states_ = {}
        previous = self.states_.get(track_id, np.full(n_classes, np.nan))
        filtered = self._step(previous[None], proba, unusable)[0]
        self.states_[track_id] = filtered
        return filtered.copy()

    def reset(self):
        """Forget every track's state (:attr:`states_`).

        Returns
        -------
        self : CrossingStateFilter
            The filter, with no track state.
        """
        self.states_ = {}
        return self
