"""Turn any accepted pose input into a ``(n, k, 2)`` coordinate array.

Accepted input, everywhere in skcross:

- a 2-D array ``(n, K*2)`` laid out ``x0, y0, x1, y1, ...`` or ``(n, K*3)``
  with a confidence after each pair, ``K`` being the layout's keypoint count;
- a 3-D array ``(n, K, 2)`` or ``(n, K, 3)``;
- a pandas DataFrame with ``<keypoint>_x``, ``<keypoint>_y`` and optionally
  ``<keypoint>_c`` columns, read by the DataFrame rule below.

**The DataFrame rule** (the same in the pipeline, :func:`compile_pipeline`
and :func:`convert_layout`). A DataFrame whose columns name keypoints of the
layout is read by column name:

- column names are read through the alias table of
  :mod:`skcross.pose._layouts`: ``left_shoulder_x`` is ``l_shoulder_x``
  (MMPose, ultralytics and COCO spell COCO-17 names that way) and
  ``<kp>_score`` is ``<kp>_c``;
- columns may come in any order; the known metadata columns
  (:data:`METADATA_COLUMNS`: ``video``, ``frame``, ``person``, the box
  ``xtl, ytl, xbr, ybr``, ...) and keypoint columns the estimator does not use
  (other keypoints, other layouts' keypoints) are ignored, so a reader's table
  (:func:`skcross.datasets.read_openpose`, ``read_alphapose``, ``load_jaad``)
  goes in as it is;
- any other column is an error naming it (nothing is dropped unseen);
- an estimator fitted on a DataFrame needs the keypoint columns it was
  fitted on (its ``feature_names_in_``); one fitted on arrays takes the
  layout's columns in layout order, with ``<kp>_c`` when it was fitted with
  confidences;
- an array given to an estimator fitted on a DataFrame is read by position
  as its fitted columns (scikit-learn's rule); when those are the layout's
  columns in layout order (the readers' tables, the built-in model), an
  array in layout order is simply named by them, without scikit-learn's
  "X does not have valid feature names" warning;
- missing keypoint columns are an error that names the layout the columns
  look like and points to :func:`skcross.convert_layout`.

A DataFrame whose columns name no keypoint of the layout is read by position,
like an array, by an estimator fitted on arrays; one fitted on a pose table
refuses it, naming its columns (no layout is guessed).

A pose table's keypoint values are numbers: read as float64 (None, NaN and
``pd.NA`` are missing), any other value is an error naming its column and
rows (:func:`check_numbers`, the readers' rule too).

A keypoint is missing when a coordinate is NaN, or when its confidence is 0
or below (how OpenPose marks an undetected keypoint), NaN, or below
``min_confidence``, or when it has no confidence and lies at exactly
``(0, 0)`` (how OpenPose and MMPose write "not found"); the rule is
:func:`skcross.pose._rules.missing_keypoints`. Missing keypoints come out as
NaN coordinates.
"""

import functools
from dataclasses import dataclass

import numpy as np

from .._classes import format_names, format_rows
from ._layouts import known_keypoint_column, looks_like_layout, split_keypoint_column
from ._rules import missing_keypoints

# a detected keypoint at (0, 0) given to a model that reads x, y alone (_confidences_applied)
_ABOVE_ZERO = float(np.nextafter(0.0, 1.0))

__all__ = [
    "METADATA_COLUMNS",
    "TableKeypoints",
    "as_float_columns",
    "check_numbers",
    "flatten_pose_array",
    "keypoint_xy",
    "locate_keypoints",
    "model_input",
    "pose_frame",
    "read_keypoints",
    "uses_keypoint_names",
]

#: Columns of pose tables that are not keypoints and that estimators ignore:
#: the readers' and loaders' identifiers, labels and detection boxes.
METADATA_COLUMNS = (
    "video", "frame", "person", "track", "ped_id", "image", "image_id",
    "label", "score", "xtl", "ytl", "xbr", "ybr", "usable",
)  # fmt: skip


