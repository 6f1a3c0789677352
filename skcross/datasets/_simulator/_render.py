"""Pedestrians in a scene -> what a pose estimator reports, vectorized.

Shared by :func:`make_crossing_poses` and :func:`make_crossing_sequences`:
per-pedestrian sampling of who they are and where they stand, and the chain
posture -> 3-D keypoints -> ground frame -> pixels -> estimator output.

The scene's ranges (state and heading, speed, distance, lateral offset, children,
looking) are in docs/data.rst (the documentation's *Data* page).
"""

from numbers import Real

import numpy as np

from ._camera import IMAGE_SIZE, place_on_ground, project, sample_cameras
from ._estimator_noise import estimate_keypoints
from ._motion import NC_BEHAVIOURS, sample_arm_style, sample_stance
from ._skeleton import forward_kinematics, sample_bodies

__all__ = ["render", "sample_heading", "sample_pedestrians", "subset", "walking_velocity"]

C_HEADING_JITTER_DEG = 25.0
LONG_HEADING_JITTER_DEG = 30.0
#: Which way standing (NC) pedestrians face. 70 % the road they wait to cross
#: (side-on to the vehicle's camera): on the real JAAD AlphaPose poses of the
#: train split, standing pedestrians' shoulders are a median 0.44 of their
#: shoulder-to-hip height wide, between crossing (0.30) and walking-along
#: (0.59) ones; 50 / 20 / 30 %, as before, gave 0.50 with the calibrated widths.
NC_FACING = {"road": 0.7, "traffic": 0.1, "any": 0.2}
NC_FACING_JITTER_DEG = 30.0
HEADING_WOBBLE_SD_DEG = 3.0
WALK_SPEED_MPS = (0.7, 1.8)
IMAGE_HEIGHT_PX = (150.0, 500.0)
DISTANCE_JITTER_SD = 0.08
LATERAL_M = {"C": (-6.0, 6.0), "LONG": (1.5, 6.0), "NC": (1.5, 7.0)}
#: Image margin kept beside the body, per pixel of its height (half a body width and some).
EDGE_MARGIN_PER_HEIGHT = 0.3
#: Largest bearing at which a track starts (it must stay in the image as it moves).
TRACK_MAX_BEARING_DEG = 25.0
FEET_BELOW_CENTRE_PX = 480.0
CHILD_FRACTION = 0.1
LOOKING_PROBABILITY = 0.3
MAX_HEAD_YAW_DEG = 70.0


def subset(d, index):
    """Index every array of a (possibly nested) dict of arrays."""
    return {k: subset(v, index) if isinstance(v, dict) else v[index] for k, v in d.items()}


def sample_heading(rng, labels):
    """Walking heading (C, LONG) or standing facing (NC), radians."""
    n = labels.shape[0]
    lateral = np.where(rng.uniform(size=n) < 0.5, 90.0, -90.0)
    lateral += rng.uniform(-C_HEADING_JITTER_DEG, C_HEADING_JITTER_DEG, size=n)
    along = np.where(rng.uniform(size=n) < 0.5, 0.0, 180.0)
    along += rng.uniform(-LONG_HEADING_JITTER_DEG, LONG_HEADING_JITTER_DEG, size=n)
    kind = rng.choice(3, size=n, p=[NC_FACING[k] for k in ("road", "traffic", "any")])
    jitter = rng.uniform(-NC_FACING_JITTER_DEG, NC_FACING_JITTER_DEG, size=n)
    road = np.where(rng.uniform(size=n) < 0.5, 90.0, -90.0) + jitter
    facing = np.select([kind == 0, kind == 1], [road, 180.0 + jitter], rng.uniform(0, 360, size=n))
    deg = np.select([labels == "C", labels == "LONG"], [lateral, along], facing)
    return np.deg2rad(deg)


def check_nc_behaviours(nc_behaviours):
    """The behaviours and their weights of an ``nc_behaviours`` parameter (default
    :data:`~._motion.NC_BEHAVIOURS`): known names, finite weights of at least 0, not
    all 0. The one rule of ``make_crossing_poses`` and ``make_crossing_sequences``."""
    weights = NC_BEHAVIOURS if nc_behaviours is None else nc_behaviours
    unknown = sorted(set(weights) - set(NC_BEHAVIOURS), key=str)
    if unknown:
        raise ValueError(
            f"nc_behaviours has unknown behaviours {unknown}; they are {list(NC_BEHAVIOURS)}."
        )
    names = np.array(list(weights))
    bad = {k: v for k, v in weights.items() if not _weight(v)}
    if bad:
        raise ValueError(f"nc_behaviours weights must be finite numbers of at least 0; got {bad}.")
    prob = np.array([weights[k] for k in names], dtype=float)
    if not prob.sum() > 0:
        raise ValueError(f"nc_behaviours gives every behaviour weight 0: {dict(weights)}.")
    return names, prob


def _weight(value):
    return (
        isinstance(value, Real)
        and not isinstance(value, bool)
        and np.isfinite(value)
        and value >= 0
    )


