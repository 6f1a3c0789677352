"""Convert poses between keypoint layouts."""

import dataclasses

import numpy as np

from ._input import TableKeypoints, flatten_pose_array, missing_columns_error, read_keypoints
from ._layouts import STABLE_KEYPOINTS, layout_columns, looks_like_layout
from ._rules import HIPS, missing_keypoints

__all__ = ["convert_layout"]


def _keypoints(X, resolved):
    """``X`` (poses of layout ``resolved``) as :class:`TableKeypoints`: a DataFrame read
    by :func:`read_keypoints`, its column names through the alias table."""
    source = resolved.layout
    if isinstance(X, TableKeypoints):
        return X
    if hasattr(X, "iloc"):
        canonical = [resolved.canonical.get(c, c) for c in X.columns]
        absent = [c for c in resolved.xy if c not in set(canonical)]
        if absent:
            raise missing_columns_error(source, absent, canonical)
        keypoints = read_keypoints(X.set_axis(canonical, axis=1), resolved)
        return dataclasses.replace(keypoints, names=X.columns)
    values = np.asarray(flatten_pose_array(X, source), dtype=np.float64)
    if values.ndim != 2 or values.shape[1] not in source.widths():
        raise ValueError(
            f"Poses in layout {source.name!r} ({source.n_keypoints} keypoints) must "
            f"have {source.widths()[0]} or {source.widths()[1]} columns; got shape "
            f"{values.shape}."
        )
    n, k = values.shape[0], source.n_keypoints
    channels = values.shape[1] // k  # 2, or 3 with confidences
    cube = np.full((n, k, 3), np.inf)
    cube[:, :, :channels] = values.reshape(n, k, channels)
    return TableKeypoints(resolved, cube, np.full(k, channels == 3))


def convert_layout(X, source, target):
    """Re-express poses of layout ``source`` in layout ``target``.

    Keypoints are matched by name. A keypoint ``target`` has and ``source``
    lacks is derived when it is a midpoint: ``neck`` from the shoulders
    (COCO-17 -> COCO-18), ``mid_hip``/``hip`` from the hips; its confidence is
    the lower of the two and it is missing (NaN, confidence 0) when either
    is. Keypoints that cannot be derived (e.g. feet for COCO-18 -> BODY_25)
    raise a ``ValueError``.

    Parameters
    ----------
    X : array-like or DataFrame
        Poses in ``source``: 2-D ``(n, K*2)`` / ``(n, K*3)``, 3-D
        ``(n, K, 2|3)``, or a DataFrame with ``<kp>_x``, ``<kp>_y`` (and
        ``<kp>_c``) columns.
    source, target : str or KeypointLayout
        Layouts, e.g. ``"body25"`` and ``"coco18"``.

    Returns
    -------
    ndarray or DataFrame
        The same kind as ``X`` (a 3-D array stays 3-D): for a DataFrame,
        its other columns are kept in front of the target's keypoint
        columns. Confidences are kept when ``X`` has them: a DataFrame with
        only some ``<kp>_c`` columns comes back with the confidences of those
        keypoints (and of midpoints derived from one of them), no other.
        Column names are read through the alias table
        (``left_shoulder_x`` is ``l_shoulder_x``, ``<kp>_score`` is ``<kp>_c``).

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import convert_layout, get_layout
    >>> coco17 = np.zeros((1, 17, 3))
    >>> coco17[0, 5] = [110.0, 50.0, 0.9]  # l_shoulder
    >>> coco17[0, 6] = [90.0, 52.0, 0.7]  # r_shoulder
    >>> coco18 = convert_layout(coco17, "coco17", "coco18")
    >>> coco18.shape
    (1, 18, 3)
    >>> coco18[0, get_layout("coco18").index("neck")].round(2).tolist()
    [100.0, 51.0, 0.7]
    """
    return _converted(X, layout_columns(source), layout_columns(target))