def flatten_pose_array(X, layout=None):
    """Reshape a 3-D ``(n, K, 2|3)`` array to 2-D ``(n, K*2|K*3)``.

    Anything that is not a 3-D array (DataFrames, lists, 2-D arrays) is
    returned unchanged, so that scikit-learn's validation sees it as is.
    With ``layout`` (a :class:`KeypointLayout`), ``K`` must be its keypoint count.
    """
    if hasattr(X, "iloc"):
        return X
    # an array-like is converted first: np.ndim would call its __array_function__
    arr = X if hasattr(X, "ndim") else np.asarray(X)
    if arr.ndim != 3:
        return X
    arr = np.asarray(arr)
    if arr.shape[2] not in (2, 3):
        raise ValueError(
            "A 3-D pose array must have shape (n_samples, n_keypoints, 2) or "
            f"(n_samples, n_keypoints, 3); got shape {arr.shape}."
        )
    if layout is not None:
        check_keypoint_count(arr.shape, layout)
    return arr.reshape(arr.shape[0], -1)


def check_keypoint_count(shape, layout):
    """A ``(..., K, 2|3)`` pose array must have the layout's ``K`` keypoints."""
    if shape[-2] != layout.n_keypoints:
        raise ValueError(
            f"A 3-D pose array for layout {layout.name!r} must have "
            f"{layout.n_keypoints} keypoints, shape (n_samples, {layout.n_keypoints}, 2|3); "
            f"got shape {tuple(shape)}."
        )


def uses_keypoint_names(feature_names, columns):
    """Whether ``feature_names`` name keypoints (``<kp>_x`` ...) of the layout of
    ``columns`` (a :class:`~skcross.pose._layouts.LayoutColumns`)."""
    if feature_names is None:
        return False
    wanted = set(columns.xy)
    return any(columns.canonical.get(name, name) in wanted for name in feature_names)


def canonical_keypoint_names(columns, source="Pose table"):
    """``columns`` with each keypoint column in skcross's spelling, the rest as they are.

    The alias rule of the DataFrame rule (:func:`canonical_column`:
    ``left_shoulder_score`` is ``l_shoulder_c``) for tables read from files:
    only names that then name a keypoint of some layout change, so other
    columns (``box_score``) keep theirs. Two columns that come to the same
    name are an error naming them.

    Examples
    --------
    >>> from skcross.pose._input import canonical_keypoint_names
    >>> canonical_keypoint_names(["frame", "left_shoulder_x", "nose_score", "box_score"])
    ['frame', 'l_shoulder_x', 'nose_c', 'box_score']
    """
    names = [known_keypoint_column(column) or column for column in columns]
    if len(set(names)) < len(names):
        doubled = {n: [c for c, m in zip(columns, names, strict=True) if m == n] for n in names}
        clashes = [originals for originals in doubled.values() if len(originals) > 1]
        raise ValueError(
            f"{source} has columns that name the same keypoint value: "
            + "; ".join(" and ".join(map(repr, c)) for c in clashes[:3])
            + " (aliases such as 'left_shoulder_x' and 'l_shoulder_x' are the same column)."
        )
    return names


#: What to do with poses that lack the confidences a model was fitted with.
CONFIDENCE_ADVICE = (
    "add a confidence per keypoint (a '<keypoint>_c' column, or x, y, c per keypoint in "
    "an array): 1.0 for a detected keypoint, 0 for a missing one (skcross predict does "
    "this for a table without confidences)"
)


