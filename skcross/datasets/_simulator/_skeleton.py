"""A 3-D articulated body: anthropometry and forward kinematics.

Everything is vectorized over poses: each quantity is an array of shape
``(n,)`` and each keypoint comes out as an ``(n, 3)`` array.

Body frame
----------
Metres, origin on the ground below the pelvis centre, axes ``(f, l, u)``:
``f`` the direction the pelvis faces, ``l`` the pedestrian's left, ``u`` up.
Right-side quantities carry the lateral sign ``-1``, left-side ``+1``.

Posture
-------
A posture is a dict of joint angles in radians (arrays of shape ``(n,)``),
keys in :data:`POSTURE_KEYS`:

- ``thigh_r/l``: thigh angle from the vertical in the sagittal plane,
  forward positive (hip flexion relative to an upright pelvis);
- ``hip_abd_r/l``: leg abduction, outward positive (stance width);
- ``knee_r/l``: knee flexion (shank bends backward), positive;
- ``ankle_r/l``: plantar flexion (toes down), positive;
- ``shoulder_r/l``: upper-arm angle from the vertical, forward positive;
- ``arm_abd_r/l``: upper-arm abduction, outward positive;
- ``elbow_r/l``: elbow flexion (forearm forward), positive;
- ``pelvis_yaw``: pelvis rotation about the vertical, positive brings the
  right hip forward;
- ``trunk_yaw``: shoulder-girdle rotation relative to the pelvis, same sign;
- ``trunk_lean``: forward lean of the trunk; ``trunk_side``: lean to the left;
- ``shift_f`` / ``shift_l``: horizontal shift of the pelvis over the feet,
  as a fraction of stature (weight shift);
- ``head_yaw``: head rotation relative to the shoulders, positive to the left.

Postures blend linearly (:func:`blend_postures`), which is how standing turns
into walking in the sequences.
"""

import numpy as np

from ...pose._rules import ANKLE_HEIGHT, HIP_HEIGHT, KNEE_HEIGHT

__all__ = [
    "BODY_KEYPOINTS",
    "POSTURE_KEYS",
    "blend_postures",
    "forward_kinematics",
    "sample_bodies",
    "zero_posture",
]

#: Keypoints the skeleton produces (a superset of every registered layout;
#: ``hip`` is Halpe's name for ``mid_hip`` and ``head`` the top of the head).
BODY_KEYPOINTS = (
    "nose", "neck", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder",
    "l_elbow", "l_wrist", "mid_hip", "r_hip", "r_knee", "r_ankle", "l_hip",
    "l_knee", "l_ankle", "r_eye", "l_eye", "r_ear", "l_ear", "l_big_toe",
    "l_small_toe", "l_heel", "r_big_toe", "r_small_toe", "r_heel", "head",
    "hip",
)  # fmt: skip

_SIDED = ("thigh", "hip_abd", "knee", "ankle", "shoulder", "arm_abd", "elbow")
POSTURE_KEYS = tuple(f"{k}_{s}" for k in _SIDED for s in "rl") + (
    "pelvis_yaw",
    "trunk_yaw",
    "trunk_lean",
    "trunk_side",
    "shift_f",
    "shift_l",
    "head_yaw",
)

