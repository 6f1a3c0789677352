"""Registry of the keypoint layouts that pose estimators emit.

A layout is an ordered tuple of keypoint names. Pose arrays are laid out in
that order, ``x0, y0[, c0], x1, y1[, c1], ...``; DataFrames name their columns
``<keypoint>_x``, ``<keypoint>_y`` and optionally ``<keypoint>_c``.
"""

from dataclasses import dataclass

__all__ = [
    "CONFIDENCE_SUFFIX_ALIASES",
    "KEYPOINT_ALIASES",
    "KEYPOINT_CHANNELS",
    "KeypointLayout",
    "STABLE_KEYPOINTS",
    "available_layouts",
    "get_layout",
    "keypoint_column",
    "keypoint_columns",
    "split_keypoint_column",
]

#: The paper's 9 most stable keypoints (Sec. III-A), in the order skcross
#: emits them everywhere: neck first, then right before left, top to bottom.
STABLE_KEYPOINTS = (
    "neck",
    "r_shoulder",
    "l_shoulder",
    "r_hip",
    "l_hip",
    "r_knee",
    "l_knee",
    "r_ankle",
    "l_ankle",
)


@dataclass(frozen=True)
class KeypointLayout:
    """An ordered set of named keypoints emitted by a pose estimator.

    Parameters
    ----------
    name : str
        Registry name, e.g. ``"coco18"``.
    keypoints : tuple of str
        Keypoint names in the order the estimator emits them.
    description : str
        Which estimators emit this layout.
    neck_from : tuple of str or None
        For layouts without a neck keypoint, the two keypoints whose midpoint
        stands in for the neck (the shoulders).
    edges : tuple of (str, str)
        The skeleton: pairs of keypoints joined by a limb, as the estimator
        draws them (OpenPose's, COCO's, AlphaPose's own lists); what
        :func:`skcross.metrics.plot_skeleton` draws. Empty for a custom
        layout that gives none.

    Examples
    --------
    >>> from skcross import get_layout
    >>> layout = get_layout("coco18")
    >>> layout.n_keypoints, layout.index("neck"), layout.widths()
    (18, 1, (36, 54))
    >>> layout.edges[:2]
    (('neck', 'r_shoulder'), ('r_shoulder', 'r_elbow'))
    """

    name: str
    keypoints: tuple
    description: str = ""
    neck_from: tuple = None
    edges: tuple = ()

    def __post_init__(self):
        unknown = sorted({kp for edge in self.edges for kp in edge} - set(self.keypoints))
        bad = [edge for edge in self.edges if len(edge) != 2]
        if unknown or bad:
            raise ValueError(
                f"Layout {self.name!r}: edges must be pairs of its keypoints; "
                + (f"{unknown} are not keypoints of it." if unknown else f"got {bad[:3]}.")
            )

    def edge_indices(self):
        """Return the skeleton's edges as pairs of keypoint positions.

        Returns
        -------
        tuple of (int, int)
            :attr:`edges`, each keypoint by its :meth:`index`.

        Examples
        --------
        >>> from skcross import get_layout
        >>> get_layout("coco17").edge_indices()[:2]
        ((0, 1), (0, 2))
        """
        return tuple((self.index(a), self.index(b)) for a, b in self.edges)

    @property
    def n_keypoints(self):
        """Number of keypoints in the layout."""
        return len(self.keypoints)

    def index(self, keypoint):
        """Return the position of ``keypoint`` in the layout.

        Parameters
        ----------
        keypoint : str
            A keypoint name of the layout.

        Returns
        -------
        int
            Its index in :attr:`keypoints`.
        """
        return self.keypoints.index(keypoint)

    def widths(self):
        """Return the accepted 2-D array widths: without and with confidences.

        Returns
        -------
        tuple of int
            ``(2 * n_keypoints, 3 * n_keypoints)``.
        """
        return (2 * self.n_keypoints, 3 * self.n_keypoints)

    def stable_sources(self):
        """Where each of the 9 :data:`STABLE_KEYPOINTS` comes from in this layout.

        Returns
        -------
        sources : tuple of (str, tuple of str)
            ``(stable keypoint, source keypoints)`` in :data:`STABLE_KEYPOINTS`
            order: one source when the layout has the keypoint, two whose
            midpoint stands in for it otherwise (``neck_from``, the shoulders).

        Raises
        ------
        ValueError
            If the layout lacks a stable keypoint and cannot derive it.

        Examples
        --------
        >>> from skcross import get_layout
        >>> get_layout("coco17").stable_sources()[:2]
        (('neck', ('r_shoulder', 'l_shoulder')), ('r_shoulder', ('r_shoulder',)))
        >>> get_layout("coco18").stable_sources()[0]
        ('neck', ('neck',))
        """
        derived = {"neck": self.neck_from} if self.neck_from else {}
        sources = tuple((kp, derived.get(kp, (kp,))) for kp in STABLE_KEYPOINTS)
        absent = [name for _, names in sources for name in names if name not in self.keypoints]
        if absent:
            raise ValueError(
                f"Layout {self.name!r} lacks the stable keypoints {absent}; a layout "
                "needs the shoulders, hips, knees and ankles, and a neck or neck_from."
            )
        return sources


