"""What a 2-D pose estimator (OpenPose, AlphaPose) makes of a projected body.

Each keypoint gets a *difficulty* ``D``, the sum of

- a per-keypoint base (:data:`BASE_DIFFICULTY`: the torso is easy, wrists
  and feet are hard);
- self-occlusion: keypoints on the side turned away from the camera get
  ``FAR_SIDE_WEIGHT[kp] * max(0, -v)``, ``v`` in ``[-1, 1]`` being how much
  that side faces the camera (the far arm of a crossing pedestrian is
  behind the torso); the face gets up to 1.5 more when the pedestrian faces
  away;
- scene occlusion: with probability ``occlusion_rate`` (default 0.08) a
  parked car or another pedestrian hides the lower legs (knees +1.0, ankles
  and feet +1.8);
- per-pose image quality ``N(0, 0.3)`` (blur, light) plus
  ``0.4 log(200 / h)`` for a person ``h`` pixels tall (small people are
  harder);
- per-keypoint noise ``N(0, 0.2)``.

From ``D`` follow, consistently:

- the confidence ``c = 0.97 / (1 + exp(2.8 (D - 0.95)))`` (about 0.9 for an
  easy, visible keypoint, 0.45 at ``D = 1``);
- the position error, Gaussian with standard deviation
  ``noise * 0.008 h exp(0.9 D)`` pixels (about 1.6 px on the neck of a
  200 px person, several times more for an occluded wrist);
- a keypoint with ``c < 0.1`` is missing: confidence 0, coordinates NaN
  (OpenPose writes ``0, 0, 0``);
- with probability 0.004 a keypoint is a gross error, displaced by
  ``noise`` times 10-25 % of ``h``, confidence 0.3-0.6;
- left/right swaps: the legs (hips excepted) swap with probability
  ``0.02 + 0.05 |v|`` (side views, where the legs overlap) and the whole
  body with probability 0.01, both times ``min(noise, 1)``; swapped
  keypoints lose 10-40 % of their confidence.

So ``noise=0`` reports the exact projections (confidences and missing
keypoints still vary).
"""

import numpy as np

__all__ = ["BASE_DIFFICULTY", "FAR_SIDE_WEIGHT", "estimate_keypoints"]

BASE_DIFFICULTY = {
    "nose": 0.15, "neck": 0.0, "head": 0.3, "eye": 0.3, "ear": 0.45,
    "shoulder": 0.05, "elbow": 0.35, "wrist": 0.55, "mid_hip": 0.1, "hip": 0.15,
    "knee": 0.2, "ankle": 0.3, "heel": 0.55, "big_toe": 0.55, "small_toe": 0.55,
}  # fmt: skip
FAR_SIDE_WEIGHT = {
    "eye": 0.9, "ear": 1.2, "shoulder": 0.35, "elbow": 1.0, "wrist": 1.3,
    "hip": 0.3, "knee": 0.45, "ankle": 0.55, "heel": 0.8, "big_toe": 0.8,
    "small_toe": 0.8,
}  # fmt: skip
_FACE = ("nose", "eye")
_LOWER_LEG = {"knee": 1.0, "ankle": 1.8, "heel": 1.8, "big_toe": 1.8, "small_toe": 1.8}
MISSING_BELOW = 0.1
GROSS_ERROR_RATE = 0.004


def _part(name):
    """``"r_knee"`` -> ``("r", "knee")``; ``"neck"`` -> ``(None, "neck")``."""
    if name[:2] in ("r_", "l_"):
        return name[0], name[2:]
    return None, name


def _mirror(name):
    side, part = _part(name)
    return name if side is None else f"{'l' if side == 'r' else 'r'}_{part}"


def estimate_keypoints(
    rng,
    pixels,
    keypoints,
    *,
    height_px,
    side_view,
    facing,
    noise=1.0,
    occlusion_rate=0.08,
    quality=None,
    occluded=None,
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
    noise : float
        Scales every position error (jitter and gross errors) and, up to 1,
        the swap rates.
    occlusion_rate : float
        Probability that the lower legs are hidden by the scene.
    quality : ndarray of shape (n,), optional
        Image-quality term of the difficulty; drawn ``N(0, 0.3)`` per row
        when omitted (a track passes its own, persistent one).
    occluded : ndarray of bool of shape (n,), optional
        Which rows have their lower legs hidden; drawn with
        ``occlusion_rate`` when omitted.

    Returns
    -------
    ndarray of shape (n, len(keypoints), 3)
        ``x, y, c`` per keypoint; NaN ``x, y`` and ``c = 0`` when missing.
    """
    n = height_px.shape[0]
    if quality is None:
        quality = rng.normal(0.0, 0.3, size=n)
    quality = quality + 0.4 * np.log(200.0 / height_px)
    if occluded is None:
        occluded = rng.uniform(size=n) < occlusion_rate
    # half of the scene occlusions hide one leg only (random side)
    one_side = np.where(
        rng.uniform(size=n) < 0.5, "", np.where(rng.uniform(size=n) < 0.5, "r", "l")
    )
    swap_scale = min(noise, 1.0)
    leg_swap = rng.uniform(size=n) < swap_scale * (0.02 + 0.05 * np.abs(side_view))
    full_swap = rng.uniform(size=n) < swap_scale * 0.01

    names = list(keypoints)
    k = len(names)
    difficulty = np.empty((n, k))
    for j, name in enumerate(names):
        side, part = _part(name)
        d = BASE_DIFFICULTY[part] + quality
        if side is not None:
            v = side_view if side == "l" else -side_view
            d = d + FAR_SIDE_WEIGHT.get(part, 0.0) * np.maximum(0.0, -v)
        if part in _FACE:
            d = d + 1.5 * np.maximum(0.0, -facing)
        if part in _LOWER_LEG:
            hit = occluded & ((one_side == "") | (one_side == side))
            d = d + _LOWER_LEG[part] * hit
        difficulty[:, j] = d
    difficulty += rng.normal(0.0, 0.2, size=(n, k))

    conf = 0.97 / (1.0 + np.exp(2.8 * (difficulty - 0.95)))
    sigma = noise * 0.008 * height_px[:, None] * np.exp(0.9 * difficulty)
    xy = np.stack([pixels[name] for name in names], axis=1)
    xy = xy + rng.normal(size=(n, k, 2)) * sigma[:, :, None]

    gross = rng.uniform(size=(n, k)) < GROSS_ERROR_RATE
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
        rows = full_swap | (leg_swap & (part in _LOWER_LEG))
        for arr in (xy, conf):
            arr[rows, j], arr[rows, partner] = arr[rows, partner].copy(), arr[rows, j].copy()
        swapped[rows, j] = swapped[rows, partner] = True
    conf = np.where(swapped, conf * rng.uniform(0.6, 0.9, size=(n, k)), conf)

    missing = conf < MISSING_BELOW
    xy[missing] = np.nan
    conf = np.where(missing, 0.0, conf)
    return np.concatenate([xy, conf[:, :, None]], axis=2)