# --- anthropometry -----------------------------------------------------------
# Stature in metres: adult men N(1.76, 0.07), adult women N(1.63, 0.065)
# (CDC/NCHS adult means); children U(1.00, 1.45).
ADULT_MALE_STATURE = (1.76, 0.07)
ADULT_FEMALE_STATURE = (1.63, 0.065)
CHILD_STATURE = (1.00, 1.45)
# Segment lengths as fractions of stature, adults. They place the keypoints
# where pose estimators (trained on COCO's annotations) mark them, which is
# not quite at the bone landmarks of Drillis & Contini (Winter's
# "Biomechanics and Motor Control of Human Movement", Fig. 4.1: hip joint
# 0.530 H, knee 0.285 H, ankle 0.039 H). Calibrated on the 1,257 complete
# real OpenPose poses of PIE set 05 (tests/data/pie_openpose_set05): there
# the hips lie at a median 0.413 of the neck-to-ankle span below the neck
# and the knees at 0.713, against 0.37 and 0.68 with Drillis & Contini's
# landmarks; so the hip keypoints sit at 0.506 H and the knees at 0.270 H.
# Those heights are the "body" scale's (skcross.pose._rules), taken from there
# so that the generator and the scale stand on one set of numbers.
THIGH = HIP_HEIGHT - KNEE_HEIGHT  # hip keypoint to knee keypoint, 0.236
SHANK = KNEE_HEIGHT - ANKLE_HEIGHT  # knee to ankle, 0.231
# hip keypoints to the neck of the skeleton (C7/sternum, 0.830 H): 0.830 - HIP_HEIGHT
# (written out: the difference in floats is 0.32399999999999995, not the 0.324
# the generator has always used)
TRUNK = 0.324
#: How far the shoulder keypoints lie below the skeleton's neck, as a
#: fraction of stature: 0.830 - SHOULDER_HEIGHT (Drillis & Contini's
#: shoulder height, 0.818 H), written out for the same reason.
SHOULDER_DROP = 0.012
# Shoulder keypoint to elbow keypoint: 0.160 H, shorter than Drillis &
# Contini's 0.186 H between the joints' landmarks. On the real AlphaPose poses
# of JAAD's train split the elbows lie a median 0.48-0.49 of the
# shoulder-to-hip height below the neck in every class, and not one pose in
# twenty reaches 0.57, where 0.186 H put the median (benchmarks/eval_calibration.py).
UPPER_ARM = 0.160
FOREARM = 0.146
FOOT = 0.152
# Keypoint widths (what a pose estimator marks, narrower than bone breadths):
# shoulder keypoints 0.192 H (men) / 0.180 H (women), hip keypoints 0.115 H
# (men) / 0.126 H (women); each varies per person by N(1, 0.07). Calibrated on
# real poses (benchmarks/eval_calibration.py): on the AlphaPose poses of JAAD's
# train split (../shared/data/jaad-alphapose) the shoulder and hip widths of
# the three classes, in units of the shoulder-to-hip height, have medians of
# 0.30 / 0.44 / 0.59 and 0.19 / 0.26 / 0.36 (C / NC / LONG), which these
# widths give with the generator's views; the shoulders are 1.5-1.6 times as
# wide as the hips on real poses of both estimators (PIE set 05's OpenPose
# 1.5, JAAD's AlphaPose 1.6; these give 1.54). The widths before, 0.225 /
# 0.210 and 0.150 / 0.165, made the synthetic hips a third too wide.
SHOULDER_WIDTH = {"male": 0.192, "female": 0.180}
HIP_WIDTH = {"male": 0.115, "female": 0.126}
WIDTH_SD = 0.07
# The head's centre above the neck (C7) and ahead of it, fractions of stature:
# the head is carried ahead of the shoulders (the ear above or ahead of the
# shoulder joint, the nose 10-12 cm ahead of the ear), so the nose is 0.08 H
# ahead of the neck and the eyes at 0.937 H (Drillis & Contini's eye height,
# 0.936 H). On the real AlphaPose poses of JAAD's train split, crossing
# pedestrians' noses are a median 0.28 shoulder-to-hip heights ahead of the
# neck; the head centred over the neck (0, 0.085 before) gave 0.18.
HEAD_FORWARD = 0.02
HEAD_UP = 0.095
# Leg length relative to stature varies N(1, 0.03) per person.
LEG_SD = 0.03
# Children (childness 1 = stature 1.00 m, 0 = 1.45 m) have relatively shorter
# legs (-8 %), a longer trunk and a larger head (+35 %).
CHILD_LEG = -0.08
CHILD_HEAD = 0.35


