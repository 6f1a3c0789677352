"""A causal track model: crossing states per frame from a track's recent
per-pose probabilities and box kinematics, learned from real tracks.

The features are exponentially weighted moving averages (EWMAs) over a
track's past frames, each a first-order linear recurrence, so that a whole
table is computed at once (a parallel scan, :func:`_scan`) and one frame at a
time (:meth:`TrackStateClassifier.update`) with the same numbers.
"""

import math
import operator
from numbers import Integral, Real

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from .._classes import CLASSES, format_rows
from ._evidence import sorted_evidence_age
from ._forward_filter import SUM_TOLERANCE, check_probabilities, frame_order

__all__ = ["TrackStateClassifier"]

# the box columns of skcross's tables (reader output, predict output)
BOX_COLUMNS = ("xtl", "ytl", "xbr", "ybr")
# contributions below this fraction of a recurrence's value are past its memory
# (the parallel scan stops there; 1e-18 is below float64 resolution)
_NEGLIGIBLE = 1e-18
# rows a scan takes at once (the arrays stay in cache)
_CHUNK = 1 << 14
# a track-age feature saturates here (frames): older tracks look alike
_AGE_CAP = 300
# the log aspect ratio (width / height) before a track's first box: a walking
# pedestrian's typical box, 0.4 times as wide as high
_LOG_ASPECT = math.log(0.4)
# an aspect-ratio mean whose boxes weigh less than this is past its memory: the
# default above (the batch scan and update agree on it to float precision)
_SEEN_WEIGHT = 1e-6


def _decay(half_life):
    """Per-frame factor of a half-life in frames."""
    return 0.5 ** (1.0 / half_life)


def _scan(c, b, starts, memory):
    """``y[t] = c[t] * y[t - 1] + b[t]``, row by row (``y[-1] = 0``), restarting
    at each row of ``starts``; ``c`` of shape (n, m), ``b`` of shape (n, m, w)
    (``c`` shared by the last axis).

    Hillis-Steele doubling: pass ``j`` folds in the rows ``2**j`` back. Passes
    stop once the longest reach covers ``memory`` rows (a product of that many
    factors is negligible), so a track of any length costs about
    ``log2(memory)`` vector passes.
    """
    n = len(b)
    if n > _CHUNK + memory:  # in cache-sized pieces, each after ``memory`` rows of lead-in
        y = np.empty(np.shape(b))
        for lo in range(0, n, _CHUNK):
            at = max(lo - memory, 0)
            piece = _scan(
                c[at : lo + _CHUNK], b[at : lo + _CHUNK], starts[at : lo + _CHUNK], memory
            )
            y[lo : lo + _CHUNK] = piece[lo - at :]
        return y
    c = np.array(c, dtype=np.float64)
    y = np.array(b, dtype=np.float64)
    c[starts] = 0.0
    shift = 1
    while shift < min(n, memory):
        y[shift:] += c[shift:, :, None] * y[:-shift]
        c[shift:] *= c[:-shift].copy()
        shift *= 2
    return y


def _unsorted(values, order):
    """Rows of ``values`` (in ``order``) back in the input's order (None: they are)."""
    if order is None:
        return values
    out = np.empty_like(values)
    out[order] = values
    return out


def _decide(proba, starts, margin):
    """Class indices of sorted rows (-1: no state) with hysteresis: a track keeps
    its class until another's probability exceeds it by ``margin``, as
    :meth:`TrackStateClassifier.update` decides; ``margin == 0``: the argmax."""
    known = np.isfinite(proba).all(axis=1)
    top = np.where(known, np.argmax(np.nan_to_num(proba, nan=-1.0), axis=1), -1)
    if margin == 0 or not len(proba):
        return top
    # sequential by nature; plain Python over lists costs ~0.3 us a row
    out, cur = [], -1
    for row, best, start in zip(proba.tolist(), top.tolist(), starts.tolist(), strict=True):
        if start:
            cur = -1
        if best >= 0 and (cur < 0 or row[best] > row[cur] + margin):
            cur = best
        out.append(cur if best >= 0 else -1)
    return np.array(out, dtype=np.intp)