def model_input(
    keypoints, table, feature_names, n_features, *, source, model="the model", as_array=False
):
    """``(X, added)``: the columns a fitted model reads, from ``keypoints``
    (:class:`TableKeypoints` in its layout) and, for others (the box's), ``table``.

    The fitted ``feature_names`` (a DataFrame, index from 0; with ``as_array`` a
    float64 array in their order, as a :class:`CompiledPipeline` reads it), else the
    layout's columns (with confidences for ``n_features = 3 K``) as a float64 array.
    ``added``: the confidences the poses lacked, 1 where the keypoint is present and
    0 where not, so the missing-keypoint rule reads them as it reads the poses
    without. A missing column is a ValueError naming ``source`` and ``model``.
    """
    columns = keypoints.columns
    if feature_names is not None:
        names, needs = list(feature_names), "was trained on"
    else:
        with_confidence = n_features == 3 * columns.layout.n_keypoints
        names = list(columns.xyc if with_confidence else columns.xy)
        shown = ", with confidences" if with_confidence else ""
        needs = f"needs ({n_features} values per pose{shown})"
    rows, added, others = np.empty((len(names), len(keypoints.values))), [], {}
    for row, name in zip(rows, names, strict=True):  # a row per column, as pandas holds them
        keypoint, channel = split_keypoint_column(name)
        i = columns.index.get(keypoint)
        if i is None:  # not a keypoint's column: the box's, say, read from the table
            others[name] = row
        elif channel == "c" and not keypoints.has_confidence[i]:
            added.append(name)
            row[:] = keypoints.present[:, i]
        else:
            row[:] = keypoints.values[:, i, "xyc".index(channel)]
    absent = [c for c in others if c not in table.columns]
    if absent:
        listed = format_names(absent)
        raise ValueError(f"{source}: lacks the columns {listed} that {model} {needs}.")
    given = as_float_columns(table, list(others), source)  # the number rule, as by name
    for name, row in others.items():
        row[:] = given[name].to_numpy(dtype=np.float64, na_value=np.nan)
    if feature_names is not None and not as_array:
        import pandas as pd

        return pd.DataFrame(rows.T, columns=names), added
    return rows.T, added


def check_confidence_width(width, fitted_width, layout):
    """An array of ``x, y`` per keypoint given to a model fitted on ``x, y, c`` per
    keypoint (by position): a ValueError that says what to add."""
    k = layout.n_keypoints
    if width == 2 * k and fitted_width == 3 * k:
        raise ValueError(
            f"The poses have {width} values each (x, y per keypoint of layout "
            f"{layout.name!r}); the model was fitted on {fitted_width} (x, y, confidence): "
            f"{CONFIDENCE_ADVICE}."
        )


def missing_columns_error(layout, absent, columns, *, fitted=False):
    """The ValueError for a pose DataFrame that lacks keypoint columns."""
    listed = format_names(absent, 10)
    if fitted:
        message = f"The DataFrame lacks the fitted columns {listed}"
        if all(split_keypoint_column(name)[1] == "c" for name in absent):
            return ValueError(
                f"{message}: the model was fitted on poses with confidences; {CONFIDENCE_ADVICE}."
            )
    else:
        message = f"Pose DataFrame for layout {layout.name!r} lacks the columns {listed}"
    guess = looks_like_layout(columns)
    if guess is not None and guess != layout.name:
        convert = f"skcross.convert_layout(X, {guess!r}, {layout.name!r})"
        if fitted:  # a fitted model keeps its layout: the poses must come to it
            message += (
                f"; its columns look like layout {guess!r}, but this was fitted on "
                f"{layout.name!r} poses: convert them with {convert}, or fit with "
                f"layout={guess!r}"
            )
        else:
            message += (
                f"; its columns look like layout {guess!r}: pass layout={guess!r}, or "
                f"convert the poses with {convert}"
            )
    return ValueError(message + ".")


