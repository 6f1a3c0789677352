"""What a 2-D pose estimator (OpenPose, a top-down COCO model) makes of a projected body.

An :class:`EstimatorErrorModel` turns the true projected keypoints of a body
into what an estimator reports: ``x, y, c`` per keypoint, NaN ``x, y`` and
``c = 0`` where it reports nothing. The model (difficulty, confidence, position
error, how misses go together), the calibration of :data:`ESTIMATOR_PRESETS` on
PIE's OpenPose and JAAD's AlphaPose poses (``benchmarks/eval_calibration.py``) and
its sources are in docs/data.rst (the documentation's *Data* page).
"""

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = [
    "ESTIMATOR_PRESETS",
    "FAR_SIDE_WEIGHT",
    "OKS_SIGMAS",
    "EstimatorErrorModel",
    "estimate_keypoints",
    "resolve_estimator",
    "sample_occlusion",
]

#: COCO OKS sigmas per keypoint kind. The neck and mid-hip, which COCO does
#: not annotate, take the shoulders' and hips'; the head (Halpe) the nose's;
#: the feet (BODY_25, Halpe) the ankles'.
OKS_SIGMAS = {
    "nose": 0.026, "eye": 0.025, "ear": 0.035, "shoulder": 0.079, "elbow": 0.072,
    "wrist": 0.062, "hip": 0.107, "knee": 0.087, "ankle": 0.089,
    "neck": 0.079, "mid_hip": 0.107, "head": 0.026,
    "heel": 0.089, "big_toe": 0.089, "small_toe": 0.089,
}  # fmt: skip
#: How much harder a keypoint gets on the side turned away from the camera.
FAR_SIDE_WEIGHT = {
    "eye": 0.9, "ear": 1.2, "shoulder": 0.35, "elbow": 1.0, "wrist": 0.75,
    "hip": 0.3, "knee": 0.45, "ankle": 0.55, "heel": 0.8, "big_toe": 0.8,
    "small_toe": 0.8,
}  # fmt: skip
#: Scale ``s`` of the OKS, the square root of the person's area, per pixel of height.
BODY_SCALE_PER_HEIGHT = 0.45
_FACE = ("nose", "eye")
#: Bottom-up order of what an occluder hides: reach 1 the ankles and feet,
#: 2 also the knees, 3 also the hips.
_REACH = {"ankle": 1, "heel": 1, "big_toe": 1, "small_toe": 1, "knee": 2, "hip": 3}
#: OpenPose's limb tree: a keypoint is attached through the first of these
#: parents that the layout has (same side for sided parts).
_PARENTS = {
    "shoulder": ("neck",), "elbow": ("shoulder",), "wrist": ("elbow",),
    "mid_hip": ("neck",), "hip": ("mid_hip", "neck"), "knee": ("hip",), "ankle": ("knee",),
    "heel": ("ankle",), "big_toe": ("ankle",), "small_toe": ("ankle",),
    "nose": ("neck",), "eye": ("nose",),
}  # fmt: skip
#: Keypoints a COCO-17 model does not predict, and the pair they are the midpoint of.
_DERIVED = {"neck": ("r_shoulder", "l_shoulder"), "mid_hip": ("r_hip", "l_hip")}

_CLEAN_DIFFICULTY = {
    "nose": 0.15, "neck": 0.0, "head": 0.3, "eye": 0.3, "ear": 0.45,
    "shoulder": 0.05, "elbow": 0.35, "wrist": 0.55, "mid_hip": 0.1, "hip": 0.15,
    "knee": 0.2, "ankle": 0.3, "heel": 0.55, "big_toe": 0.55, "small_toe": 0.55,
}  # fmt: skip