def _converted(X, resolved, made_columns, needed=None):
    """:func:`convert_layout` from and to the layouts resolved (:class:`LayoutColumns`);
    :class:`TableKeypoints` come back as such. With ``needed`` (target keypoint names),
    a target keypoint outside it that cannot be made is missing instead of an error."""
    keypoints = _keypoints(X, resolved)
    source, target = resolved.layout, made_columns.layout
    cube, has_conf = keypoints.values, keypoints.has_confidence  # has_conf: (K,) bool
    present = {name: j for j, name in enumerate(source.keypoints)}
    # midpoints a target may need: the neck by the source's own rule (neck_from),
    # the mid-hip (mid_hip, Halpe's hip) from the two hips
    hips = tuple(STABLE_KEYPOINTS[i] for i in HIPS)
    derived = {"mid_hip": hips, "hip": hips}
    if source.neck_from:
        derived["neck"] = source.neck_from
    cannot = [
        kp
        for kp in target.keypoints
        if kp not in present and not set(derived.get(kp, ("?",))) <= set(present)
    ]
    unread = set() if needed is None else set(cannot) - set(needed)
    cannot = [kp for kp in cannot if kp not in unread]
    if cannot:
        raise ValueError(
            f"Cannot convert layout {source.name!r} to {target.name!r}: "
            f"{source.name!r} has no {cannot} and they cannot be derived."
        )
    out = np.empty((cube.shape[0], target.n_keypoints, 3))
    known = np.empty(target.n_keypoints, dtype=bool)  # has a confidence
    for j, kp in enumerate(target.keypoints):
        if kp in unread:  # the model does not read it: missing (NaN, confidence 0)
            out[:, j] = (np.nan, np.nan, 0.0)
            known[j] = has_conf.any()
            continue
        if kp in present:
            out[:, j] = cube[:, present[kp]]
            known[j] = has_conf[present[kp]]
            continue
        sources = [present[name] for name in derived[kp]]
        a, b = (cube[:, i] for i in sources)
        conf = np.minimum(a[:, 2], b[:, 2])  # inf where neither has one
        # missing when either source is (a keypoint at (0, 0) without confidence too)
        missing = missing_keypoints(a[:, :2], a[:, 2]) | missing_keypoints(b[:, :2], b[:, 2])
        xy = (a[:, :2] + b[:, :2]) / 2
        xy[missing | np.isnan(xy).any(axis=1)] = np.nan
        out[:, j, :2] = xy
        out[:, j, 2] = np.where(missing, 0.0, conf)
        known[j] = has_conf[sources].any()
    if keypoints.names is None:  # an array
        if not has_conf.all():
            out = out[:, :, :2]
        return out if np.ndim(X) == 3 else out.reshape(len(out), -1)
    width = np.where(known, 3, 2)  # x, y and a confidence where the poses have one
    names = [c for kp, w in zip(target.keypoints, width, strict=True)
             for c in made_columns.channels[kp][:w]]  # fmt: skip
    made, own = set(names), set(resolved.xyc)
    rest = [c for c in keypoints.names if resolved.canonical.get(c, c) not in own]
    # e.g. a COCO-18 table read as COCO-17: its own neck beside the derived one
    clash = [c for c in rest if made_columns.canonical.get(c, c) in made]
    if clash:
        guess = looks_like_layout(keypoints.names)
        raise ValueError(
            f"Cannot convert layout {source.name!r} to {target.name!r}: the DataFrame "
            f"already has the columns {clash[:6]}, which the conversion makes"
            + (
                f"; its columns look like layout {guess!r}: were they given the right layout?"
                if guess != source.name
                else "."
            )
        )
    if isinstance(X, TableKeypoints):
        return TableKeypoints(made_columns, out, known, keypoints.names)
    import pandas as pd

    values = np.hstack([out[:, j, :w] for j, w in enumerate(width)])
    result = pd.concat([X[rest], pd.DataFrame(values, columns=names, index=X.index)], axis=1)
    result.attrs = dict(X.attrs, layout=target.name)
    return result


def in_model_layout(X, layout, model_layout, *, source, model="the model"):
    """``X`` (poses of ``layout``: an array, a DataFrame or :class:`TableKeypoints`) in
    ``model_layout``, the layout the model was trained on (both resolved,
    :func:`~skcross.pose._layouts.layout_columns`): as it is when the two are the same,
    else by :func:`convert_layout`, as the same kind. ``layout`` need only give what a
    skcross model reads, the stable keypoints (:meth:`KeypointLayout.stable_sources`);
    the others it cannot give are missing (a BODY_25 pose has no Halpe-26 ``head``).

    A conversion that cannot be made raises a ``ValueError`` that names ``source``
    (the input, e.g. a file name) and ``model`` (e.g. the model file's name).

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.pose._convert import in_model_layout
    >>> from skcross.pose._layouts import layout_columns
    >>> coco18, body25 = layout_columns("coco18"), layout_columns("body25")
    >>> in_model_layout(np.zeros((1, 36)), coco18, coco18, source="poses.csv").shape
    (1, 36)
    >>> feet = body25.layout.index("l_heel")  # COCO-18 has none: no model reads them
    >>> in_model_layout(np.ones((1, 36)), coco18, body25, source="poses.csv")[0, 2 * feet:][:2]
    array([nan, nan])
    """
    if layout.layout == model_layout.layout:
        return X
    try:
        return _converted(X, layout, model_layout, needed=model_layout.gathered)
    except ValueError as error:
        raise ValueError(
            f"{source}: its {layout.layout.name} poses cannot be brought to the "
            f"{model_layout.layout.name!r} layout {model} was trained on: {error} (a model "
            f"trained on {layout.layout.name} poses takes them as they are)"
        ) from None
