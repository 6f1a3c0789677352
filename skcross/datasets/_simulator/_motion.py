"""Walking and standing postures for the synthetic pedestrians.

The gait cycle (Winter's normal-gait curves), step length and cadence, the four
standing behaviours and the arms are described, with their ranges, in docs/data.rst
(the documentation's *Data* page).
"""

import numpy as np

from ._skeleton import blend_postures, zero_posture

__all__ = [
    "KNEE_FLEXION",
    "NC_BEHAVIOURS",
    "PACING_RATE_HZ",
    "RELAXED_ELBOW_DEG",
    "STILL_ABDUCTION_DEG",
    "STILL_ELBOW_DEG",
    "THIGH_EXCURSION",
    "WALK_ABDUCTION_DEG",
    "pedestrian_posture",
    "apply_arm_style",
    "cadence",
    "gait_posture",
    "sample_arm_style",
    "sample_stance",
    "standing_posture",
    "step_length",
]

#: Pacing in place, cycles per second.
PACING_RATE_HZ = 0.6

#: Standing behaviours and their default probabilities.
NC_BEHAVIOURS = {"still": 0.8, "pacing": 0.08, "ready": 0.07, "shifting": 0.05}
#: "still": each leg's abduction (outward positive), uniform, degrees. Negative:
#: the feet stand closer together than the hip keypoints, as people stand (a
#: relaxed stance puts the ankles some 10-20 cm apart, the hip keypoints are
#: about 20 cm apart). On the real JAAD AlphaPose poses of the train split,
#: standing pedestrians' knees and ankles are 0.86 and 0.80 times as far apart
#: as their hips (medians); 0-5 degrees outward, as before, gave 1.12 and 1.25.
STILL_ABDUCTION_DEG = (-4.0, 0.0)
#: Walking: each leg's abduction, degrees. The feet land close to the line of
#: progression (step width about 8-10 cm between the ankles, narrower than
#: the hips): the legs slope inward. +2 before put walkers' ankles wider
#: apart than their hips, which real walkers' are not (JAAD AlphaPose, LONG:
#: knees 0.92, ankles 0.91 of the hip width).
WALK_ABDUCTION_DEG = -3.0
#: Walking: thigh excursion at 1.35 m/s relative to Winter's curve (``_THIGH``,
#: read off the hip angle less the pelvic tilt) and the knee and ankle
#: flexion's: set so that real crossing (C) walkers' knee and ankle spreads and
#: image knee angles (JAAD AlphaPose train split: medians 0.36 and 0.60
#: shoulder-to-hip heights, 22 degrees) are reproduced (1.1 and 1.0 before:
#: knees 0.30, ankles 0.63, 24 degrees).
THIGH_EXCURSION = 1.17
KNEE_FLEXION = 0.9
#: Elbow flexion of a walker's hanging arm (more as it swings forward) and of
#: a standing one's (uniform), degrees. Relaxed arms are bent: on the real
#: AlphaPose poses of JAAD's train split the image elbow angle has a median of
#: 29 (C) and 35 (NC) degrees; 12 and 5-20 before gave 20 and 17.
RELAXED_ELBOW_DEG = 22.0
STILL_ELBOW_DEG = (10.0, 45.0)
#: "still": standard deviation of each thigh's angle (one foot ahead), degrees
STILL_FOOT_SD_DEG = 2.5
#: "still": the relaxed knee of a contrapposto stance flexes up to this, degrees
STILL_RELAXED_KNEE_DEG = 10.0

_REF_SPEED = 1.35  # m/s, the speed at which the reference curves are given


def _deg(x):
    return np.deg2rad(x)


def step_length(speed, stature):
    """Step length in metres: ``0.415 H (v / 1.35)^0.55``."""
    return 0.415 * stature * (np.maximum(speed, 0.05) / _REF_SPEED) ** 0.55


def cadence(speed, stature):
    """Steps per second at ``speed`` (m/s) for a person of ``stature`` (m)."""
    return np.maximum(speed, 0.0) / step_length(speed, stature)