_COCO17 = (
    "nose",
    "l_eye",
    "r_eye",
    "l_ear",
    "r_ear",
    "l_shoulder",
    "r_shoulder",
    "l_elbow",
    "r_elbow",
    "l_wrist",
    "r_wrist",
    "l_hip",
    "r_hip",
    "l_knee",
    "r_knee",
    "l_ankle",
    "r_ankle",
)

_COCO18 = (
    "nose",
    "neck",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "r_hip",
    "r_knee",
    "r_ankle",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_eye",
    "l_eye",
    "r_ear",
    "l_ear",
)


def _chain(*names):
    """The edges of a path through ``names``."""
    return tuple(zip(names[:-1], names[1:], strict=True))


_FACE = (("nose", "r_eye"), ("r_eye", "r_ear"), ("nose", "l_eye"), ("l_eye", "l_ear"))
# OpenPose's COCO-18 skeleton (its POSE_COCO_PAIRS_RENDER)
_COCO18_EDGES = (
    _chain("neck", "r_shoulder", "r_elbow", "r_wrist")
    + _chain("neck", "l_shoulder", "l_elbow", "l_wrist")
    + _chain("neck", "r_hip", "r_knee", "r_ankle")
    + _chain("neck", "l_hip", "l_knee", "l_ankle")
    + (("neck", "nose"),)
    + _FACE
)
# the COCO keypoint annotations' skeleton (person_keypoints' "skeleton")
_COCO17_EDGES = (
    (("nose", "l_eye"), ("nose", "r_eye"), ("l_eye", "l_ear"), ("r_eye", "r_ear"))
    + (("l_eye", "r_eye"), ("l_ear", "l_shoulder"), ("r_ear", "r_shoulder"))
    + (("l_shoulder", "r_shoulder"),)
    + _chain("l_wrist", "l_elbow", "l_shoulder", "l_hip", "l_knee", "l_ankle")
    + _chain("r_wrist", "r_elbow", "r_shoulder", "r_hip", "r_knee", "r_ankle")
    + (("l_hip", "r_hip"),)
)
# OpenPose's BODY_25 skeleton (POSE_BODY_25_PAIRS_RENDER)
_BODY25_EDGES = (
    (("neck", "nose"),)
    + _chain("neck", "r_shoulder", "r_elbow", "r_wrist")
    + _chain("neck", "l_shoulder", "l_elbow", "l_wrist")
    + (("neck", "mid_hip"),)
    + _chain("mid_hip", "r_hip", "r_knee", "r_ankle", "r_big_toe", "r_small_toe")
    + (("r_ankle", "r_heel"),)
    + _chain("mid_hip", "l_hip", "l_knee", "l_ankle", "l_big_toe", "l_small_toe")
    + (("l_ankle", "l_heel"),)
    + _FACE
)
# AlphaPose's Halpe-26 skeleton (its halpe_26 pairs)
_HALPE26_EDGES = (
    (("nose", "l_eye"), ("nose", "r_eye"), ("l_eye", "l_ear"), ("r_eye", "r_ear"))
    + (("head", "neck"), ("neck", "hip"))
    + _chain("l_wrist", "l_elbow", "l_shoulder", "neck", "r_shoulder", "r_elbow", "r_wrist")
    + _chain("hip", "l_hip", "l_knee", "l_ankle", "l_heel", "l_big_toe")
    + (("l_heel", "l_small_toe"),)
    + _chain("hip", "r_hip", "r_knee", "r_ankle", "r_heel", "r_big_toe")
    + (("r_heel", "r_small_toe"),)
)