def sample_pedestrians(rng, labels, *, nc_behaviours=None, max_bearing_deg=None):
    """Who each pedestrian is, how they move and where they are.

    Parameters
    ----------
    rng : numpy.random.RandomState
    labels : ndarray of str of shape (n,)
        The pedestrian's (first) state; sets the lateral offset and heading.
    nc_behaviours : dict, optional
        Probabilities of the standing behaviours; default
        :data:`~._motion.NC_BEHAVIOURS`.
    max_bearing_deg : float, optional
        Limit the bearing to this; default anywhere the whole body is in the
        image.

    Returns
    -------
    dict
        ``body``, ``camera``, ``arms``, ``stance``, ``pacing`` (dicts of
        arrays) and arrays ``behaviour``, ``heading``, ``speed``,
        ``distance``, ``lateral``, ``phase``.
    """
    n = labels.shape[0]
    names, prob = check_nc_behaviours(nc_behaviours)
    behaviour = names[rng.choice(names.size, size=n, p=prob / prob.sum())]
    body = sample_bodies(rng, n, child_fraction=CHILD_FRACTION)
    camera = sample_cameras(rng, n)
    stance, pacing = sample_stance(rng, behaviour, body)
    lo, hi = np.log(IMAGE_HEIGHT_PX)
    height_px = np.exp(rng.uniform(lo, hi, size=n))
    distance = camera["focal"] * body["stature"] / height_px
    distance = np.maximum(distance, camera["focal"] * camera["height"] / FEET_BELOW_CENTRE_PX)
    either = np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0)
    lateral = np.select(
        [labels == "C", labels == "LONG"],
        [rng.uniform(*LATERAL_M["C"], size=n), either * rng.uniform(*LATERAL_M["LONG"], size=n)],
        either * rng.uniform(*LATERAL_M["NC"], size=n),
    )
    # the whole body stays in the image: |X| / Z <= (half width - margin) / f
    half_width = IMAGE_SIZE[0] / 2 - EDGE_MARGIN_PER_HEIGHT * height_px
    limit = distance * half_width / camera["focal"]
    if max_bearing_deg is not None:
        limit = np.minimum(limit, distance * np.tan(np.deg2rad(max_bearing_deg)))
    return {
        "body": body,
        "camera": camera,
        "arms": sample_arm_style(rng, n),
        "stance": stance,
        "pacing": pacing,
        "behaviour": behaviour,
        "heading": sample_heading(rng, labels),
        "speed": rng.uniform(*WALK_SPEED_MPS, size=n),
        "distance": distance,
        "lateral": np.clip(lateral, -limit, limit),
        "phase": rng.uniform(size=n),
    }


def walking_velocity(heading, speed):
    """Ground velocity ``(dX, dZ)`` in m/s of walking along ``heading``."""
    return np.stack([np.sin(heading), np.cos(heading)], axis=1) * speed[:, None]


def _wrap(angle):
    return (angle + np.pi) % (2 * np.pi) - np.pi


def _view(position, facing):
    """How much the left side and the front face the camera, in [-1, 1]."""
    to_cam = -position / np.linalg.norm(position, axis=1, keepdims=True)
    left = np.stack([-np.cos(facing), np.sin(facing)], axis=1)
    front = np.stack([np.sin(facing), np.cos(facing)], axis=1)
    return (left * to_cam).sum(axis=1), (front * to_cam).sum(axis=1)


def render(
    rng, *, body, camera, posture, position, facing, looking, keypoints, models, family, **errors
):
    """Estimator output for bodies in ``posture`` at ``position`` facing ``facing``.

    Parameters
    ----------
    rng : numpy.random.RandomState
    body, camera : dict
        Per-pose bodies and cameras.
    posture : dict
        Per-pose joint angles; ``head_yaw`` is set here from ``looking``.
    position : ndarray of shape (n, 2)
        Ground position ``(X, Z)`` in metres.
    facing : ndarray of shape (n,)
        Heading of the pelvis, radians.
    looking : ndarray of bool of shape (n,)
        Whether the head turns toward the camera.
    keypoints : sequence of str
        Keypoints to report, in order.
    models : list of EstimatorErrorModel
        The estimators that see the poses.
    family : ndarray of int of shape (n,)
        Which of ``models`` sees each pose.
    **errors
        ``noise``, ``occlusion_rate``, ``skeleton_misses`` and per-row
        ``quality``, ``occlusion``: see
        :func:`~._estimator_noise.estimate_keypoints`.

    Returns
    -------
    poses : ndarray of shape (n, len(keypoints), 3)
        ``x, y, c`` per keypoint in pixels.
    height_px : ndarray of shape (n,)
        The person's true image height.
    """
    n = facing.shape[0]
    # head yaw toward the camera, positive to the left (= decreasing heading)
    to_cam = np.arctan2(-position[:, 0], -position[:, 1])
    turn = np.clip(-_wrap(to_cam - facing), *np.deg2rad([-MAX_HEAD_YAW_DEG, MAX_HEAD_YAW_DEG]))
    posture = dict(posture, head_yaw=np.where(looking, turn, 0.0))
    ground = place_on_ground(forward_kinematics(body, posture), position, facing)
    ends = {
        "base": np.stack([position[:, 0], np.zeros(n), position[:, 1]], axis=1),
        "top": np.stack([position[:, 0], body["stature"], position[:, 1]], axis=1),
    }
    ends = project(ends, camera)
    height_px = ends["base"][:, 1] - ends["top"][:, 1]
    side_view, front_view = _view(position, facing)
    pixels = project(ground, camera)
    poses = np.empty((n, len(keypoints), 3))
    per_row = {k: v for k, v in errors.items() if isinstance(v, np.ndarray)}
    shared = {k: v for k, v in errors.items() if k not in per_row}
    for index, model in enumerate(models):
        rows = np.flatnonzero(family == index)
        poses[rows] = estimate_keypoints(
            rng,
            subset(pixels, rows),
            keypoints,
            height_px=height_px[rows],
            side_view=side_view[rows],
            facing=front_view[rows],
            model=model,
            image_size=IMAGE_SIZE,  # the estimator sees nothing outside the image
            **subset(per_row, rows),
            **shared,
        )
    return poses, height_px