# Normal-gait sagittal curves at 1.35 m/s, degrees against % of the cycle
# (right heel strike at 0), read off Winter (1991), Figs. 2.14-2.16; the thigh
# is the hip angle less ~10 degrees of anterior pelvic tilt.
_CYCLE = np.array([0, 10, 20, 30, 40, 50, 55, 60, 65, 70, 75, 80, 85, 90, 95, 100]) / 100
_THIGH = np.array([22, 20, 12, 5, -3, -10, -11, -7, 0, 10, 17, 21, 23, 23, 22, 22.0])
_KNEE = np.array([3, 15, 16, 9, 5, 9, 20, 35, 50, 59, 58, 45, 28, 12, 4, 3.0])
_ANKLE = np.array([0, 4, -3, -7, -10, -6, 2, 14, 16, 8, 3, 0, -2, -2, -1, 0.0])
_THIGH_MEAN = 6.0


def _curve(table, phase):
    return _deg(np.interp(phase % 1.0, _CYCLE, table, period=1.0))


def gait_posture(phase, speed, body, *, amplitude=1.0, knee_amplitude=None):
    """Joint angles of a walking person at gait ``phase``.

    Parameters
    ----------
    phase : ndarray of shape (n,)
        Gait phase in cycles; 0 is right heel strike.
    speed : ndarray of shape (n,)
        Walking speed in m/s; sets step length, knee flexion and arm swing.
    body : dict
        From :func:`~._skeleton.sample_bodies`.
    amplitude : float or ndarray, default=1.0
        Scales hip, arm, pelvis and trunk motion (0 = no motion).
    knee_amplitude : float or ndarray, optional
        Scales the knee and ankle motion; default ``amplitude``. Pacing in
        place lifts the knees more than it swings the thighs.

    Returns
    -------
    dict
        A posture (see :mod:`._skeleton`).
    """
    phase = np.asarray(phase, dtype=float)
    n = phase.shape[0]
    a = np.broadcast_to(np.asarray(amplitude, dtype=float), (n,))
    ka = a if knee_amplitude is None else np.broadcast_to(knee_amplitude, (n,))
    s = np.asarray(speed, dtype=float) / _REF_SPEED
    # thigh excursion follows the step length, knee and ankle less so
    stride = THIGH_EXCURSION * (
        step_length(speed, body["stature"]) / step_length(_REF_SPEED, body["stature"])
    )
    joint = KNEE_FLEXION * np.maximum(s, 0.05) ** 0.4
    mean = _deg(_THIGH_MEAN)
    p = zero_posture(n)
    for side, ph in (("r", phase), ("l", phase + 0.5)):
        thigh = _curve(_THIGH, ph) - mean
        p[f"thigh_{side}"] = a * (mean + stride * thigh)
        p[f"knee_{side}"] = _deg(3.0) + ka * joint * (_curve(_KNEE, ph) - _deg(3.0))
        p[f"ankle_{side}"] = ka * joint * _curve(_ANKLE, ph)
        p[f"hip_abd_{side}"] = np.full(n, _deg(WALK_ABDUCTION_DEG))
        # the arm swings against the leg of its side
        arm = -a * _deg(4.0 + 12.0 * s) * thigh / _deg(17.0)
        p[f"shoulder_{side}"] = arm + _deg(2.0)
        p[f"elbow_{side}"] = _deg(RELAXED_ELBOW_DEG) + 0.7 * np.maximum(arm, 0.0)
        p[f"arm_abd_{side}"] = np.full(n, _deg(6.0))
    p["pelvis_yaw"] = a * _deg(4.0) * np.cos(2 * np.pi * phase)
    p["trunk_yaw"] = -1.6 * p["pelvis_yaw"]  # shoulders counter-rotate
    p["trunk_lean"] = a * _deg(2.0 + 4.0 * np.clip(s - 1.0, -0.5, 1.0))
    p["trunk_side"] = a * _deg(1.5) * np.sin(2 * np.pi * phase)
    p["shift_l"] = -a * 0.012 * np.sin(2 * np.pi * phase)
    return p