def check_numbers(table, columns, source, *, finite=False):
    """Raise a ValueError naming ``source``, the column and its rows when a value
    in one of ``columns`` of a table read from a file is not a number.

    Rows are ``table``'s index labels: the file's rows, counted from 0 with the
    header excluded, as the readers give them. Missing values (empty cells,
    NaN) are numbers here: they mark missing keypoints. With ``finite=True``
    an infinite value is refused too (keypoints and boxes).

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.pose._input import check_numbers
    >>> table = pd.DataFrame({"neck_x": ["1.5", "abc", None]})
    >>> check_numbers(table, ["neck_x"], "poses.csv")
    Traceback (most recent call last):
    ...
    ValueError: poses.csv: column 'neck_x' holds values that are not numbers at row(s) 1 ...
    """
    import pandas as pd

    for column in columns:
        values = table[column]
        numbers = values if pd.api.types.is_numeric_dtype(values) else None
        if numbers is None:
            numbers = pd.to_numeric(values, errors="coerce")
            bad = (numbers.isna() & values.notna()).to_numpy()
            if bad.any():
                raise ValueError(
                    f"{source}: column {column!r} holds values that are not numbers at "
                    f"row(s) {format_rows(table.index[bad])} (rows count from 0, header "
                    f"excluded), e.g. {values[bad].head(3).tolist()}."
                )
        if finite and numbers.dtype.kind == "f":
            infinite = np.isinf(numbers.to_numpy(dtype=np.float64, na_value=np.nan))
            if infinite.any():
                raise ValueError(
                    f"{source}: column {column!r} holds infinite values at row(s) "
                    f"{format_rows(table.index[infinite])} (rows count from 0, header "
                    "excluded); a missing keypoint is empty (NaN) or has confidence 0."
                )


def as_float_columns(table, columns, source):
    """``table`` with ``columns`` as float64, every missing value (None, NaN,
    ``pd.NA`` of an object or nullable column) NaN; a value that is not a number
    raises :func:`check_numbers`' error naming the column and the rows.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.pose._input import as_float_columns
    >>> table = pd.DataFrame({"neck_x": [1.5, pd.NA, None]}, dtype=object)
    >>> as_float_columns(table, ["neck_x"], "poses")["neck_x"].tolist()
    [1.5, nan, nan]
    """
    import pandas as pd

    dtypes = table.dtypes
    odd = [column for column in columns if dtypes[column] != np.float64]
    if not odd:
        return table
    check_numbers(table, odd, source)
    return table.assign(
        **{
            column: pd.to_numeric(table[column], errors="coerce").to_numpy(
                dtype=np.float64, na_value=np.nan
            )
            for column in odd
        }
    )