@dataclass(frozen=True)
class EstimatorErrorModel:
    """How a family of pose estimators errs: misses, confidences, jitter, swaps.

    The presets are in :data:`ESTIMATOR_PRESETS`; build your own to explore,
    e.g. ``dataclasses.replace(ESTIMATOR_PRESETS["openpose"],
    skeleton_miss_rate=0.0)``. The documentation's *Data* page
    (``docs/data.rst``) gives the model, its calibration and its sources.

    Parameters
    ----------
    name : str
        Shown in the data's ``metadata.estimator`` column.
    parsing : {"tree", "independent"}
        ``"tree"``: OpenPose's bottom-up grouping, a keypoint whose parent
        limb is missing is missing too. ``"independent"``: each keypoint
        thresholded on its own (a top-down model).
    coco17_midpoints : bool
        Whether the neck and mid-hip of a layout that has them are the
        midpoints of the shoulders and hips (a COCO-17 model predicts
        neither).
    neck_at_shoulders : bool
        Whether the reported neck lies at the midpoint of the reported
        shoulders (plus half its own jitter), as OpenPose's does: it was
        trained on COCO, whose neck is the shoulders' midpoint. Its presence
        and confidence stay its own (OpenPose finds the neck of 99.8 % of
        PIE's poses, more often than either shoulder).
    base_difficulty : dict
        Base difficulty per keypoint kind (``"knee"``, ``"neck"``, ...).
    min_confidence : float
        Keypoints with a lower confidence are missing.
    jitter : float
        Position error in units of the COCO annotators' (OKS sigma times the
        body scale).
    occlusion_rate : float
        Probability that an occluder hides the body from the feet up.
    occlusion_reach : tuple of 3 float
        Probabilities that it reaches the ankles, the knees or the hips.
    one_leg_share : float
        Share of the occluders that hide one leg only (either side).
    occlusion_difficulty : float
        Difficulty added to a hidden keypoint (3 hides it for good; about 1
        leaves a top-down model a low-confidence guess).
    skeleton_miss_rate : float
        Probability that no skeleton is found at all.
    gross_error_rate : float
        Probability that a keypoint is grossly misplaced.

    Examples
    --------
    >>> import dataclasses
    >>> from skcross.datasets import ESTIMATOR_PRESETS, make_crossing_poses
    >>> ESTIMATOR_PRESETS["openpose"].skeleton_miss_rate
    0.18
    >>> always_found = dataclasses.replace(ESTIMATOR_PRESETS["openpose"], skeleton_miss_rate=0.0)
    >>> bunch = make_crossing_poses(200, estimator=always_found, as_frame=True, random_state=0)
    >>> sum(bunch.n_undetected.values()), bunch.metadata.estimator.iloc[0]
    (0, 'openpose')
    """

    name: str
    parsing: str = "independent"
    coco17_midpoints: bool = False
    neck_at_shoulders: bool = False
    base_difficulty: dict = field(default_factory=lambda: dict(_CLEAN_DIFFICULTY))
    min_confidence: float = 0.1
    jitter: float = 0.25
    occlusion_rate: float = 0.08
    occlusion_reach: tuple = (0.5, 0.5, 0.0)
    one_leg_share: float = 0.5
    occlusion_difficulty: float = 1.4
    skeleton_miss_rate: float = 0.0
    gross_error_rate: float = 0.004

    def __post_init__(self):
        if self.parsing not in ("tree", "independent"):
            raise ValueError(f"parsing must be 'tree' or 'independent', got {self.parsing!r}.")
        missing = sorted(set(OKS_SIGMAS) - set(self.base_difficulty))
        if missing:
            raise ValueError(f"base_difficulty lacks the keypoint kinds {missing}.")
        reach = np.asarray(self.occlusion_reach, dtype=float)
        if reach.shape != (3,) or (reach < 0).any() or not np.isclose(reach.sum(), 1.0):
            raise ValueError(
                f"occlusion_reach must be 3 non-negative probabilities summing to 1 "
                f"(ankles, knees, hips); got {self.occlusion_reach}."
            )
        for name in ("min_confidence", "occlusion_rate", "one_leg_share",
                     "skeleton_miss_rate", "gross_error_rate"):  # fmt: skip
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {value}.")
        if self.skeleton_miss_rate >= 1.0:
            raise ValueError("skeleton_miss_rate must be below 1 (some skeletons are found).")
        if self.jitter < 0 or self.occlusion_difficulty < 0:
            raise ValueError("jitter and occlusion_difficulty must be non-negative.")


def _topdown_difficulty():
    # the body keypoints' base grows with their OKS sigma: shoulders 0.45,
    # knees 0.61, ankles 0.65, hips 1.01 (the least reliable)
    base = {kind: 0.45 + 20.0 * (sigma - 0.079) for kind, sigma in OKS_SIGMAS.items()}
    base.update(nose=0.2, eye=0.3, ear=0.5, elbow=0.45, wrist=0.65, head=0.3)
    base.update(heel=0.7, big_toe=0.7, small_toe=0.7)
    return base