_LAYOUTS = {
    layout.name: layout
    for layout in (
        KeypointLayout(
            "coco18",
            _COCO18,
            "OpenPose COCO model (18 keypoints, with neck)",
            edges=_COCO18_EDGES,
        ),
        KeypointLayout(
            "coco17",
            _COCO17,
            "MS-COCO order: AlphaPose, MMPose, YOLO-pose (no neck)",
            neck_from=("r_shoulder", "l_shoulder"),
            edges=_COCO17_EDGES,
        ),
        KeypointLayout(
            "body25",
            # COCO-18 with the mid-hip after the wrists, then the feet
            _COCO18[:8]
            + ("mid_hip",)
            + _COCO18[8:]
            + ("l_big_toe", "l_small_toe", "l_heel", "r_big_toe", "r_small_toe", "r_heel"),
            "OpenPose BODY_25 model",
            edges=_BODY25_EDGES,
        ),
        KeypointLayout(
            "halpe26",
            _COCO17
            + (
                "head",
                "neck",
                "hip",
                "l_big_toe",
                "r_big_toe",
                "l_small_toe",
                "r_small_toe",
                "l_heel",
                "r_heel",
            ),
            "AlphaPose Halpe full-body 26 keypoints",
            edges=_HALPE26_EDGES,
        ),
    )
}


def detect_layout(poses, layout=None, *, confidence=False, parameter="layout"):
    """The keypoint layout of a pose table.

    ``layout`` when given, else the table's ``attrs["layout"]``, else the
    largest known layout whose ``<keypoint>_x``, ``_y`` (and with
    ``confidence`` ``_c``) columns the table has; ``parameter`` is the name
    the error tells the caller to set.
    """
    if layout is not None:
        return get_layout(layout)
    if "layout" in poses.attrs:
        return get_layout(poses.attrs["layout"])
    columns = set(poses.columns)
    fits = [
        found
        for found in _LAYOUTS.values()
        if set(keypoint_columns(found, confidence=confidence)) <= columns
    ]
    if not fits:
        suffixes = "_x/_y/_c" if confidence else "_x/_y"
        raise ValueError(
            f"The pose table has the <keypoint>{suffixes} columns of no known layout; pass "
            f"{parameter} (one of {list(available_layouts())})."
        )
    return max(fits, key=lambda found: found.n_keypoints)


#: Keypoint names as other tools spell them (MMPose, ultralytics YOLO-pose and
#: the COCO annotations: ``left_shoulder``) -> skcross's name (``l_shoulder``).
#: DataFrame columns are read through this table (see :mod:`skcross.pose._input`).
KEYPOINT_ALIASES = {
    f"{side}_{part}": f"{side[0]}_{part}"
    for side in ("left", "right")
    for part in (
        "eye", "ear", "shoulder", "elbow", "wrist", "hip", "knee", "ankle",
        "big_toe", "small_toe", "heel",
    )
}  # fmt: skip

#: Column suffixes other tools give a keypoint's confidence -> skcross's ``_c``.
CONFIDENCE_SUFFIX_ALIASES = {"_score": "_c"}


def canonical_column(name):
    """skcross's spelling of a keypoint column name, aliases resolved.

    ``"left_shoulder_score"`` -> ``"l_shoulder_c"``; a name that is not an
    alias is returned unchanged.
    """
    if not isinstance(name, str):
        return name
    for suffix, canonical in CONFIDENCE_SUFFIX_ALIASES.items():
        if name.endswith(suffix):
            name = name[: -len(suffix)] + canonical
            break
    keypoint, sep, axis = name.rpartition("_")
    if sep and keypoint in KEYPOINT_ALIASES:
        return keypoint_column(KEYPOINT_ALIASES[keypoint], axis)
    return name


def available_layouts():
    """Return the names of the registered layouts.

    Returns
    -------
    tuple of str
        The names :func:`get_layout` accepts, sorted.

    Examples
    --------
    >>> from skcross import available_layouts
    >>> available_layouts()
    ('body25', 'coco17', 'coco18', 'halpe26')
    """
    return tuple(sorted(_LAYOUTS))