def pose_frame(X, columns, *, needed=None, feature_names=None, n_features=None, keep=()):
    """Apply the DataFrame rule (see the module docs) to ``X``.

    Parameters
    ----------
    X : object
        Pose input; anything but a DataFrame naming keypoints of the layout is
        returned unchanged.
    columns : LayoutColumns
        The layout of the poses, resolved (:func:`~skcross.pose._layouts.layout_columns`).
    needed : sequence of str, optional
        Keypoints whose ``_x``/``_y`` columns must be there (fitting).
    feature_names : sequence of str, optional
        Fitted keypoint column names: the result has these columns, in this
        order.
    n_features : int, optional
        Fitted width of an estimator fitted on arrays (no ``feature_names``):
        the result is the layout's columns as an array of this width.
    keep : sequence of str, default=()
        Metadata columns to keep (fitting), after the keypoint columns; they
        must be there.

    Returns
    -------
    X : DataFrame or ndarray or object
        Without ``feature_names`` and ``n_features`` (fitting), a DataFrame of
        the layout's keypoint columns (canonical names, in ``X``'s order).
    """
    layout = columns.layout
    if not hasattr(X, "iloc") and (feature_names is not None or n_features is not None):
        fitted_width = len(feature_names) if feature_names is not None else n_features
        # an array-like is converted first: np.ndim would call its __array_function__
        arr = X if hasattr(X, "ndim") else np.asarray(X)
        if arr.ndim == 2:
            check_confidence_width(arr.shape[1], fitted_width, layout)
        if feature_names is not None:
            X = _array_as_fitted_frame(X, arr, columns, feature_names)
    if not hasattr(X, "iloc") or not hasattr(X, "columns"):
        return X
    canonical = [columns.canonical.get(c, c) for c in X.columns]
    if not uses_keypoint_names(canonical, columns):
        if uses_keypoint_names(feature_names, columns):  # fitted on a pose table
            shown = [str(c) for c in X.columns[:10]]
            raise ValueError(
                f"The pose table has no keypoint columns of layout {layout.name!r} "
                f"('<keypoint>_x', '_y', '_c'; the model was fitted on {list(feature_names[:3])} "
                f"...); its columns are {shown}{' ...' if X.shape[1] > 10 else ''}."
            )
        return X
    keypoints = [name for name in canonical if name in columns.keypoint_like]
    unknown = [
        original
        for original, name in zip(X.columns, canonical, strict=True)
        if name not in METADATA_COLUMNS and name not in columns.keypoint_like
    ]
    if unknown:
        raise ValueError(
            f"Pose DataFrame has columns {unknown[:10]} that are neither keypoint "
            f"columns ('<keypoint>_x', '_y', '_c') nor known metadata columns "
            f"{list(METADATA_COLUMNS)}; drop them before passing the poses."
        )
    if len(set(canonical)) != len(canonical):
        doubled = sorted({c for c in canonical if canonical.count(c) > 1}, key=str)
        raise ValueError(
            f"Pose DataFrame names the columns {doubled} twice (aliases such as "
            "'left_shoulder_x' and 'l_shoulder_x' are the same column)."
        )
    frame = X.set_axis(canonical, axis=1)
    # object or nullable columns (pd.NA): floats, missing values NaN, others refused
    frame = as_float_columns(frame, keypoints, "the pose DataFrame")
    if feature_names is None and n_features is not None:
        feature_names = columns.xyc if n_features == 3 * layout.n_keypoints else columns.xy
    if feature_names is not None:
        present = set(canonical)
        absent = [name for name in feature_names if name not in present]
        if absent:
            raise missing_columns_error(layout, absent, canonical, fitted=True)
        frame = _confidences_applied(frame, feature_names).loc[:, list(feature_names)]
        return frame if n_features is None else frame.to_numpy(dtype=np.float64, na_value=np.nan)
    own = set(columns.xyc)
    needed = [name for kp in needed or () for name in columns.channels[kp][:2]]
    absent = [name for name in needed if name not in frame.columns]
    if absent:
        raise missing_columns_error(layout, absent, canonical)
    absent = [name for name in keep if name not in frame.columns]
    if absent:
        raise ValueError(f"Pose DataFrame lacks the columns {absent}.")
    return frame.loc[:, [name for name in canonical if name in own] + list(keep)]


def _confidences_applied(frame, feature_names):
    """``frame`` with what the confidences that the fitted ``feature_names`` do not
    read (a model fitted on ``x, y`` alone) say of their keypoints, by the
    missing-keypoint rule (:func:`missing_keypoints`): a keypoint whose confidence
    says missing (0, negative or NaN) gets NaN coordinates, so that, given a pose
    with ``neck_c = 0``, such a model sees no neck, as every other path; a keypoint
    at exactly ``(0, 0)`` whose confidence says present stays present, as
    ``(0, 5e-324)`` (the smallest float above 0: its ``x, y`` alone would read
    "not found", and no arithmetic on it differs from 0)."""
    fitted = set(feature_names)
    dropped = [
        name[:-2]
        for name in frame.columns
        if name.endswith("_c") and name not in fitted and f"{name[:-2]}_x" in fitted
    ]
    if not dropped:
        return frame
    confidence = frame[[f"{k}_c" for k in dropped]].to_numpy(dtype=np.float64)
    xy = np.stack(
        [frame[[f"{k}_x" for k in dropped]].to_numpy(dtype=np.float64, na_value=np.nan),
         frame[[f"{k}_y" for k in dropped]].to_numpy(dtype=np.float64, na_value=np.nan)],
        axis=-1,
    )  # fmt: skip
    missing = missing_keypoints(xy, confidence)
    at_origin = (xy[..., 0] == 0) & (xy[..., 1] == 0)
    found = at_origin & ~missing  # (0, 0), and its confidence says present
    if not (missing.any() or found.any()):
        return frame
    changed = {}
    for i, keypoint in enumerate(dropped):
        if missing[:, i].any() or found[:, i].any():
            x, y = xy[:, i, 0].copy(), xy[:, i, 1].copy()
            x[missing[:, i]] = y[missing[:, i]] = np.nan
            y[found[:, i]] = _ABOVE_ZERO
            changed[f"{keypoint}_x"], changed[f"{keypoint}_y"] = x, y
    return frame.assign(**changed)


