"""A labelled pose table (CSV, Parquet or a DataFrame) as poses, labels and pedestrians.

The one reading of a user's labelled poses: ``skcross train --data`` and
``skcross compare --data`` go through :func:`load_pose_table`, so the API and
the command line keep, drop and refuse the same rows.
"""

from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.utils import Bunch

from .._classes import CLASSES, check_groups, format_names, labelled
from .._io import read_table
from ..pose._input import check_numbers
from ..pose._layouts import (
    available_layouts,
    keypoint_columns,
    layout_columns,
    looks_like_layout,
)
from ._filters import FilterReport

__all__ = ["load_pose_table", "parse_where"]


def parse_where(conditions):
    """``{column: (value, ...)}`` from ``COLUMN=VALUE[,VALUE...]`` texts (``--where``).

    Examples
    --------
    >>> from skcross.datasets._pose_table import parse_where
    >>> parse_where(["split=train", "video=video_0054,video_0066"])
    {'split': ('train',), 'video': ('video_0054', 'video_0066')}
    """
    where = {}
    for text in conditions or ():
        column, sep, values = text.partition("=")
        column = column.strip()
        values = tuple(v.strip() for v in values.split(",") if v.strip())
        if not sep or not column or not values:
            raise ValueError(
                f"--where {text!r}: expected COLUMN=VALUE (or COLUMN=VALUE,VALUE), "
                "e.g. --where split=train."
            )
        if column in where:
            raise ValueError(
                f"--where names the column {column!r} twice; give its values once, "
                f"comma-separated (--where {column}=A,B)."
            )
        where[column] = values
    return where


def _source_name(data):
    return str(data) if isinstance(data, (str, Path)) else "the pose table"


def _table_layout(frame, layout, source):
    """The layout of ``frame``'s keypoint columns, resolved (its ``LayoutColumns``):
    ``layout``, or the one its columns name."""
    found = looks_like_layout(frame.columns) if layout is None else layout
    if found is None:
        raise ValueError(
            f"{source} is not a pose table: it has no keypoint columns (<keypoint>_x, "
            f"<keypoint>_y, optionally <keypoint>_c, for a layout among "
            f"{', '.join(available_layouts())}); its columns are "
            f"{format_names(map(str, frame.columns), 10)}."
        )
    return layout_columns(found)


def _keep_where(frame, where, report, source):
    """The rows of ``frame`` whose ``where`` columns (read as text) hold one of their values."""
    keep = np.ones(len(frame), dtype=bool)
    for column, values in where.items():
        if column not in frame:
            raise ValueError(
                f"{source} has no column {column!r} to select rows by (--where / where=); "
                f"its columns are {format_names(map(str, frame.columns), 12)}."
            )
        values = (values,) if isinstance(values, str) or np.isscalar(values) else tuple(values)
        text = frame[column].astype(str).where(frame[column].notna())
        chosen = text.isin([str(v) for v in values]).to_numpy()
        if not chosen.any():
            found = sorted(text.dropna().unique().tolist())[:10]
            raise ValueError(
                f"{source}: no row has {column} in {list(map(str, values))}; the column holds "
                f"{found}."
            )
        report.remove(f"{column} not in {','.join(map(str, values))}", (keep & ~chosen).sum())
        keep &= chosen
    return keep