def _forward_filter(likelihood, starts, switch_probability):
    """:class:`CrossingStateFilter`'s forward filter of sorted rows (NaN rows: no
    evidence, the belief carries over as it is, where the filter applies its
    transition; no belief before a track's first evidence),
    as a parallel scan of its linear, unnormalised form ``a[t] = diag(p[t]) T a[t-1]``.

    The normalised belief forgets its start geometrically (Birkhoff's contraction
    of the positive matrix ``T``), so products are taken over a bounded reach, the
    rows beyond which change nothing at float64 precision.
    """
    n, k = likelihood.shape
    s = switch_probability
    T = np.full((k, k), s / (k - 1))
    np.fill_diagonal(T, 1 - s)
    known = ~np.isnan(likelihood).all(axis=1)
    # a row without evidence leaves the belief as it is
    M = np.where(known[:, None, None], np.nan_to_num(likelihood)[:, :, None] * T, np.eye(k))
    ratio = (s / (k - 1)) / (1 - s)
    contraction = (1 - np.sqrt(ratio * ratio)) / (1 + np.sqrt(ratio * ratio))
    reach = int(np.ceil(np.log(_NEGLIGIBLE) / np.log(contraction))) + 1
    row_start = np.maximum.accumulate(np.where(starts, np.arange(n), 0))
    P = _matrix_scan(M, row_start, reach)
    belief = P.sum(axis=2)  # P @ 1: from the uniform belief (T @ 1 = 1)
    belief /= belief.sum(axis=1, keepdims=True)
    seen = np.maximum.accumulate(np.where(known, np.arange(n), -1)) >= row_start
    belief[~seen] = np.nan
    return belief


def _matrix_scan(M, row_start, reach):
    """Prefix products ``M[t] @ M[t-1] @ ... @ M[track start]`` (each scaled to sum
    1), over at most ``reach`` rows, in cache-sized pieces."""
    n = len(M)
    if n > _CHUNK + reach:
        P = np.empty_like(M)
        for lo in range(0, n, _CHUNK):
            at = max(lo - reach, 0)
            piece = _matrix_scan(M[at : lo + _CHUNK], row_start[at : lo + _CHUNK] - at, reach)
            P[lo : lo + _CHUNK] = piece[lo - at :]
        return P
    k = M.shape[1]
    # (k, k, n): a k x k product is k**3 products of whole rows, cheaper than n tiny ones
    P = np.ascontiguousarray((M / M.sum(axis=(1, 2), keepdims=True)).transpose(1, 2, 0))
    covered = np.arange(n) - np.maximum(row_start, 0)  # earlier rows of the same track
    shift = 1
    while shift < min(n, reach):
        # Hillis-Steele: row t takes in the rows shift back when they are of its track
        new, old = P[:, :, shift:], P[:, :, :-shift]
        product = np.zeros_like(new)
        for i, j, m in _product_indices(k):
            product[i, j] += new[i, m] * old[m, j]
        product /= product.sum(axis=(0, 1))
        same = covered[shift:] >= shift
        P[:, :, shift:] = np.where(same, product, new)
        shift *= 2
    return P.transpose(2, 0, 1)


def _product_indices(k):
    """The ``(i, j, m)`` terms of a k x k matrix product."""
    return [(i, j, m) for i in range(k) for j in range(k) for m in range(k)]


def track_table(model, tracks, frames, proba, classes, table, keypoints):
    """The input table of a fitted :class:`TrackStateClassifier` from per-pose output.

    ``proba`` has a column per ``classes``; the box is ``table``'s box columns when
    it has them, else the box of its ``keypoints`` (:meth:`TableKeypoints.boxes`).
    """
    wanted = [str(c) for c in model.classes]
    have = [str(c) for c in classes]
    if set(wanted) - set(have):
        raise ValueError(
            f"the track model reads the probabilities of {wanted}; the per-pose model gives "
            f"{have} (use the HMM smoother instead)."
        )
    rows = {model.track: np.asarray(tracks), model.frame: np.asarray(frames)}
    for c in wanted:
        rows[f"p_{c}"] = proba[:, have.index(c)]
    if model.box is not None:
        box = [str(c) for c in model.box]
        if all(c in table.columns for c in box):
            values = table[box].to_numpy(dtype=np.float64, na_value=np.nan)
        else:
            values = keypoints.boxes()
        rows.update(zip(box, values.T, strict=True))
    return pd.DataFrame(rows)


def track_states(model, rows):
    """Probabilities, classes (None: no state) and evidence ages of the rows of a
    track table (:func:`track_table`) by a fitted :class:`TrackStateClassifier`,
    from one pass over its features."""
    return model._states(rows)


def _frame_number(frame, track_id):
    """One frame number of :meth:`TrackStateClassifier.update`, as an int."""
    value = float(frame)
    if not value.is_integer():
        raise ValueError(f"track {track_id!r}: frame {frame!r} is not an integer frame number.")
    return int(value)