def _array_as_fitted_frame(X, arr, columns, feature_names):
    """``arr`` (``X`` as an array) as a DataFrame of ``feature_names`` when those are
    the layout's columns in layout order, an array's order; else ``X`` unchanged."""
    if arr.ndim != 2 or arr.shape[1] != len(feature_names):
        return X
    with_confidence = arr.shape[1] == 3 * columns.layout.n_keypoints
    in_layout_order = list(columns.xyc if with_confidence else columns.xy)
    if list(feature_names) != in_layout_order:
        return X
    import pandas as pd

    return pd.DataFrame(arr, columns=in_layout_order, copy=False)


def locate_keypoints(columns, keypoints, n_columns, feature_names=None):
    """Which input column holds each coordinate and confidence of ``keypoints``.

    The one reading of where a keypoint is, for :func:`keypoint_xy` and
    :func:`skcross.compile_pipeline`: by name when ``feature_names`` name
    keypoints of ``layout`` (``<kp>_x``, ``<kp>_y``, optionally ``<kp>_c``),
    otherwise by position in the layout's order, ``x, y`` or ``x, y, c`` per
    keypoint.

    Parameters
    ----------
    columns : LayoutColumns
        Layout of the input, resolved (:func:`~skcross.pose._layouts.layout_columns`).
    keypoints : sequence of str
        Keypoints to locate, in this order.
    n_columns : int or None
        Width of the input (by position it must be one of the layout's
        :meth:`~KeypointLayout.widths`); None for a pose table, which is read
        by name only.
    feature_names : sequence of str, optional
        The input's column names.

    Returns
    -------
    xy_columns : ndarray of int64 of shape (n_keypoints, 2)
        Column of each keypoint's x and y.
    confidence_columns : ndarray of int64 of shape (n_keypoints,) or None
        Column of each keypoint's confidence, -1 for a keypoint without one
        (by name; it counts as present); None when no keypoint has one.

    Examples
    --------
    >>> from skcross.pose._input import locate_keypoints
    >>> from skcross.pose._layouts import layout_columns
    >>> coco18 = layout_columns("coco18")
    >>> xy, conf = locate_keypoints(coco18, ["neck", "r_hip"], 54)
    >>> xy.tolist(), conf.tolist()
    ([[3, 4], [24, 25]], [5, 26])
    >>> xy, conf = locate_keypoints(coco18, ["neck"], 3, ["neck_c", "neck_y", "neck_x"])
    >>> xy.tolist(), conf.tolist()
    ([[2, 1]], [0])
    """
    layout, keypoints = columns.layout, tuple(keypoints)
    if n_columns is None or uses_keypoint_names(feature_names, columns):
        position = {name: i for i, name in enumerate(feature_names)}
        needed = [name for kp in keypoints for name in columns.channels[kp][:2]]
        absent = [name for name in needed if name not in position]
        if absent:
            raise ValueError(
                f"The pose table lacks the {layout.name!r} keypoint columns {format_names(absent)}."
            )
        xy = np.array([position[name] for name in needed], dtype=np.int64).reshape(-1, 2)
        conf = np.array(
            [position.get(columns.channels[kp][2], -1) for kp in keypoints], dtype=np.int64
        )
        return xy, (conf if (conf >= 0).any() else None)
    n_kp = layout.n_keypoints
    if n_columns not in layout.widths():
        raise ValueError(
            f"Pose data for layout {layout.name!r} ({n_kp} keypoints) must have "
            f"{2 * n_kp} columns (x, y per keypoint) or {3 * n_kp} columns "
            f"(x, y, confidence per keypoint); got {n_columns} columns "
            f"(n_features = {n_columns})."
        )
    channels = n_columns // n_kp
    first = np.array([columns.index[kp] * channels for kp in keypoints], dtype=np.int64)
    return np.stack([first, first + 1], axis=1), (first + 2 if channels == 3 else None)