def get_layout(layout):
    """Return the :class:`KeypointLayout` registered under ``layout``.

    Parameters
    ----------
    layout : str or KeypointLayout
        A registry name (see :func:`available_layouts`) or a layout, which is
        returned unchanged.

    Returns
    -------
    KeypointLayout
        The registered layout.

    Raises
    ------
    ValueError
        If the name is not registered; the message lists the known names.

    Examples
    --------
    >>> from skcross import get_layout
    >>> get_layout("coco18").keypoints[:3]
    ('nose', 'neck', 'r_shoulder')
    >>> get_layout("coco17").neck_from
    ('r_shoulder', 'l_shoulder')
    """
    if isinstance(layout, KeypointLayout):
        return layout
    try:
        return _LAYOUTS[layout]
    except (KeyError, TypeError):
        raise ValueError(
            f"Unknown keypoint layout {layout!r}; known layouts are "
            f"{', '.join(map(repr, available_layouts()))}."
        ) from None


#: The channels of a keypoint in a pose table, as column suffixes: its
#: coordinates and its confidence (``<keypoint>_x``, ``_y``, ``_c``).
KEYPOINT_CHANNELS = ("x", "y", "c")


def keypoint_column(keypoint, channel):
    """The name of the pose-table column holding one channel of a keypoint.

    Parameters
    ----------
    keypoint : str
        A keypoint name, e.g. ``"neck"``.
    channel : {"x", "y", "c"}
        Which of :data:`KEYPOINT_CHANNELS`.

    Returns
    -------
    str
        ``"<keypoint>_<channel>"``.

    Examples
    --------
    >>> from skcross.pose._layouts import keypoint_column
    >>> keypoint_column("r_hip", "c")
    'r_hip_c'
    """
    return f"{keypoint}_{channel}"


def split_keypoint_column(name):
    """The ``(keypoint, channel)`` a column name stands for.

    The inverse of :func:`keypoint_column`: ``"r_hip_c"`` -> ``("r_hip", "c")``;
    ``(None, None)`` for a name that is not a string ending in ``_x``, ``_y``
    or ``_c``. Aliases are not resolved (see :func:`canonical_column`).
    """
    if not isinstance(name, str):
        return None, None
    keypoint, sep, channel = name.rpartition("_")
    if not sep or channel not in KEYPOINT_CHANNELS:
        return None, None
    return keypoint, channel


def keypoint_columns(layout, *, confidence=False, keypoints=None):
    """DataFrame column names for the keypoints of ``layout``.

    Parameters
    ----------
    layout : str or KeypointLayout
        Layout whose keypoints name the columns.
    confidence : bool, default=False
        Whether to add a ``<keypoint>_c`` column after each ``_x``/``_y`` pair.
    keypoints : sequence of str, optional
        Restrict to these keypoints (in this order) instead of the whole layout.

    Returns
    -------
    list of str
        ``<keypoint>_x``, ``<keypoint>_y`` (and ``<keypoint>_c``) per keypoint.

    Examples
    --------
    >>> from skcross import keypoint_columns
    >>> keypoint_columns("coco18", keypoints=["neck", "r_hip"])
    ['neck_x', 'neck_y', 'r_hip_x', 'r_hip_y']
    """
    spec = get_layout(layout)
    names = spec.keypoints if keypoints is None else tuple(keypoints)
    # a layout without a neck still gets the derived neck's columns
    known = set(spec.keypoints) | ({"neck"} if spec.neck_from else set())
    unknown = [name for name in names if name not in known]
    if unknown:
        raise ValueError(
            f"Layout {spec.name!r} has no keypoints {unknown}; its keypoints are "
            f"{list(spec.keypoints)}."
        )
    channels = KEYPOINT_CHANNELS if confidence else KEYPOINT_CHANNELS[:2]
    return [keypoint_column(name, channel) for name in names for channel in channels]


@dataclass(frozen=True, eq=False)
class LayoutColumns:
    """A layout resolved once into what reading its poses needs: names, aliases, sources.

    Built by :func:`layout_columns` at the edge (a public function, ``fit``); the
    readers of pose input (:mod:`skcross.pose._input`) and the pose rules read these
    values and call no layout helper again. Read-only and shared: a deep copy is itself.

    Attributes
    ----------
    layout : KeypointLayout
        The layout.
    gathered : tuple of str
        Keypoints the 9 :data:`STABLE_KEYPOINTS` are made from, in order
        (COCO-17 starts with the two shoulders its neck is the midpoint of).
    sources : tuple of tuple of int
        For each stable keypoint, the positions in ``gathered`` of the
        keypoints it is (the midpoint of).
    xy, xyc : tuple of str
        The layout's columns in layout order, without and with confidences.
    index : dict of str -> int
        Each keypoint's position in the layout.
    channels : dict of str -> tuple of str
        Each keypoint's ``(x, y, c)`` column names (a derived neck too).
    canonical : dict of str -> str
        Keypoint column aliases -> skcross's spelling (:func:`canonical_column`:
        ``left_shoulder_score`` -> ``l_shoulder_c``).
    keypoint_like : frozenset of str
        Every ``<keypoint>_x|y|c`` of a registered layout's keypoint or this one's.
    """

    layout: KeypointLayout
    gathered: tuple
    sources: tuple
    xy: tuple
    xyc: tuple
    index: dict
    channels: dict
    canonical: dict
    keypoint_like: frozenset

    def __deepcopy__(self, memo):
        return self