def sample_bodies(rng, n, *, child_fraction=0.1):
    """Draw ``n`` bodies: stature and segment lengths in metres.

    Parameters
    ----------
    rng : numpy.random.RandomState
    n : int
    child_fraction : float
        Probability that a body is a child; adults are half men, half women.

    Returns
    -------
    dict of ndarray of shape (n,)
        ``stature``, ``thigh``, ``shank``, ``ankle``, ``trunk``,
        ``upper_arm``, ``forearm``, ``foot``, ``shoulder_width``,
        ``hip_width``, ``head`` (head size factor) and ``child`` (bool).
    """
    child = rng.uniform(size=n) < child_fraction
    male = rng.uniform(size=n) < 0.5
    stature = np.where(
        male, rng.normal(*ADULT_MALE_STATURE, size=n), rng.normal(*ADULT_FEMALE_STATURE, size=n)
    )
    stature = np.where(child, rng.uniform(*CHILD_STATURE, size=n), stature)
    lo, hi = CHILD_STATURE
    childness = np.where(child, np.clip((hi - stature) / (hi - lo), 0, 1), 0.0)
    leg = (1 + CHILD_LEG * childness) * rng.normal(1, LEG_SD, size=n)
    # the trunk takes what the legs give up, so the neck stays near 0.830 H
    trunk = TRUNK + (THIGH + SHANK) * (1 - leg)
    sw = np.where(male, SHOULDER_WIDTH["male"], SHOULDER_WIDTH["female"])
    hw = np.where(male, HIP_WIDTH["male"], HIP_WIDTH["female"])
    return {
        "stature": stature,
        "thigh": THIGH * leg * stature,
        "shank": SHANK * leg * stature,
        "ankle": ANKLE_HEIGHT * stature,
        "trunk": trunk * stature,
        "upper_arm": UPPER_ARM * stature,
        "forearm": FOREARM * stature,
        "foot": FOOT * stature,
        "shoulder_width": sw * stature * rng.normal(1, WIDTH_SD, size=n),
        "hip_width": hw * stature * rng.normal(1, WIDTH_SD, size=n),
        "head": (1 + CHILD_HEAD * childness) * stature,
        "child": child,
    }


def zero_posture(n):
    """An upright posture: every joint angle and shift 0."""
    return {key: np.zeros(n) for key in POSTURE_KEYS}


def blend_postures(a, b, weight):
    """``(1 - weight) * a + weight * b``, key by key (``weight`` broadcasts)."""
    return {key: (1 - weight) * a[key] + weight * b[key] for key in POSTURE_KEYS}