def keypoint_xy(X, columns, keypoints=None, *, feature_names=None, min_confidence=None):
    """Coordinates of ``keypoints``: a pose table or validated 2-D pose data
    as ``(n, k, 2)``, NaN where a keypoint is missing.

    Parameters
    ----------
    X : DataFrame or ndarray of shape (n_samples, n_columns)
        A pose table, read and checked by :func:`read_keypoints`. Or validated
        float data (after :func:`flatten_pose_array` and scikit-learn validation).
    columns : LayoutColumns
        The layout of the poses, resolved (:func:`~skcross.pose._layouts.layout_columns`).
    keypoints : sequence of str, optional
        Keypoints to return, in this order; default all of the layout.
    feature_names : array of str, optional
        Column names of an array; when they name keypoints (``<kp>_x``,
        ``<kp>_y``, ``<kp>_c``) columns are taken by name, otherwise by
        position (:func:`locate_keypoints`).
    min_confidence : float, optional
        Confidences below this turn the keypoint into NaN.

    Returns
    -------
    xy : ndarray of shape (n_samples, n_keypoints, 2)
        float64 coordinates, NaN where a keypoint is missing.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.pose._input import keypoint_xy
    >>> from skcross.pose._layouts import layout_columns
    >>> table = pd.DataFrame({"video": ["a", "a"], "neck_x": [1.0, 2.0],
    ...                       "neck_y": [3.0, 4.0], "neck_c": [0.9, 0.0]})
    >>> keypoint_xy(table, layout_columns("coco18"), ["neck"]).tolist()
    [[[1.0, 3.0]], [[nan, nan]]]
    """
    if hasattr(X, "columns"):
        return read_keypoints(X, columns, keypoints).found_xy(min_confidence)
    keypoints = columns.layout.keypoints if keypoints is None else keypoints
    names = None if feature_names is None else list(feature_names)
    xy_columns, conf_columns = locate_keypoints(columns, keypoints, X.shape[1], names)
    xy = np.array(X[:, xy_columns], dtype=np.float64)
    conf = None if conf_columns is None else np.where(conf_columns < 0, np.inf, X[:, conf_columns])
    xy[missing_keypoints(xy, conf, min_confidence)] = np.nan
    return xy