_TOPDOWN = EstimatorErrorModel(
    "topdown",
    parsing="independent",
    coco17_midpoints=True,
    base_difficulty=_topdown_difficulty(),
    min_confidence=0.3,
    jitter=0.16,
    occlusion_rate=0.2,
    occlusion_reach=(0.3, 0.5, 0.2),
    one_leg_share=0.35,
    occlusion_difficulty=1.2,
    skeleton_miss_rate=0.08,
)

#: ``"alphapose"``'s base difficulty per keypoint kind: set, by bisection, so
#: that the share of keypoints scored below 0.5 matches that of the real
#: AlphaPose Halpe-26 poses of JAAD's train split (``../shared/data/
#: jaad-alphapose``, ``benchmarks/eval_calibration.py``), per kind, left and
#: right pooled: neck 0.023, hip 0.036 (both hips and Halpe's mid-hip), head
#: 0.035, shoulder 0.053, knee 0.059, ear 0.076, ankle 0.085, elbow 0.098, eye
#: 0.101, nose 0.104, heel / toes 0.11-0.12, wrist 0.155. AlphaPose reports
#: every keypoint, guessing with a low score where it sees nothing.
_ALPHAPOSE_DIFFICULTY = {
    "nose": -0.26, "eye": -0.66, "ear": -0.34, "shoulder": 0.23, "elbow": -0.06,
    "wrist": 0.25, "hip": 0.06, "knee": -0.2, "ankle": -0.24, "neck": 0.25,
    "mid_hip": 0.06, "head": 0.34, "heel": -0.23, "big_toe": -0.22, "small_toe": -0.22,
}  # fmt: skip

#: The named error models. ``"clean"``: the generator's near-complete poses
#: (about 93 % with all nine stable keypoints; a well-lit, unoccluded
#: scene). ``"openpose"``: OpenPose COCO-18 / BODY_25, calibrated on PIE set
#: 05 (72 % complete, lower body lost from the feet up, 18 % of skeletons
#: not found). ``"topdown"``: a top-down COCO-17 model thresholded at 0.3
#: (hips least reliable; most poses miss a stable keypoint). ``"alphapose"``:
#: AlphaPose (Halpe-26, top-down), which reports every keypoint with a score,
#: low where it guesses (an occluded or far-side keypoint), calibrated on the
#: real AlphaPose poses of JAAD (how often each kind scores below 0.5); its
#: neck and mid-hip are its own, its skeleton miss rate the person
#: detector's, assumed 8 % as for ``"topdown"``. The data
#: generators also take ``"mixed"``: each pedestrian seen by ``"openpose"``
#: or ``"topdown"`` with equal probability.
ESTIMATOR_PRESETS = {
    "clean": EstimatorErrorModel("clean"),
    "openpose": EstimatorErrorModel(
        "openpose",
        parsing="tree",
        base_difficulty=dict(
            _CLEAN_DIFFICULTY,
            **dict(neck=-0.6, shoulder=0.9, hip=0.0, knee=0.0, ankle=0.3),  # stable
            **dict(nose=1.11, eye=1.05, ear=1.35, elbow=1.35, wrist=1.54),  # the others
        ),
        neck_at_shoulders=True,
        min_confidence=0.1,
        jitter=0.1,
        occlusion_rate=0.24,
        occlusion_reach=(0.28, 0.52, 0.2),
        one_leg_share=0.42,
        occlusion_difficulty=3.0,
        skeleton_miss_rate=0.18,
    ),
    "topdown": _TOPDOWN,
    # a top-down model too (the same occluders, jitter and person detector),
    # unthresholded, with its own neck and mid-hip and guesses under occluders
    "alphapose": replace(
        _TOPDOWN,
        name="alphapose",
        coco17_midpoints=False,
        base_difficulty=dict(_ALPHAPOSE_DIFFICULTY),
        min_confidence=0.0,
        occlusion_difficulty=1.0,
    ),
}
#: The preset names the data generators accept.
ESTIMATOR_NAMES = (*ESTIMATOR_PRESETS, "mixed")


def resolve_estimator(estimator):
    """The models of ``estimator`` and their shares: list of ``(model, weight)``."""
    if isinstance(estimator, EstimatorErrorModel):
        return [(estimator, 1.0)]
    if estimator == "mixed":
        return [(ESTIMATOR_PRESETS["openpose"], 0.5), (ESTIMATOR_PRESETS["topdown"], 0.5)]
    try:
        return [(ESTIMATOR_PRESETS[estimator], 1.0)]
    except (KeyError, TypeError):
        raise ValueError(
            f"Unknown estimator {estimator!r}; choose one of {list(ESTIMATOR_NAMES)} "
            "or pass an EstimatorErrorModel."
        ) from None


