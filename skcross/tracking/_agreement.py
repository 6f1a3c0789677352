"""How well tracks agree with true pedestrian identities."""

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment
from sklearn.utils._param_validation import validate_params

__all__ = ["track_agreement"]


@validate_params(
    {"true_ids": ["array-like"], "tracks": ["array-like"]},
    prefer_skip_nested_validation=True,
)
def track_agreement(true_ids, tracks):
    """Fraction of detections whose track is their pedestrian's track.

    Each pedestrian is given one track, and each track at most one
    pedestrian, so that the number of detections in their pedestrian's track
    is as large as possible (an optimal assignment on the pedestrian x track
    count table, scipy's ``linear_sum_assignment``). The agreement is that
    number over all detections: a pedestrian split over two tracks loses the
    detections of the smaller part, two pedestrians merged in one track lose
    those of the smaller pedestrian. With one track per pedestrian it is 1.
    (This is the identity recall of the IDF1 measure, over the detections
    that have a true identity.)

    Parameters
    ----------
    true_ids : array-like of shape (n_detections,)
        True pedestrian of each detection (any hashable labels, e.g. JAAD's
        ``ped_id``; make them unique across videos).
    tracks : array-like of shape (n_detections,)
        Track of each detection (e.g. :func:`link_tracks`'s ``track``).

    Returns
    -------
    float
        In ``[0, 1]``.

    Raises
    ------
    ValueError
        If the two have different lengths, are empty or hold missing values.

    Examples
    --------
    >>> from skcross.tracking import track_agreement
    >>> track_agreement(["a", "a", "a", "b", "b"], [0, 0, 1, 2, 2])
    0.8
    >>> track_agreement(["a", "a", "b", "b"], [0, 0, 0, 0])
    0.5
    """
    true_ids, tracks = pd.Series(list(true_ids)), pd.Series(list(tracks))
    if len(true_ids) != len(tracks):
        raise ValueError(
            f"true_ids and tracks must have the same length; got {len(true_ids)} and {len(tracks)}."
        )
    if len(true_ids) == 0:
        raise ValueError("true_ids and tracks are empty.")
    for name, values in (("true_ids", true_ids), ("tracks", tracks)):
        if values.isna().any():
            rows = np.flatnonzero(values.isna())[:5].tolist()
            raise ValueError(f"{name} has missing values at positions {rows}.")
    ped, n_peds = pd.factorize(true_ids)[0], true_ids.nunique()
    track, n_tracks = pd.factorize(tracks)[0], tracks.nunique()
    counts = np.zeros((n_peds, n_tracks), dtype=np.int64)
    np.add.at(counts, (ped, track), 1)
    rows, cols = linear_sum_assignment(counts, maximize=True)
    return float(counts[rows, cols].sum() / len(ped))