def sample_arm_style(rng, n):
    """Per-pedestrian arm style: which forearms are held up, and how.

    Hanging and swinging (60 %), one arm bent holding a phone or bag (30 %),
    both bent (10 %). A held arm stops swinging: shoulder 10-30 degrees
    forward, elbow 60-110 degrees.

    Returns
    -------
    dict of ndarray of shape (n,)
        ``held_r``, ``held_l`` (bool) and the held ``shoulder_*``, ``elbow_*``
        angles in radians.
    """
    style = rng.choice(3, size=n, p=[0.6, 0.3, 0.1])
    right_first = rng.uniform(size=n) < 0.5
    arms = {
        "held_r": (style == 2) | ((style == 1) & right_first),
        "held_l": (style == 2) | ((style == 1) & ~right_first),
    }
    for s in "rl":
        arms[f"shoulder_{s}"] = _deg(rng.uniform(10, 30, size=n))
        arms[f"elbow_{s}"] = _deg(rng.uniform(60, 110, size=n))
    return arms


def apply_arm_style(posture, arms):
    """Hold the arms of ``arms`` (per pose) still; modifies and returns ``posture``."""
    for s in "rl":
        held = arms[f"held_{s}"]
        for joint in ("shoulder", "elbow"):
            key = f"{joint}_{s}"
            posture[key] = np.where(held, arms[key], posture[key])
    return posture


def sample_stance(rng, behaviour, body):
    """Per-pedestrian standing stance (the static part of a standing posture).

    Parameters
    ----------
    rng : numpy.random.RandomState
    behaviour : ndarray of str of shape (n,)
        One of :data:`NC_BEHAVIOURS` per pedestrian.
    body : dict
        From :func:`~._skeleton.sample_bodies`.

    Returns
    -------
    stance : dict
        A posture.
    pacing : dict of ndarray of shape (n,)
        ``amplitude`` and ``knee_amplitude`` of the pacing cycle (0 unless
        the behaviour is ``"pacing"``).
    """
    n = behaviour.shape[0]
    p = zero_posture(n)
    u = rng.uniform
    loaded_right = u(size=n) < 0.5
    side_sign = np.where(loaded_right, -1.0, 1.0)  # towards the loaded leg

    # still: the baseline every behaviour starts from
    for s in "rl":
        p[f"hip_abd_{s}"] = _deg(u(*STILL_ABDUCTION_DEG, size=n))
        p[f"thigh_{s}"] = _deg(rng.normal(0, STILL_FOOT_SD_DEG, size=n))
        p[f"knee_{s}"] = _deg(u(0, 6, size=n))
        p[f"shoulder_{s}"] = _deg(rng.normal(0, 5, size=n))
        p[f"elbow_{s}"] = _deg(u(*STILL_ELBOW_DEG, size=n))
        p[f"arm_abd_{s}"] = _deg(u(3, 10, size=n))
    relaxed = u(size=n) < 0.5
    relax = _deg(u(0, STILL_RELAXED_KNEE_DEG, size=n)) * relaxed
    p["knee_l"] = p["knee_l"] + np.where(loaded_right, relax, 0.0)
    p["knee_r"] = p["knee_r"] + np.where(loaded_right, 0.0, relax)
    p["shift_l"] = side_sign * u(0, 0.03, size=n) * relaxed
    p["trunk_side"] = -side_sign * _deg(u(0, 3, size=n)) * relaxed
    p["trunk_lean"] = _deg(rng.normal(1, 3, size=n))
    p["pelvis_yaw"] = _deg(rng.normal(0, 5, size=n))
    p["trunk_yaw"] = _deg(rng.normal(0, 4, size=n))

    ready = behaviour == "ready"
    front_right = u(size=n) < 0.5
    fwd, back = _deg(u(10, 22, size=n)), -_deg(u(3, 12, size=n))
    knee_front, knee_back = _deg(u(3, 15, size=n)), _deg(u(0, 25, size=n))
    heel_lift = _deg(u(0, 20, size=n))
    for s, front in (("r", front_right), ("l", ~front_right)):
        p[f"thigh_{s}"] = np.where(ready, np.where(front, fwd, back), p[f"thigh_{s}"])
        p[f"knee_{s}"] = np.where(ready, np.where(front, knee_front, knee_back), p[f"knee_{s}"])
        p[f"ankle_{s}"] = np.where(ready & ~front, heel_lift, p[f"ankle_{s}"])
    p["trunk_lean"] = np.where(ready, _deg(u(3, 10, size=n)), p["trunk_lean"])
    p["shift_f"] = np.where(ready, u(-0.01, 0.03, size=n), p["shift_f"])

    shifting = behaviour == "shifting"
    knee, thigh, abd = _deg(u(10, 35, size=n)), _deg(u(-8, 15, size=n)), _deg(u(0, 12, size=n))
    for s, free in (("r", ~loaded_right), ("l", loaded_right)):
        here = shifting & free
        p[f"knee_{s}"] = np.where(here, knee, p[f"knee_{s}"])
        p[f"thigh_{s}"] = np.where(here, thigh, p[f"thigh_{s}"])
        p[f"hip_abd_{s}"] = np.where(here, abd, p[f"hip_abd_{s}"])
    p["shift_l"] = np.where(shifting, side_sign * u(0.015, 0.04, size=n), p["shift_l"])

    pacing = behaviour == "pacing"
    pace = {
        "amplitude": np.where(pacing, u(0.15, 0.45, size=n), 0.0),
        "knee_amplitude": np.where(pacing, u(0.40, 0.75, size=n), 0.0),
    }
    return p, pace


