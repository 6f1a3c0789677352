"""The evidence age of track rows: frames since the track's last usable pose."""

import numpy as np
import pandas as pd

__all__ = ["evidence_age"]


def sorted_evidence_age(frames, usable, start_row):
    """:func:`evidence_age` of rows sorted by track then frame; ``start_row`` is
    the first row of each row's track."""
    n = len(frames)
    last = np.maximum.accumulate(np.where(usable, np.arange(n), -1)) if n else np.zeros(0, int)
    has = last >= start_row
    return np.where(has, frames - frames[np.maximum(last, 0)], np.nan)


def evidence_age(tracks, frames, usable):
    """Frames since each row's track last had a usable pose (0 on a usable row).

    NaN before a track's first usable pose. Rows may be in any order; frames
    are taken in order within each track. numpy and pandas only (``skcross
    predict --smooth`` writes it as the ``evidence_age`` column).

    Parameters
    ----------
    tracks : array-like of shape (n_rows,)
    frames : array-like of int, shape (n_rows,)
    usable : array-like of bool, shape (n_rows,)

    Returns
    -------
    ndarray of float, shape (n_rows,)

    Examples
    --------
    >>> from skcross.tracking._evidence import evidence_age
    >>> evidence_age([1, 1, 1, 2, 1], [0, 1, 4, 0, 2], [False, True, False, True, False])
    array([nan,  0.,  3.,  0.,  1.])
    """
    code = pd.factorize(np.asarray(tracks, dtype=object))[0]
    frames = np.asarray(frames, dtype=np.float64)
    usable = np.asarray(usable, dtype=bool)
    order = np.lexsort((frames, code))
    n = len(order)
    c = code[order]
    starts = np.r_[True, c[1:] != c[:-1]] if n else np.zeros(0, dtype=bool)
    start_row = np.maximum.accumulate(np.where(starts, np.arange(n), 0)) if n else starts
    age = np.empty(n)
    age[order] = sorted_evidence_age(frames[order], usable[order], start_row)
    return age