class TrackStateClassifier(ClassifierMixin, BaseEstimator):
    """Causal crossing-state classifier of pedestrian tracks.

    At each frame it reads only the current and past frames of one track:
    the per-pose class probabilities of any per-pose model (the ``p_*``
    columns of ``skcross predict``), averaged over several horizons, and
    the box kinematics: lateral speed and the rate of change of the box
    height, both relative to the box height and per frame (a gap of missing
    frames divides the displacement, so a gap is not read as motion), the
    box's aspect ratio (width / height, averaged over the same horizons: a
    walker's legs spread the box), and the number of frames since the last
    usable pose. The box's position in the image is not a feature: by
    grouped CV on the JAAD train tracks it lowered balanced accuracy (the
    sides of one camera's road say little about another's). A multinomial logistic
    regression maps these features to C / NC / LONG probabilities. The
    features are exponentially weighted moving averages (EWMAs) in frame
    time, so :meth:`update` (one frame at a time, bounded memory) gives the
    numbers of :meth:`predict_proba`.

    No evidence is said honestly. A frame without a usable pose (NaN
    probabilities) adds nothing, and every frame without one pulls the
    averages toward the prior (half-life ``evidence_half_life``); the output
    is mixed with the prior by the same half-life of the evidence's age (the
    frames since the last usable pose, :meth:`evidence_age`), and after
    ``max_evidence_age`` frames without a usable pose there is no state
    (NaN), as there is none before a track's first usable pose. The prior is
    uniform (the model is fitted with balanced class weights) or, with
    ``class_weight=None``, the training frequencies.

    The built-in model (:func:`load_track_model`) has its parameters chosen
    by grouped cross-validation by video on the real JAAD train tracks
    (``python -m skcross.tracking.build_track_model``); the points of that
    grid with box features score within 0.01 of each other, and the
    defaults here are one of them.

    Parameters
    ----------
    track : str, default="track"
        Column of track ids (one pedestrian each).
    frame : str, default="frame"
        Column of integer frame numbers.
    classes : sequence of str, default=("C", "NC", "LONG")
        The per-pose model's classes: the input columns are ``p_<class>``.
    box : sequence of 4 str or None, default=("xtl", "ytl", "xbr", "ybr")
        Box columns (left, top, right, bottom, pixels); None: no kinematics.
        A row with a NaN box has no kinematic observation.
    half_lives : tuple of float, default=(1, 4, 16, 64)
        Horizons (frames) of the EWMAs of probabilities and kinematics.
    evidence_half_life : float, default=15
        Frames without a usable pose that halve the evidence.
    max_evidence_age : int, default=60
        Frames since the last usable pose after which there is no state.
    max_box_gap : int, default=10
        Boxes further apart than this many frames give no speed.
    switch_probability : float or None, default=0.02
        The logistic regression's probabilities go through
        :class:`CrossingStateFilter`'s forward filter with this switch
        probability (fewer label switches on constant stretches), before the
        mix with the prior; a frame without state leaves its belief as it is.
        None: no filter.
    aspect : bool, default=True
        Use the box's aspect ratio (needs ``box``).
    decision_margin : float, default=0.0
        Hysteresis of :meth:`predict`: a track keeps its class until another
        class's probability exceeds the kept one's by this much (fewer label
        switches; 0: the most probable class). :meth:`predict_proba` is not
        changed by it.
    C : float, default=0.1
        Inverse regularisation of the logistic regression.
    class_weight : "balanced" or None, default="balanced"
        Class weights of the fit (the real classes are unbalanced).

    Attributes
    ----------
    classes_ : ndarray of str
        Output classes (sorted).
    coef_ : ndarray of shape (n_classes, n_features)
        Weights on the standardised features.
    intercept_ : ndarray of shape (n_classes,)
    prior_ : ndarray of shape (n_classes,)
        The belief without evidence.
    feature_names_ : list of str
        Names of the track features.
    n_unlabelled_ : int
        Training rows without a label (used as context only).
    n_no_state_ : int
        Labelled training rows without a state (no evidence), not fitted on.
    states_ : dict
        Per-track state of :meth:`update` (bounded: a fixed number of values).

    Examples
    --------
    A track standing (NC probabilities, still box), then walking across
    (C probabilities, box moving sideways):

    >>> import numpy as np, pandas as pd
    >>> from skcross.tracking import TrackStateClassifier
    >>> n = 40
    >>> def track(i, label, p, speed):
    ...     x = 100 + speed * np.arange(n)
    ...     return pd.DataFrame({"track": i, "frame": np.arange(n), "p_C": p[0],
    ...         "p_NC": p[1], "p_LONG": p[2], "xtl": x, "ytl": 100.0, "xbr": x + 40,
    ...         "ybr": 200.0, "label": label})
    >>> table = pd.concat([track(0, "NC", (0.3, 0.6, 0.1), 0.0),
    ...                    track(1, "C", (0.6, 0.3, 0.1), 2.0),
    ...                    track(2, "LONG", (0.2, 0.2, 0.6), 0.2)], ignore_index=True)
    >>> model = TrackStateClassifier().fit(table, table["label"])
    >>> model.predict(table.iloc[[39, 79, 119]]).tolist()
    ['NC', 'C', 'LONG']

    One frame at a time gives the same numbers:

    >>> rows = table[table.track == 1].to_dict("records")
    >>> online = [model.update(r["track"], [r["p_C"], r["p_NC"], r["p_LONG"]],
    ...           frame=r["frame"], box=[r["xtl"], r["ytl"], r["xbr"], r["ybr"]])
    ...           for r in rows]
    >>> np.allclose(online, model.predict_proba(table[table.track == 1]))
    True
    """

    _parameter_constraints = {
        "track": [str],
        "frame": [str],
        "classes": ["array-like"],
        "box": ["array-like", None],
        "half_lives": ["array-like"],
        "evidence_half_life": [Interval(Real, 0, None, closed="neither")],
        "max_evidence_age": [Interval(Integral, 0, None, closed="left")],
        "max_box_gap": [Interval(Integral, 1, None, closed="left")],
        "switch_probability": [Interval(Real, 0, 1, closed="neither"), None],
        "aspect": ["boolean"],
        "decision_margin": [Interval(Real, 0, 1, closed="left")],
        "C": [Interval(Real, 0, None, closed="neither")],
        "class_weight": [StrOptions({"balanced"}), None],
    }

    def __init__(
        self,
        *,
        track="track",
        frame="frame",
        classes=CLASSES,
        box=BOX_COLUMNS,
        half_lives=(1, 4, 16, 64),
        evidence_half_life=15,
        max_evidence_age=60,
        max_box_gap=10,
        switch_probability=0.02,
        aspect=True,
        decision_margin=0.0,
        C=0.1,
        class_weight="balanced",
    ):
        self.track = track
        self.frame = frame
        self.classes = classes
        self.box = box
        self.half_lives = half_lives
        self.evidence_half_life = evidence_half_life
        self.max_evidence_age = max_evidence_age
        self.max_box_gap = max_box_gap
        self.switch_probability = switch_probability
        self.aspect = aspect
        self.decision_margin = decision_margin
        self.C = C
        self.class_weight = class_weight

    # ---- the input table -------------------------------------------------------

    def _input_classes(self):
        classes = [str(c) for c in self.classes]
        if len(classes) < 2 or len(set(classes)) != len(classes):
            raise ValueError(f"classes must name at least 2 distinct classes; got {classes}.")
        return classes

    def _numeric_columns(self):
        columns = [self.frame, *(f"p_{c}" for c in self._input_classes())]
        if self.box is not None:
            box = [str(c) for c in self.box]
            if len(box) != 4:
                raise ValueError(f"box must name 4 columns (left, top, right, bottom); got {box}.")
            columns += box
        return columns

    def _read(self, X, reset):
        """Tracks, and the numeric columns as floats, of table ``X``."""
        if not isinstance(X, pd.DataFrame):
            raise TypeError(
                f"X must be a DataFrame of track rows (columns {self.track!r}, "
                f"{self._numeric_columns()}); got {type(X).__name__}."
            )
        columns = [self.track, *self._numeric_columns()]
        missing = [c for c in columns if c not in X.columns]
        if missing:
            raise ValueError(
                f"X has no column {', '.join(map(repr, missing))}; a track table needs {columns}."
            )
        values = validate_data(
            self,
            X[columns[1:]],
            reset=reset,
            dtype=np.float64,
            ensure_all_finite="allow-nan",
            ensure_min_samples=0,
        )
        tracks = X[self.track].to_numpy()
        if pd.isna(tracks).any():
            raise ValueError(
                f"Column {self.track!r} has missing values at rows "
                f"{format_rows(np.flatnonzero(pd.isna(tracks)))}."
            )
        frames = values[:, 0]
        if np.isnan(frames).any() or np.any(np.mod(frames, 1) != 0):
            bad = np.flatnonzero(np.isnan(frames) | (np.mod(frames, 1) != 0))
            raise ValueError(
                f"Column {self.frame!r} must hold integer frame numbers; not at rows "
                f"{format_rows(bad)}."
            )
        classes = self._input_classes()
        k = len(classes)
        proba, _ = check_probabilities(values[:, 1 : 1 + k], classes, "X's p_* columns")
        box = values[:, 1 + k :] if self.box is not None else None
        return tracks, frames, proba, box

    # ---- features ---------------------------------------------------------------

    def _feature_names(self):
        names = []
        for h in self.half_lives:
            names += [f"log_p_{c}_hl{h:g}" for c in self._input_classes()]
        names += [f"evidence_hl{h:g}" for h in self.half_lives]
        if self.box is not None:
            for h in self.half_lives:
                names += [f"abs_mean_vx_hl{h:g}", f"mean_abs_vx_hl{h:g}", f"mean_vs_hl{h:g}"]
            if self.aspect:
                names += [f"mean_log_aspect_hl{h:g}" for h in self.half_lives]
        return [*names, "log1p_evidence_age", "log1p_track_age"]

    def _recurrences(self):
        """Per-frame decays of the EWMAs: (d per half-life, r per frame without evidence)."""
        half_lives = np.asarray(self.half_lives, dtype=np.float64)
        if half_lives.ndim != 1 or len(half_lives) == 0 or (half_lives <= 0).any():
            raise ValueError(f"half_lives must be positive frame counts; got {self.half_lives}.")
        return _decay(half_lives), _decay(self.evidence_half_life)

    def _memory(self):
        d, r = self._recurrences()
        return int(np.ceil(np.log(_NEGLIGIBLE) / np.log(max(d.max(), r)))) + 1

    def _features(self, tracks, frames, proba, box):
        """Feature rows in input order, and each row's evidence age (NaN: none yet)."""
        features, age, order, _ = self._sorted_features(tracks, frames, proba, box)
        return _unsorted(features, order), _unsorted(age, order)

    def _sorted_features(self, tracks, frames, proba, box):
        """Features and evidence ages in track then frame order; that order (None:
        the input's) and the first row of each track."""
        n, k = proba.shape
        code = pd.factorize(tracks)[0]
        order = frame_order(code, tracks, frames, n)
        # rows already in track and frame order (the usual case) are not copied
        in_order = bool(np.array_equal(order, np.arange(n)))
        if not in_order:
            code, frames, proba = code[order], frames[order], proba[order]
            box = None if box is None else box[order]
        f, p = frames, proba
        d, r = self._recurrences()
        starts = np.r_[True, code[1:] != code[:-1]] if n else np.zeros(0, dtype=bool)
        start_row = np.maximum.accumulate(np.where(starts, np.arange(n), 0))
        gap = np.r_[0.0, np.diff(f)] if n else np.zeros(0)
        usable = ~np.isnan(p).all(axis=1)
        prior_in = np.full(k, 1.0 / k)

        # frames without evidence pull toward the prior: c = r**(gap - 1) * (d or r)
        idle = r ** np.maximum(gap - 1, 0)
        c = idle[:, None] * np.where(usable[:, None], d[None, :], r)
        dev = np.where(usable[:, None], p - prior_in, 0.0)
        m = len(d)
        # (n, m, k + 1): the probabilities' deviations and the evidence weight, per horizon
        b = np.empty((n, m, k + 1))
        b[:, :, :k] = (1 - d)[None, :, None] * dev[:, None, :]
        b[:, :, k] = (1 - d)[None, :] * usable[:, None]
        y = _scan(c, b, starts, self._memory())
        # a convex mix of probabilities and the prior: in (0, 1]; the floor guards log
        mean_p = np.maximum(prior_in + y[:, :, :k], 1e-6)
        parts = [np.log(mean_p).reshape(n, -1), y[:, :, k]]

        if box is not None:
            b_ = box
            finite = np.isfinite(b_).all(axis=1) & (b_[:, 3] > b_[:, 1])
            height = np.where(finite, b_[:, 3] - b_[:, 1], np.nan)
            cx = (b_[:, 0] + b_[:, 2]) / 2
            last = np.maximum.accumulate(np.where(finite, np.arange(n), -1)) if n else finite
            prev = np.r_[-1, last[:-1]] if n else last
            prev = np.where(prev >= start_row, prev, -1)
            box_gap = np.where(prev >= 0, f - f[np.maximum(prev, 0)], np.inf)
            seen = finite & (prev >= 0) & (box_gap <= self.max_box_gap)
            j = np.maximum(prev, 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                mean_h = (height + height[j]) / 2
                vx = np.where(seen, (cx - cx[j]) / box_gap / mean_h, 0.0)
                vs = np.where(seen, np.log(height / height[j]) / box_gap, 0.0)
            kin = np.stack([vx, np.abs(vx), vs], axis=1)
            ck = idle[:, None] * np.where(seen[:, None], d[None, :], r)
            bk = (1 - d)[None, :, None] * np.where(seen[:, None], kin, 0.0)[:, None, :]
            yk = _scan(ck, bk, starts, self._memory())
            yk[:, :, 0] = np.abs(yk[:, :, 0])
            parts.append(yk.reshape(n, -1))
            if self.aspect:  # a weighted mean of the log aspect ratio over the boxes seen
                wide = finite & (b_[:, 2] > b_[:, 0])
                with np.errstate(invalid="ignore", divide="ignore"):
                    log_aspect = np.where(wide, np.log((b_[:, 2] - b_[:, 0]) / height), 0.0)
                ca = idle[:, None] * np.where(wide[:, None], d[None, :], r)
                ba = np.empty((n, m, 2))
                ba[:, :, 0] = (1 - d)[None, :] * log_aspect[:, None]
                ba[:, :, 1] = (1 - d)[None, :] * wide[:, None]
                ya = _scan(ca, ba, starts, self._memory())
                with np.errstate(invalid="ignore", divide="ignore"):
                    mean_aspect = np.where(
                        ya[:, :, 1] > _SEEN_WEIGHT, ya[:, :, 0] / ya[:, :, 1], _LOG_ASPECT
                    )
                parts.append(mean_aspect)

        age = sorted_evidence_age(f, usable, start_row)
        track_age = f - f[start_row]
        parts.append(np.log1p(np.nan_to_num(age, nan=0.0))[:, None])
        parts.append(np.log1p(np.minimum(track_age, _AGE_CAP))[:, None])
        features = np.concatenate(parts, axis=1)
        return features, age, None if in_order else order, starts

    # ---- fit / predict ------------------------------------------------------------

    def fit(self, X, y):
        """Fit on a table of track rows and their labels.

        Parameters
        ----------
        X : DataFrame
            Rows of tracks, in any order: ``track``, ``frame``, ``p_<class>``
            and the ``box`` columns.
        y : array-like of shape (n_rows,)
            Labels; a missing label (None / NaN) makes a context-only row.

        Returns
        -------
        self : TrackStateClassifier
            The fitted model.
        """
        from sklearn.linear_model import LogisticRegression

        self._validate_params()
        tracks, frames, proba, box = self._read(X, reset=True)
        y = np.asarray(y, dtype=object)
        if y.shape != (len(tracks),):
            raise ValueError(f"y must have one label per row of X ({len(tracks)},); got {y.shape}.")
        features, ages = self._features(tracks, frames, proba, box)
        labelled = ~pd.isna(y)
        state = labelled & (ages <= self.max_evidence_age)
        if not state.any():
            raise ValueError("No labelled row of X has a usable pose in its evidence horizon.")
        self.n_unlabelled_ = int((~labelled).sum())
        self.n_no_state_ = int((labelled & ~state).sum())
        Z = features[state]
        self.mean_ = Z.mean(axis=0)
        self.scale_ = Z.std(axis=0)
        # a constant feature (its spread rounding noise) is not scaled up
        self.scale_[self.scale_ <= 1e-12 * np.maximum(np.abs(self.mean_), 1.0)] = 1.0
        labels = y[state].astype(str)
        model = LogisticRegression(C=self.C, class_weight=self.class_weight, max_iter=2000)
        model.fit((Z - self.mean_) / self.scale_, labels)
        self.classes_ = model.classes_
        self.coef_ = model.coef_
        self.intercept_ = model.intercept_
        if self.class_weight == "balanced":
            self.prior_ = np.full(len(self.classes_), 1.0 / len(self.classes_))
        else:
            self.prior_ = np.array([(labels == c).mean() for c in self.classes_])
        self.feature_names_ = self._feature_names()
        return self

    def _output(self, features, ages, starts):
        """Probabilities from sorted feature rows and evidence ages (NaN: no state)."""
        z = (features - self.mean_) / self.scale_ @ self.coef_.T + self.intercept_
        z -= z.max(axis=1, keepdims=True)
        p = np.exp(z)
        p /= p.sum(axis=1, keepdims=True)
        state = ages <= self.max_evidence_age
        if self.switch_probability is not None:
            p = _forward_filter(
                np.where(state[:, None], p, np.nan), starts, self.switch_probability
            )
        weight = 0.5 ** (np.nan_to_num(ages, nan=0.0) / self.evidence_half_life)
        p = weight[:, None] * p + (1 - weight[:, None]) * self.prior_
        p[~state] = np.nan
        return p

    def predict_proba(self, X):
        """Class probabilities of every row (NaN: no state).

        Parameters
        ----------
        X : DataFrame
            Rows of tracks, in any order (see :meth:`fit`).

        Returns
        -------
        ndarray of shape (n_rows, n_classes)
            Columns in the order of :attr:`classes_`, rows in the order of
            ``X``; NaN before a track's first usable pose and more than
            ``max_evidence_age`` frames after its last one.
        """
        return self._states(X)[0]

    def _states(self, X):
        """Probabilities, classes (None: no state) and evidence ages of the rows of
        ``X``, in its order, from one pass over the features."""
        check_is_fitted(self)
        features, ages, order, starts = self._sorted_features(*self._read(X, reset=False))
        proba = self._output(features, ages, starts)
        index = _decide(proba, starts, self.decision_margin)
        labels = np.full(len(proba), None, dtype=object)
        labels[index >= 0] = self.classes_[index[index >= 0]]
        return _unsorted(proba, order), _unsorted(labels, order), _unsorted(ages, order)

    def predict(self, X):
        """Class of every row; None where there is no state.

        Parameters
        ----------
        X : DataFrame
            Rows of tracks, in any order (see :meth:`fit`).

        Returns
        -------
        ndarray of object, shape (n_rows,)
            Classes of :attr:`classes_`, None for a row without state: the
            most probable class, or with ``decision_margin`` the track's
            previous class until another one is more probable by that margin.
        """
        return self._states(X)[1]

    def evidence_age(self, X):
        """Count the frames since each row's track last had a usable pose (NaN: none yet).

        Parameters
        ----------
        X : DataFrame
            Rows of tracks, in any order (see :meth:`fit`).

        Returns
        -------
        ndarray of float, shape (n_rows,)
            0 on a row with a usable pose; NaN before a track's first one.

        Examples
        --------
        >>> import numpy as np, pandas as pd
        >>> from skcross.tracking import load_track_model
        >>> none = [np.nan, np.nan]
        >>> rows = pd.DataFrame({"track": 1, "frame": [0, 1, 2, 5],
        ...     "p_C": [np.nan, 0.6, *none], "p_NC": [np.nan, 0.3, *none],
        ...     "p_LONG": [np.nan, 0.1, *none], "xtl": 0.0, "ytl": 0.0, "xbr": 40.0,
        ...     "ybr": 100.0})
        >>> load_track_model().evidence_age(rows).tolist()
        [nan, 0.0, 1.0, 4.0]
        """
        check_is_fitted(self)
        return self._features(*self._read(X, reset=False))[1]

    # ---- online -------------------------------------------------------------------

    def update(self, track_id, proba_row, *, frame=None, box=None):
        """Classify one new frame of one track (online use, bounded memory).

        The same numbers as :meth:`predict_proba` on the track's rows so far.
        A track's state is a fixed number of values, whatever its length.

        Parameters
        ----------
        track_id : hashable
            The track; a new id starts a new track.
        proba_row : array-like of shape (n_input_classes,)
            The per-pose probabilities, in the order of ``classes`` (all NaN:
            no usable pose).
        frame : int, optional
            The frame number; default the track's previous frame + 1. Frames
            must increase within a track.
        box : array-like of 4 floats, optional
            The box (None or NaN: no box).

        Returns
        -------
        ndarray of shape (n_classes,)
            Probabilities in the order of :attr:`classes_` (NaN: no state);
            ``states_[track_id]["age"]`` is the evidence age (frames since
            the track's last usable pose; NaN: none yet) and
            ``states_[track_id]["state"]`` the class :meth:`predict` gives
            (None: no state).
        """
        if not hasattr(self, "states_"):
            self.reset()
        o = self._online
        k, m, u = o["k"], o["m"], o["u"]
        # plain Python floats: a few dozen of them cost less than numpy calls
        try:
            values = proba_row.tolist() if isinstance(proba_row, np.ndarray) else proba_row
            row = [float(v) for v in values]
        except (TypeError, ValueError):
            row = None
        if row is None or len(row) != k:
            raise ValueError(f"proba_row must be one row of {k}; got shape {np.shape(proba_row)}.")
        missing = [v != v for v in row]
        usable = not all(missing)
        if usable and (
            any(missing) or min(row) < 0 or max(row) > 1 or abs(sum(row) - 1) > SUM_TOLERANCE
        ):
            raise ValueError(
                f"proba_row of track {track_id!r} is not probabilities (finite, in [0, 1], "
                f"summing to 1, or all NaN for an unusable frame): {row}."
            )
        s = self.states_.get(track_id)
        if s is None:
            f = 0 if frame is None else _frame_number(frame, track_id)
            s = {"first": f, "frame": f, "y": [0.0] * (m * (k + 1)), "yk": [0.0] * (3 * m),
                 "ya": [0.0] * (2 * m), "usable": None, "box": None, "age": math.nan,
                 "state": None}  # fmt: skip
            self.states_[track_id] = s
            idle = 1.0
        else:
            f = s["frame"] + 1 if frame is None else _frame_number(frame, track_id)
            if f <= s["frame"]:
                raise ValueError(
                    f"track {track_id!r}: frame {f} does not follow its last frame "
                    f"{s['frame']}; a track's frames must increase."
                )
            idle = o["r"] ** (f - s["frame"] - 1)
            s["frame"] = f
        y, d, gain, r = s["y"], o["d"], o["gain"], o["r"]
        phi = []
        for j in range(m):
            at = j * (k + 1)
            c = (d[j] if usable else r) * idle
            for i in range(k):
                y[at + i] = c * y[at + i] + (gain[j] * (row[i] - u) if usable else 0.0)
                phi.append(math.log(max(u + y[at + i], 1e-6)))
            y[at + k] = c * y[at + k] + (gain[j] if usable else 0.0)
        phi += [y[j * (k + 1) + k] for j in range(m)]
        if usable:
            s["usable"] = f
        if self.box is not None:
            phi += self._update_box(s, f, box, idle)
        age = math.nan if s["usable"] is None else f - s["usable"]
        s["age"] = age
        if not age <= self.max_evidence_age:
            s["state"] = None
            return np.full(len(self.classes_), np.nan)
        phi += [math.log1p(age), math.log1p(min(f - s["first"], _AGE_CAP))]
        z = [bias + sum(map(operator.mul, w, phi)) for w, bias in zip(o["W"], o["b"], strict=True)]
        top = max(z)
        e = [math.exp(v - top) for v in z]
        total = sum(e)
        p = [v / total for v in e]
        if self.switch_probability is not None:  # CrossingStateFilter's step
            stay, move = 1 - self.switch_probability, self.switch_probability / (len(p) - 1)
            prev = s.get("belief")
            prior = [1 / len(p)] * len(p) if prev is None else prev
            p = [(stay * q + move * (1 - q)) * v for q, v in zip(prior, p, strict=True)]
            total = sum(p)
            p = [v / total for v in p]
            s["belief"] = p
        weight = 0.5 ** (age / self.evidence_half_life)
        p = [weight * v + (1 - weight) * q for v, q in zip(p, o["prior"], strict=True)]
        # predict's decision (_decide): the kept class until another beats it by the margin
        best = max(range(len(p)), key=p.__getitem__)
        kept = s.get("kept", -1)
        if kept < 0 or not self.decision_margin or p[best] > p[kept] + self.decision_margin:
            kept = best
        s["kept"], s["state"] = kept, self.classes_[kept]
        return np.array(p)

    def _update_box(self, s, f, box, idle):
        """One frame's kinematic EWMAs (:meth:`update`); returns their features."""
        o, seen, wide = self._online, False, False
        if box is not None:
            x0, y0, x1, y1 = map(float, box.tolist() if isinstance(box, np.ndarray) else box)
            h = y1 - y0
            if h > 0 and math.isfinite(x0 + x1 + h):
                wide = x1 > x0
                if wide:
                    log_aspect = math.log((x1 - x0) / h)
                cx, last = (x0 + x1) / 2, s["box"]
                if last is not None and f - last[2] <= self.max_box_gap:
                    g = f - last[2]
                    vx = (cx - last[0]) / g / ((h + last[1]) / 2)
                    kin = (vx, abs(vx), math.log(h / last[1]) / g)
                    seen = True
                s["box"] = (cx, h, f)
        yk, phi = s["yk"], []
        for j in range(o["m"]):
            c = (o["d"][j] if seen else o["r"]) * idle
            for i in range(3):
                yk[3 * j + i] = c * yk[3 * j + i] + (o["gain"][j] * kin[i] if seen else 0.0)
            phi += [abs(yk[3 * j]), yk[3 * j + 1], yk[3 * j + 2]]
        if self.aspect:
            ya = s["ya"]
            for j in range(o["m"]):
                c = (o["d"][j] if wide else o["r"]) * idle
                ya[2 * j] = c * ya[2 * j] + (o["gain"][j] * log_aspect if wide else 0.0)
                ya[2 * j + 1] = c * ya[2 * j + 1] + (o["gain"][j] if wide else 0.0)
                weight = ya[2 * j + 1]
                phi.append(ya[2 * j] / weight if weight > _SEEN_WEIGHT else _LOG_ASPECT)
        return phi

    def _online_constants(self):
        """What :meth:`update` needs, computed once: decays, the folded scaler."""
        check_is_fitted(self)
        d, r = self._recurrences()
        k = len(self._input_classes())
        W = self.coef_ / self.scale_
        return {
            "d": d.tolist(),
            "gain": (1 - d).tolist(),
            "r": float(r),
            "k": k,
            "m": len(d),
            "u": 1.0 / k,
            "W": W.tolist(),
            "b": (self.intercept_ - W @ self.mean_).tolist(),
            "prior": np.asarray(self.prior_, dtype=float).tolist(),
        }

    def reset(self):
        """Forget every track's online state (:attr:`states_`).

        Returns
        -------
        self : TrackStateClassifier
            The model, with no track state.
        """
        self._online = self._online_constants()
        self.states_ = {}
        return self