def _part(name):
    """``"r_knee"`` -> ``("r", "knee")``; ``"neck"`` -> ``(None, "neck")``."""
    if name[:2] in ("r_", "l_"):
        return name[0], name[2:]
    return None, name


def _mirror(name):
    side, part = _part(name)
    return name if side is None else f"{'l' if side == 'r' else 'r'}_{part}"


def sample_occlusion(rng, n, model, occlusion_rate=None):
    """How high an occluder hides each leg: int array of shape (n, 2), right then left.

    0: nothing hidden; 1 the ankles and feet; 2 also the knee; 3 also the hip.
    ``occlusion_rate`` overrides the model's.
    """
    rate = model.occlusion_rate if occlusion_rate is None else occlusion_rate
    occluded = rng.uniform(size=n) < rate
    reach = np.asarray(model.occlusion_reach, dtype=float)
    reach = 1 + rng.choice(3, size=n, p=reach / reach.sum())
    one_leg = rng.uniform(size=n) < model.one_leg_share
    right = rng.uniform(size=n) < 0.5
    level = np.where(occluded, reach, 0)
    return np.stack(
        [np.where(one_leg & ~right, 0, level), np.where(one_leg & right, 0, level)], axis=1
    )


def estimate_keypoints(
    rng,
    pixels,
    keypoints,
    *,
    height_px,
    side_view,
    facing,
    model=None,
    noise=1.0,
    quality=None,
    occlusion=None,
    occlusion_rate=None,
    skeleton_misses=True,
    image_size=None,
):
    """Noisy keypoints and confidences as a pose estimator would report them.

    Parameters
    ----------
    rng : numpy.random.RandomState
    pixels : dict of ndarray of shape (n, 2)
        True projected keypoints.
    keypoints : sequence of str
        Which keypoints to report, in order.
    height_px : ndarray of shape (n,)
        The person's image height in pixels.
    side_view : ndarray of shape (n,)
        How much the pedestrian's left side faces the camera, in ``[-1, 1]``
        (``-1``: the right side does).
    facing : ndarray of shape (n,)
        How much the pedestrian faces the camera, in ``[-1, 1]``.
    model : EstimatorErrorModel, optional
        Default the ``"clean"`` preset.
    noise : float
        Scales every position error (jitter and gross errors) and, up to 1,
        the swap rates.
    quality : ndarray of shape (n,), optional
        Image-quality term of the difficulty; drawn ``N(0, 0.3)`` per row
        when omitted (a track passes its own, persistent one).
    occlusion : ndarray of int of shape (n, 2), optional
        Occluder reach per leg (see :func:`sample_occlusion`); drawn when
        omitted (a track passes its own).
    occlusion_rate : float, optional
        Overrides the model's when ``occlusion`` is drawn.
    skeleton_misses : bool
        Whether rows lose their whole skeleton with the model's
        ``skeleton_miss_rate`` (a caller that draws them itself passes False).
    image_size : tuple of 2 int, optional
        ``(width, height)``: keypoints reported outside the image are missing
        (before OpenPose's limb tree, which then loses their children).

    Returns
    -------
    ndarray of shape (n, len(keypoints), 3)
        ``x, y, c`` per keypoint; NaN ``x, y`` and ``c = 0`` when missing.
    """
    model = ESTIMATOR_PRESETS["clean"] if model is None else model
    n = height_px.shape[0]
    if quality is None:
        quality = rng.normal(0.0, 0.3, size=n)
    quality = quality + 0.4 * np.log(200.0 / height_px)
    if occlusion is None:
        occlusion = sample_occlusion(rng, n, model, occlusion_rate)
    swap_scale = min(noise, 1.0)
    leg_swap = rng.uniform(size=n) < swap_scale * (0.02 + 0.05 * np.abs(side_view))
    full_swap = rng.uniform(size=n) < swap_scale * 0.01

    names = list(keypoints)
    derived = {}
    if model.coco17_midpoints:
        derived = {k: pair for k, pair in _DERIVED.items() if k in names}
        # the pair a derived keypoint is the midpoint of is estimated even if not reported
        names = names + [p for pair in derived.values() for p in pair if p not in names]
    k = len(names)
    difficulty = np.empty((n, k))
    for j, name in enumerate(names):
        side, part = _part(name)
        d = model.base_difficulty[part] + quality
        if side is not None:
            v = side_view if side == "l" else -side_view
            d = d + FAR_SIDE_WEIGHT.get(part, 0.0) * np.maximum(0.0, -v)
        if part in _FACE:
            d = d + 1.5 * np.maximum(0.0, -facing)
        if part in _REACH:
            legs = (occlusion[:, 0], occlusion[:, 1]) if side is None else (
                occlusion[:, 0 if side == "r" else 1],
            )  # fmt: skip
            hidden = np.maximum.reduce(legs) >= _REACH[part]
            d = d + model.occlusion_difficulty * hidden
        difficulty[:, j] = d
    difficulty += rng.normal(0.0, 0.2, size=(n, k))

    conf = 0.97 / (1.0 + np.exp(2.8 * (difficulty - 0.95)))
    sigma = np.array([OKS_SIGMAS[_part(name)[1]] for name in names])
    scale = BODY_SCALE_PER_HEIGHT * height_px[:, None] * sigma[None, :]
    sd = noise * model.jitter * scale * np.exp(0.9 * np.maximum(difficulty, 0.0))
    xy = np.stack([pixels[name] for name in names], axis=1)
    xy = xy + rng.normal(size=(n, k, 2)) * sd[:, :, None]

    gross = rng.uniform(size=(n, k)) < model.gross_error_rate
    if gross.any():
        angle = rng.uniform(0, 2 * np.pi, size=(n, k))
        dist = noise * rng.uniform(0.10, 0.25, size=(n, k)) * height_px[:, None]
        offset = np.stack([np.cos(angle), np.sin(angle)], axis=2) * dist[:, :, None]
        xy = np.where(gross[:, :, None], xy + offset, xy)
        conf = np.where(gross, rng.uniform(0.3, 0.6, size=(n, k)), conf)

    # left/right swaps exchange what the estimator reports for a pair
    position = {name: j for j, name in enumerate(names)}
    swapped = np.zeros((n, k), dtype=bool)
    for j, name in enumerate(names):
        side, part = _part(name)
        partner = position.get(_mirror(name))
        if side != "r" or partner is None:
            continue
        rows = full_swap | (leg_swap & (part in _REACH and part != "hip"))
        for arr in (xy, conf):
            arr[rows, j], arr[rows, partner] = arr[rows, partner].copy(), arr[rows, j].copy()
        swapped[rows, j] = swapped[rows, partner] = True
    conf = np.where(swapped, conf * rng.uniform(0.6, 0.9, size=(n, k)), conf)
    if model.neck_at_shoulders and {"neck", "r_shoulder", "l_shoulder"} <= position.keys():
        j, a, b = position["neck"], position["r_shoulder"], position["l_shoulder"]
        own_error = xy[:, j] - pixels["neck"]
        xy[:, j] = (xy[:, a] + xy[:, b]) / 2 + 0.5 * own_error

    missing = conf < model.min_confidence
    if image_size is not None:
        x, y = xy[:, :, 0], xy[:, :, 1]
        missing |= (x < 0) | (x >= image_size[0]) | (y < 0) | (y >= image_size[1])
    for name, (a, b) in derived.items():
        j, ia, ib = position[name], position[a], position[b]
        xy[:, j] = (xy[:, ia] + xy[:, ib]) / 2
        conf[:, j] = np.minimum(conf[:, ia], conf[:, ib])
        missing[:, j] = missing[:, ia] | missing[:, ib]
    if model.parsing == "tree":
        # parents come before children in _PARENTS' order of resolution
        for name in sorted(names, key=_depth):
            parent = _parent(name, position)
            if parent is not None:
                missing[:, position[name]] |= missing[:, position[parent]]
    if skeleton_misses and model.skeleton_miss_rate > 0:
        missing |= (rng.uniform(size=n) < model.skeleton_miss_rate)[:, None]
    xy[missing] = np.nan
    conf = np.where(missing, 0.0, conf)
    out = np.concatenate([xy, conf[:, :, None]], axis=2)
    return out[:, : len(keypoints)]


def _parent(name, position):
    side, part = _part(name)
    for candidate in _PARENTS.get(part, ()):
        parent = candidate if _part(candidate)[1] in ("neck", "mid_hip", "nose") else None
        if parent is None:
            parent = f"{side}_{candidate}" if side else candidate
        if parent in position:
            return parent
    return None


def _depth(name):
    """Distance from the neck in the limb tree (parents are resolved first)."""
    part = _part(name)[1]
    depth = 0
    while part in _PARENTS:
        part = _PARENTS[part][0]
        depth += 1
    return depth