def _yaw(vec, angle):
    """Rotate body-frame vectors ``(n, 3)`` about the vertical by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    fwd, left, up = vec[:, 0], vec[:, 1], vec[:, 2]
    return np.stack([fwd * c - left * s, fwd * s + left * c, up], axis=1)


def _limb(angle, abduction, side):
    """Unit vector of a limb segment hanging at ``angle`` (forward positive)."""
    return np.stack(
        [
            np.sin(angle) * np.cos(abduction),
            side * np.sin(abduction),
            -np.cos(angle) * np.cos(abduction),
        ],
        axis=1,
    )


def _vec(fwd, left, up):
    return np.stack(np.broadcast_arrays(fwd, left, up), axis=1).astype(float)


def forward_kinematics(body, posture):
    """Body-frame 3-D keypoints of ``posture`` for ``body``.

    The pelvis height follows from ground contact: the lowest point of
    either foot (heel, toes) touches the ground, so bent knees lower the
    pelvis and the walking pelvis bobs by itself.

    Returns
    -------
    dict of ndarray of shape (n, 3)
        One entry per name in :data:`BODY_KEYPOINTS`, ``(f, l, u)`` metres.
    """
    H = body["stature"]
    n = H.shape[0]
    zeros = np.zeros(n)
    p = posture
    pelvis = _vec(p["shift_f"] * H, p["shift_l"] * H, body["thigh"] + body["shank"])
    pts = {}
    for s, side in (("r", -1.0), ("l", 1.0)):
        hip = pelvis + _yaw(_vec(zeros, side * body["hip_width"] / 2, zeros), p["pelvis_yaw"])
        thigh = p[f"thigh_{s}"]
        abd = p[f"hip_abd_{s}"]
        shank_angle = thigh - p[f"knee_{s}"]
        knee = hip + body["thigh"][:, None] * _limb(thigh, abd, side)
        ankle = knee + body["shank"][:, None] * _limb(shank_angle, abd, side)
        # foot pitch: perpendicular to the shank, toes up when dorsiflexed
        pitch = shank_angle - p[f"ankle_{s}"]
        toe_out = np.deg2rad(7.0)  # feet point slightly outward
        fdir = _vec(np.cos(pitch) * np.cos(toe_out), side * np.sin(toe_out), np.sin(pitch))
        fup = _vec(-np.sin(pitch), zeros, np.cos(pitch))
        lat = _vec(zeros, side * np.ones(n), zeros)
        foot = body["foot"][:, None]
        drop = body["ankle"][:, None] * fup
        pts[f"{s}_hip"] = hip
        pts[f"{s}_knee"] = knee
        pts[f"{s}_ankle"] = ankle
        pts[f"{s}_heel"] = ankle - 0.28 * foot * fdir - drop
        pts[f"{s}_big_toe"] = ankle + 0.72 * foot * fdir - 0.08 * foot * lat - drop
        pts[f"{s}_small_toe"] = ankle + 0.62 * foot * fdir + 0.12 * foot * lat - drop

    lean, side_lean = p["trunk_lean"], p["trunk_side"]
    trunk = body["trunk"][:, None] * _vec(
        np.sin(lean), np.sin(side_lean), np.cos(lean) * np.cos(side_lean)
    )
    neck = pelvis + trunk
    girdle = p["pelvis_yaw"] + p["trunk_yaw"]
    for s, side in (("r", -1.0), ("l", 1.0)):
        shoulder = neck + _yaw(
            _vec(zeros, side * body["shoulder_width"] / 2, -SHOULDER_DROP * H), girdle
        )
        upper = _limb(p[f"shoulder_{s}"], p[f"arm_abd_{s}"], side)
        fore = _limb(p[f"shoulder_{s}"] + p[f"elbow_{s}"], p[f"arm_abd_{s}"], side)
        elbow = shoulder + body["upper_arm"][:, None] * _yaw(upper, girdle)
        pts[f"{s}_shoulder"] = shoulder
        pts[f"{s}_elbow"] = elbow
        pts[f"{s}_wrist"] = elbow + body["forearm"][:, None] * _yaw(fore, girdle)

    head = body["head"]
    head_yaw = girdle + p["head_yaw"]
    centre = neck + _vec((0.012 * np.sin(lean) + HEAD_FORWARD) * head, zeros, HEAD_UP * head)

    def on_head(fwd, left, up):
        return centre + _yaw(_vec(fwd * head, left * head, up * head), head_yaw)

    pts["neck"] = neck
    pts["nose"] = on_head(0.060, 0.0, -0.010)
    pts["r_eye"] = on_head(0.048, -0.020, 0.012)
    pts["l_eye"] = on_head(0.048, 0.020, 0.012)
    pts["r_ear"] = on_head(0.000, -0.043, 0.005)
    pts["l_ear"] = on_head(0.000, 0.043, 0.005)
    pts["head"] = on_head(0.005, 0.0, 0.090)
    pts["mid_hip"] = (pts["r_hip"] + pts["l_hip"]) / 2
    pts["hip"] = pts["mid_hip"]

    # ground contact: lift or lower everything so the lowest foot point is at 0
    foot_z = np.stack(
        [pts[f"{s}_{part}"][:, 2] for s in "rl" for part in ("heel", "big_toe", "small_toe")],
        axis=1,
    )
    lift = -foot_z.min(axis=1)
    for name in pts:
        pts[name] = pts[name] + _vec(zeros, zeros, lift)
    return {name: pts[name] for name in BODY_KEYPOINTS}