_PACING_KEYS = ("thigh_r", "thigh_l", "knee_r", "knee_l", "ankle_r", "ankle_l")


def standing_posture(stance, pacing, body, phase, sway):
    """Standing postures over time: stance plus sway plus pacing.

    Parameters
    ----------
    stance, pacing : dict
        From :func:`sample_stance`, indexed per pose.
    body : dict
        Bodies, indexed per pose.
    phase : ndarray of shape (n,)
        Phase of the pacing cycle (cycles).
    sway : ndarray of shape (n,)
        Postural sway in ``[-1, 1]``: 0.6 % of stature sideways and 1.5
        degrees of trunk lean at its extremes.

    Returns
    -------
    dict
        A posture.
    """
    p = {key: value.copy() for key, value in stance.items()}
    p["shift_l"] = p["shift_l"] + 0.006 * sway
    p["trunk_side"] = p["trunk_side"] + _deg(1.5) * sway
    pacing_rows = pacing["amplitude"] > 0
    if pacing_rows.any():
        gait = gait_posture(
            phase,
            np.full(phase.shape[0], _REF_SPEED),
            body,
            amplitude=pacing["amplitude"],
            knee_amplitude=pacing["knee_amplitude"],
        )
        for key in _PACING_KEYS:
            p[key] = np.where(pacing_rows, gait[key], p[key])
        p["shift_l"] = np.where(pacing_rows, p["shift_l"] + gait["shift_l"], p["shift_l"])
    return p


def pedestrian_posture(peds, *, gait_phase, walking, time, sway_period):
    """Per-frame postures of pedestrians between standing and walking.

    Parameters
    ----------
    peds : dict
        From :func:`~._render.sample_pedestrians`, indexed per frame.
    gait_phase : ndarray of shape (n,)
        Gait phase of the walking posture.
    walking : ndarray of shape (n,)
        Share of walking in the posture: 0 stands, 1 walks, in between is a
        person starting or stopping.
    time : ndarray of shape (n,)
        Seconds; drives the pacing cycle (:data:`PACING_RATE_HZ`) and the
        sway.
    sway_period : float or ndarray of shape (n,)
        Period of the standing sway, seconds.

    Returns
    -------
    dict
        A posture, the pedestrian's arm style applied.
    """
    walk = gait_posture(gait_phase, peds["speed"], peds["body"])
    stand = standing_posture(
        peds["stance"],
        peds["pacing"],
        peds["body"],
        phase=peds["phase"] + PACING_RATE_HZ * time,
        sway=np.sin(2 * np.pi * (time / sway_period + peds["phase"])),
    )
    return apply_arm_style(blend_postures(stand, walk, walking), peds["arms"])