def load_pose_table(
    data,
    *,
    label_column="label",
    group_column="ped_id",
    layout=None,
    where=None,
    as_frame=False,
    source=None,
):
    """Poses, labels and pedestrians of a labelled pose table, ready for a model.

    Reads any tidy pose table: ``<kp>_x, <kp>_y[, <kp>_c]`` columns of one
    layout, a label column and a pedestrian column, such as the shared JAAD
    AlphaPose set (``label_paper``, ``ped_id``, ``split``) or a ``skcross
    data jaad`` / ``data synth`` output. Rows, in order:

    1. ``where`` keeps the rows whose column holds one of the given values
       (compared as text), e.g. ``where={"split": "train"}``;
    2. rows whose label is missing or empty (a mapping that leaves the row
       out, as the JAAD set's ``label_paper``) are dropped.

    Each step is counted in a :class:`FilterReport`. The labels are not
    checked against the classes here: :func:`~skcross.models.train_model`
    and :func:`~skcross.model_selection.compare_models` do that.

    Parameters
    ----------
    data : str, Path or DataFrame
        A CSV or Parquet file, or the table itself.
    label_column : str, default="label"
        Column of the crossing states (e.g. ``"label_paper"``).
    group_column : str or None, default="ped_id"
        Column of the pedestrian of each pose, for grouped splits; None for
        no pedestrians.
    layout : str or KeypointLayout, optional
        Keypoint layout of the table; default the layout its columns name
        (e.g. ``"halpe26"`` for the JAAD AlphaPose set).
    where : dict, optional
        ``{column: value or list of values}``: keep only those rows.
    as_frame : bool, default=False
        Return a :class:`~sklearn.utils.Bunch` instead of ``(X, y, groups)``.
    source : str, optional
        How messages name the table; default its path, or "the pose table".

    Returns
    -------
    X : DataFrame
        The keypoint columns of the kept rows (their index is the table's:
        rows of the file, from 0), which skcross's pipelines read by name;
        ``X.attrs`` holds ``"layout"`` and ``"filter_report"``. Only when
        ``as_frame=False``.
    y : ndarray of object
        Labels. Only when ``as_frame=False``.
    groups : ndarray or None
        Pedestrian of each pose (None when ``group_column`` is None). Only
        when ``as_frame=False``.
    data : :class:`~sklearn.utils.Bunch`
        Only when ``as_frame=True``, as :func:`load_synthetic` gives:
        ``data`` (X), ``target`` (Series of labels), ``groups`` (Series or
        None), ``frame`` (every column of the kept rows), ``feature_names``,
        ``target_names`` (the crossing states found, in C, NC, LONG order,
        then any other label), ``layout``, ``filter_report`` and ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the table has no keypoint columns (naming its columns), lacks the
        keypoints the 9 stable keypoints are made of, the label, pedestrian
        or a ``where`` column (naming it and the columns there are), holds a
        non-number in a keypoint column (naming the rows), or no row is left.

    See Also
    --------
    filter_poses : The paper's box-width and confidence filters on the result.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from skcross.datasets import load_pose_table, make_crossing_poses
    >>> data = make_crossing_poses(9, random_state=0, as_frame=True)
    >>> table = data.frame.assign(split=["train"] * 6 + ["val"] * 3)
    >>> table.loc[0, "label"] = None  # the mapping left this row out
    >>> X, y, groups = load_pose_table(table, where={"split": "train"})
    >>> X.shape, X.attrs["layout"]
    ((5, 54), 'coco18')
    >>> print(X.attrs["filter_report"])
    9 poses
      - 3 removed: split not in train
      - 1 removed: no label in 'label'
      = 5 kept (C 1, NC 2, LONG 2)
    """
    source = source or _source_name(data)
    frame = read_table(data, "pose table") if isinstance(data, (str, Path)) else data
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"data must be a path or a DataFrame; got {type(data).__name__}.")
    if frame.empty:
        raise ValueError(f"{source} holds no poses (only a header).")
    resolved = _table_layout(frame, layout, source)
    shown = format_names(map(str, frame.columns), 12)
    for what, column, option in (
        ("label", label_column, "--label-column / label_column="),
        ("pedestrian", group_column, "--group-column / group_column="),
    ):
        if column is not None and column not in frame:
            raise ValueError(
                f"{source} has no {what} column {column!r} (set {option}); its columns are {shown}."
            )
    spec = resolved.layout
    absent = [
        name for kp in resolved.gathered for name in resolved.channels[kp][:2] if name not in frame
    ]
    if absent:
        raise ValueError(
            f"{source} lacks the {spec.name} keypoint columns {absent}; a pose table needs "
            "<keypoint>_x, <keypoint>_y (and optionally <keypoint>_c) columns for "
            f"{list(resolved.gathered)} (set --layout / layout= for another "
            "keypoint layout)."
        )
    columns = [name for name in keypoint_columns(spec, confidence=True) if name in frame]
    report = FilterReport("poses", len(frame))
    keep = _keep_where(frame, dict(where or {}), report, source)
    is_labelled = labelled(frame[label_column])
    report.remove(f"no label in {label_column!r}", (keep & ~is_labelled).sum())
    keep &= is_labelled
    if not keep.any():
        removed = "; ".join(f"{n} removed: {reason}" for reason, n in report.steps)
        raise ValueError(
            f"{source}: no labelled pose is left of its {report.total} rows ({removed})."
        )
    kept = frame[keep]
    check_numbers(kept, columns, source, finite=True)
    X = kept[columns]
    y = kept[label_column].to_numpy(dtype=object)
    groups = None if group_column is None else kept[group_column].to_numpy()
    if groups is not None:
        # no pose without its pedestrian, as compare_models and train_model require
        check_groups(groups, f"{source} column {group_column!r}")
    counts = pd.Series(y).value_counts()
    names = [c for c in CLASSES if c in counts.index]
    names += sorted((v for v in counts.index if v not in CLASSES), key=str)
    report.labels = {str(name): int(counts[name]) for name in names}
    X.attrs = {"layout": spec.name, "filter_report": report}
    if not as_frame:
        return X, y, groups
    return Bunch(
        data=X,
        target=kept[label_column].rename(label_column),
        groups=None if group_column is None else kept[group_column],
        frame=kept,
        feature_names=columns,
        target_names=names,
        layout=spec.name,
        filter_report=report,
        DESCR=(
            f"Labelled poses from {source}: {len(X)} rows, layout {spec.name}, labels from "
            f"{label_column!r}, pedestrians from {group_column!r}.\n{report}"
        ),
    )
