"""Causal per-track filtering of per-frame class probabilities (an HMM forward filter)."""

from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils._param_validation import Interval

from .._classes import CLASSES
from ._forward_filter import (
    DEFAULT_SWITCH_PROBABILITY,
    check_probabilities,
    filter_tracks,
    forward_step,
    n_filter_classes,
)

__all__ = ["CrossingStateFilter"]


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

    def __init__(self, switch_probability=DEFAULT_SWITCH_PROBABILITY, classes=CLASSES):
        self.switch_probability = switch_probability
        self.classes = classes

    def _n_classes(self):
        self._validate_params()
        return n_filter_classes(self.classes, self.switch_probability)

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
        self._validate_params()
        return filter_tracks(
            proba,
            tracks,
            frames,
            classes=self.classes,
            switch_probability=self.switch_probability,
        )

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
        proba, unusable = check_probabilities(
            row, list(self.classes), f"proba_row of track {track_id!r}"
        )
        if not hasattr(self, "states_"):
            self.states_ = {}
        previous = self.states_.get(track_id, np.full(n_classes, np.nan))
        filtered = forward_step(previous[None], proba, unusable, self.switch_probability)[0]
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