@dataclass(frozen=True, eq=False)
class TableKeypoints:
    """A pose table's keypoints, read and checked once (:func:`read_keypoints`): what
    linking, layout conversion, the model's input and the track model's boxes read.

    ``columns``: the layout, resolved; ``values``: ``(n, k, 3)`` float64 ``x, y, c``
    as given (NaN where missing; ``c`` is ``+inf`` for a keypoint without a
    confidence, as :func:`missing_keypoints` reads it); ``has_confidence``: ``(k,)``
    bool; ``names``: the table's columns (an Index, as it spells them; None for an array).
    """

    columns: object
    values: np.ndarray
    has_confidence: np.ndarray
    names: object = None

    @property
    def xy(self):
        """``(n, k, 2)`` coordinates, as given."""
        return self.values[..., :2]

    @functools.cached_property
    def present(self):
        """``(n, k)`` bool: where both coordinates of :meth:`found_xy` are numbers."""
        return ~np.isnan(self.found_xy()).any(axis=2)

    def boxes(self):
        """Each pose's ``(xtl, ytl, xbr, ybr)`` around its present keypoints; NaN without."""
        found = self.present[..., None]
        low = np.where(found, self.xy, np.inf).min(axis=1)
        high = np.where(found, self.xy, -np.inf).max(axis=1)
        boxes = np.concatenate([low, high], axis=1)
        boxes[~self.present.any(axis=1)] = np.nan
        return boxes

    def found_xy(self, min_confidence=None):
        """The coordinates, NaN where a keypoint is missing (:func:`missing_keypoints`)."""
        xy = self.xy.copy()
        xy[missing_keypoints(xy, self.values[..., 2], min_confidence)] = np.nan
        return xy


def read_keypoints(table, columns, keypoints=None, *, source="The pose table"):
    """The :class:`TableKeypoints` of ``keypoints`` (default: all) of a pose table of
    layout ``columns`` (resolved, :func:`~skcross.pose._layouts.layout_columns`), read by
    column name (``<kp>_x``, ``<kp>_y``, ``<kp>_c`` where present) as float64 (None, NaN
    and ``pd.NA`` are missing). An absent ``x`` or ``y`` column, a value that is not a
    number (:func:`check_numbers`, naming ``source``) or an infinite value is an error
    naming its columns and rows (a missing keypoint is NaN, or has confidence 0).

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.pose._input import read_keypoints
    >>> from skcross.pose._layouts import layout_columns
    >>> table = pd.DataFrame({"neck_x": [1.0, 0.0], "neck_y": [3.0, 0.0]})
    >>> read_keypoints(table, layout_columns("coco18"), ["neck"]).present.tolist()
    [[True], [False]]
    """
    keypoints = columns.layout.keypoints if keypoints is None else tuple(keypoints)
    xy_columns, conf_columns = locate_keypoints(columns, keypoints, None, table.columns)
    conf_columns = np.full(len(keypoints), -1) if conf_columns is None else conf_columns
    has_confidence = conf_columns >= 0
    # every x, every y, then the confidences: (3, k, n) planes as the table's block holds them
    used = np.concatenate([xy_columns.T.ravel(), conf_columns[has_confidence]])
    part = table.iloc[:, used]
    part.attrs = {}  # pandas deep-copies attrs (a reader's list of frames) at every step
    # a value that is not a number is named by column and rows; numbers (float32, pd.NA
    # of a nullable column ...) are read as float64, missing values NaN
    text = [c for c, d in zip(part.columns, part.dtypes, strict=True) if d.kind not in "fiub"]
    part = as_float_columns(part, text, source)
    exact = (part.dtypes == np.float64).all()  # then the block itself, not a copy
    values = part.to_numpy(dtype=np.float64, **({} if exact else {"na_value": np.nan})).T
    infinite = np.isinf(values).any(axis=1)
    if infinite.any():
        named = [table.columns[i] for i in np.sort(used[infinite])]
        rows = np.isinf(values[infinite]).any(axis=0)
        raise ValueError(
            f"The pose table holds infinite values in the columns {format_names(named)} "
            f"at row(s) {format_rows(table.index[rows])}; "
            "a missing keypoint is NaN (or has confidence 0)."
        )
    k, n = len(keypoints), len(table)
    if has_confidence.all():
        planes = values.reshape(3, k, n)
    else:
        planes = np.full((3, k, n), np.inf)
        planes[:2], planes[2, has_confidence] = values[: 2 * k].reshape(2, k, n), values[2 * k :]
    return TableKeypoints(columns, planes.transpose(2, 1, 0), has_confidence, table.columns)
