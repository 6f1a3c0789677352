"""What unit pose coordinates are in: pixels, or 0..1 normalized, declared.

skcross reads pixels (any unit shared by x and y, with y down). Pose
pipelines also write coordinates normalized to 0..1, in one of three ways:

- ``"image-normalized"``: ``x / image width``, ``y / image height``
  (ultralytics' ``xyn``);
- ``"crop-normalized"``: relative to the detection box,
  ``(x - xtl) / box width``, ``(y - ytl) / box height`` (PIE's released
  OpenPose poses);
- ``"normalized"``: 0..1 in one unit for x and y (a square crop).

The first two stretch x against y unless the image or box is square: a
pose's proportions, which the model reads, change, and so do its states (on
the JAAD sample, 36 % to 48 % of them). :func:`to_pixels` undoes them
(it needs the image size, or the box columns). Isotropic 0..1 coordinates
are fine as they are: the normalizer divides the scale out.

**The rule** (:func:`check_coordinates`): a model whose selector reads
``coordinates="pixels"`` (the default) refuses poses whose present
coordinates all lie in [0, 1], give or take half a unit
(:data:`NORMALIZED_RANGE`: keypoints a little outside their crop, as on the
JAAD sample, where they reach -0.16 and 1.07), with a message saying how to
declare them (a pose in pixels spans dozens of pixels);
``StablePoseSelector(coordinates="normalized")`` accepts them as they are.
The pipeline and the compiled predictor apply it; an ONNX graph cannot
refuse, and reads what it is given. ``skcross predict --coordinates`` declares
the input's unit on the command line.
"""

import numpy as np

from ._layouts import get_layout
from ._rules import missing_keypoints

__all__ = [
    "COORDINATES",
    "INPUT_COORDINATES",
    "BOX",
    "NORMALIZED_RANGE",
    "check_coordinates",
    "to_pixels",
]

#: What a selector's ``coordinates`` can be: pixels (0..1 refused) or
#: isotropic 0..1 coordinates (accepted as they are).
COORDINATES = ("pixels", "normalized")
#: Poses whose present coordinates all lie in this range look normalized
#: (:func:`check_coordinates`): 0..1, give or take half a unit.
NORMALIZED_RANGE = (-0.5, 1.5)
#: What :func:`to_pixels` and ``skcross predict --coordinates`` take.
INPUT_COORDINATES = ("pixels", "normalized", "image-normalized", "crop-normalized")

#: The detection box columns that ``"crop-normalized"`` coordinates are relative to.
BOX = ("xtl", "ytl", "xbr", "ybr")

COORDINATES_ADVICE = (
    "declare them: skcross.to_pixels(X, 'image-normalized', image_size=(width, height)) for "
    "x / image width, y / image height; to_pixels(X, 'crop-normalized') for coordinates "
    "relative to the detection box (a table with xtl, ytl, xbr, ybr columns); or "
    "set_params(select__coordinates='normalized') when x and y share one unit (a square "
    "crop). On the command line: skcross predict --coordinates "
    "image-normalized --image-size WxH | crop-normalized | normalized"
)


def check_coordinates(xy, coordinates="pixels"):
    """Refuse 0..1 coordinates given as pixels: the rule of the module docs.

    Parameters
    ----------
    xy : ndarray
        Coordinates, NaN where a keypoint is missing (after
        :func:`~skcross.pose._rules.missing_keypoints`, so OpenPose's (0, 0)
        "not found" does not count).
    coordinates : {"pixels", "normalized"}, default="pixels"
        What the coordinates are declared to be.

    Raises
    ------
    ValueError
        With ``"pixels"``, when at least one coordinate is present and all
        present ones lie in [0, 1], give or take half a unit
        (:data:`NORMALIZED_RANGE`).

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.pose._coordinates import check_coordinates
    >>> check_coordinates(np.array([[120.0, 40.0], [np.nan, np.nan]]))
    >>> check_coordinates(np.array([[0.5, 0.2]]), "normalized")
    >>> check_coordinates(np.array([[0.5, 0.2]]))
    Traceback (most recent call last):
        ...
    ValueError: The poses' coordinates all lie in [0, 1] (give or take 0.5): they look...
    """
    if coordinates != "pixels":
        return
    present = xy[~np.isnan(xy)]
    low, high = NORMALIZED_RANGE
    if present.size and present.min() >= low and present.max() <= high:
        raise ValueError(coordinates_error())


def coordinates_error():
    """The message of :func:`check_coordinates`, for every backend."""
    return (
        "The poses' coordinates all lie in [0, 1] (give or take 0.5): they look normalized, and "
        "skcross reads "
        "pixels (a 0..1 pose normalized to the image or the box is stretched in x against "
        f"y, which changes its states); {COORDINATES_ADVICE}."
    )