def _column_names(keypoints):
    """Every channel column of ``keypoints`` and each alias of one: ``{name: canonical}``."""
    names = {}
    for keypoint in keypoints:
        for channel in (*KEYPOINT_CHANNELS, "score"):
            name = f"{keypoint}_{channel}"
            names[name] = canonical_column(name)
    return names


_KNOWN_KEYPOINTS = (
    *dict.fromkeys(kp for layout in _LAYOUTS.values() for kp in layout.keypoints),
    "neck",
)
_KNOWN_COLUMNS = _column_names((*_KNOWN_KEYPOINTS, *KEYPOINT_ALIASES))
_RESOLVED = {}


def known_keypoint_column(name):
    """``name`` in skcross's spelling (aliases resolved, :func:`canonical_column`)
    when it is ``<keypoint>_x|y|c`` of a registered layout's keypoint (or the
    derived neck), else None."""
    return _KNOWN_COLUMNS.get(name) if isinstance(name, str) else None


def is_keypoint_column(name):
    """Whether ``name`` is ``<keypoint of some layout>_x|y|c`` (aliases resolved)."""
    return known_keypoint_column(name) is not None


def looks_like_layout(columns):
    """The registered layout whose keypoints ``columns`` name most closely.

    The layout with the largest overlap (Jaccard index) between its keypoints
    and the keypoints named by ``<kp>_x|y|c`` columns; None when the columns
    name no keypoint.
    """
    named = set()
    for column in columns:
        keypoint, channel = split_keypoint_column(str(canonical_column(column)))
        if channel is not None:
            named.add(keypoint)
    best, best_score = None, 0.0
    for name in available_layouts():
        keypoints = set(get_layout(name).keypoints)
        score = len(keypoints & named) / len(keypoints | named)
        if score > best_score:
            best, best_score = name, score
    return best


def layout_columns(layout):
    """The :class:`LayoutColumns` of ``layout`` (a name or a :class:`KeypointLayout`).

    Raises
    ------
    ValueError
        If the layout is unknown or lacks a stable keypoint it cannot derive.

    Examples
    --------
    >>> from skcross.pose._layouts import layout_columns
    >>> coco17 = layout_columns("coco17")
    >>> coco17.gathered[:3], coco17.sources[:2], coco17.channels["neck"]
    (('r_shoulder', 'l_shoulder', 'r_hip'), ((0, 1), (0,)), ('neck_x', 'neck_y', 'neck_c'))
    >>> coco17.canonical["left_shoulder_score"], coco17.xy[:2]
    ('l_shoulder_c', ('nose_x', 'nose_y'))
    """
    layout = get_layout(layout)
    known = _RESOLVED.get(layout.name)
    if known is not None and known.layout is layout:
        return known
    stable = layout.stable_sources()
    gathered = tuple(dict.fromkeys(name for _, names in stable for name in names))
    own = (*layout.keypoints, *(("neck",) if layout.neck_from else ()))
    names = {**_KNOWN_COLUMNS, **_column_names(layout.keypoints)}
    channels = {kp: tuple(keypoint_column(kp, c) for c in KEYPOINT_CHANNELS) for kp in own}
    resolved = LayoutColumns(
        layout=layout,
        gathered=gathered,
        sources=tuple(tuple(gathered.index(name) for name in names_) for _, names_ in stable),
        xy=tuple(name for kp in layout.keypoints for name in channels[kp][:2]),
        xyc=tuple(name for kp in layout.keypoints for name in channels[kp]),
        index={kp: i for i, kp in enumerate(layout.keypoints)},
        channels=channels,
        canonical={name: canonical for name, canonical in names.items() if name != canonical},
        keypoint_like=frozenset(name for name in names.values() if not name.endswith("_score")),
    )
    if _LAYOUTS.get(layout.name) is layout:  # a registered layout is resolved once
        _RESOLVED[layout.name] = resolved
    return resolved