def to_pixels(poses, coordinates, *, image_size=None, layout=None):
    """Pose coordinates normalized to 0..1 brought back to pixels.

    Parameters
    ----------
    poses : DataFrame or ndarray
        A pose table (``<kp>_x``, ``<kp>_y`` columns, read by name; other
        columns are kept), or an array ``(n, K, 2|3)``, or ``(n, K*2|K*3)``
        with ``layout``.
    coordinates : {"pixels", "normalized", "image-normalized", "crop-normalized"}
        What the coordinates are. ``"pixels"`` and ``"normalized"``
        (isotropic) come back unchanged; ``"image-normalized"`` is
        multiplied by ``image_size``; ``"crop-normalized"`` is mapped into its
        detection box (``x * (xbr - xtl) + xtl``, the same in y), which a
        table must have as ``xtl, ytl, xbr, ybr`` columns.
    image_size : (width, height), optional
        The frame size in pixels, for ``"image-normalized"``.
    layout : str or KeypointLayout, optional
        The layout of a 2-D array (its keypoint count says which values are
        confidences); a table's columns name their keypoints.

    Returns
    -------
    DataFrame or ndarray
        A copy in pixels. A keypoint that is missing by the rule of
        :func:`~skcross.pose._rules.missing_keypoints` (a (0, 0) without
        confidence: "not found") becomes NaN, so that it does not land on
        the box's corner.

    Raises
    ------
    ValueError
        For an unknown ``coordinates``, ``"image-normalized"`` without
        ``image_size``, ``"crop-normalized"`` without box columns.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross import to_pixels
    >>> crop = pd.DataFrame({"neck_x": [0.5, 0.0], "neck_y": [0.2, 0.0],
    ...                      "xtl": [100.0, 100.0], "ytl": [50.0, 50.0],
    ...                      "xbr": [140.0, 140.0], "ybr": [150.0, 150.0]})
    >>> to_pixels(crop, "crop-normalized")[["neck_x", "neck_y"]].values.tolist()
    [[120.0, 70.0], [nan, nan]]
    >>> to_pixels(crop.iloc[:1, :2], "image-normalized", image_size=(1920, 1080)).values.tolist()
    [[960.0, 216.0]]
    """
    if coordinates not in INPUT_COORDINATES:
        raise ValueError(
            f"coordinates must be one of {list(INPUT_COORDINATES)}; got {coordinates!r}."
        )
    if coordinates == "image-normalized":
        if image_size is None:
            raise ValueError(
                "image-normalized coordinates need the frame size: pass "
                "image_size=(width, height) (--image-size WxH on the command line)."
            )
        width, height = (float(v) for v in image_size)
        if not (width > 0 and height > 0):
            raise ValueError(f"image_size must be positive; got {image_size!r}.")
    if hasattr(poses, "columns"):
        return _table_to_pixels(poses, coordinates, image_size)
    arr = np.array(poses, dtype=np.float64)
    if arr.ndim == 2:
        if layout is None:
            raise ValueError(
                "A 2-D pose array needs its layout (layout=...) to tell coordinates from "
                "confidences; or pass an (n, K, 2|3) array."
            )
        layout = get_layout(layout)
        k = layout.n_keypoints
        if arr.shape[1] not in (2 * k, 3 * k):
            raise ValueError(
                f"Pose data for layout {layout.name!r} must have {2 * k} or "
                f"{3 * k} columns; got {arr.shape[1]}."
            )
        return _cube_to_pixels(arr.reshape(len(arr), k, -1), coordinates, image_size).reshape(
            arr.shape
        )
    if arr.ndim != 3 or arr.shape[2] not in (2, 3):
        raise ValueError(f"Expected poses of shape (n, K, 2|3) or (n, K*2|K*3); got {arr.shape}.")
    return _cube_to_pixels(arr, coordinates, image_size)


def _cube_to_pixels(cube, coordinates, image_size):
    if coordinates == "crop-normalized":
        raise ValueError(
            "crop-normalized coordinates need each pose's detection box: pass a pose table "
            "with xtl, ytl, xbr, ybr columns."
        )
    if coordinates in ("pixels", "normalized"):
        return cube
    confidence = cube[:, :, 2] if cube.shape[2] == 3 else None
    cube[missing_keypoints(cube[:, :, :2], confidence), :2] = np.nan
    cube[:, :, :2] *= np.asarray(image_size, dtype=np.float64)
    return cube


def _table_to_pixels(table, coordinates, image_size):
    from ._input import canonical_keypoint_names

    if coordinates in ("pixels", "normalized"):
        return table
    names = canonical_keypoint_names(list(table.columns))
    by_name = dict(zip(names, table.columns, strict=True))
    keypoints = [n[:-2] for n in names if n.endswith("_x") and f"{n[:-2]}_y" in by_name]
    if not keypoints:
        raise ValueError(
            "The pose table has no '<keypoint>_x', '<keypoint>_y' columns to bring to pixels."
        )
    out = table.copy()
    if coordinates == "crop-normalized":
        absent = [c for c in BOX if c not in table.columns]
        if absent:
            raise ValueError(
                f"crop-normalized coordinates are relative to each pose's detection box; the "
                f"table lacks the box columns {absent}. Add them (xtl, ytl, xbr, ybr in "
                "pixels), or declare 'normalized' if the crops are square."
            )
        xtl, ytl, xbr, ybr = (table[c].to_numpy(dtype=np.float64, na_value=np.nan) for c in BOX)
        scale = np.column_stack([xbr - xtl, ybr - ytl])
        offset = np.column_stack([xtl, ytl])
    else:
        scale = np.asarray(image_size, dtype=np.float64)[None, :]
        offset = np.zeros((1, 2))
    for kp in keypoints:
        x, y = by_name[f"{kp}_x"], by_name[f"{kp}_y"]
        xy = np.array(table[[x, y]].to_numpy(dtype=np.float64, na_value=np.nan))
        c = by_name.get(f"{kp}_c")
        confidence = None if c is None else table[c].to_numpy(dtype=np.float64, na_value=np.nan)
        xy[missing_keypoints(xy, confidence)] = np.nan
        xy = xy * scale + offset
        out[x], out[y] = xy[:, 0], xy[:, 1]
    return out
