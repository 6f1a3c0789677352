"""Small hand-made COCO-18 pose sets for the harness tests (no data module needed).

Each pedestrian keeps one state for all of its poses:
NC stands facing the camera (legs together), C walks across it (seen from the
side: narrow shoulders, legs apart in x), LONG walks toward or away from it
(wide shoulders, one foot higher than the other).
"""

import numpy as np

from skcross import get_layout

_LAYOUT = get_layout("coco18")

# (x, y) per keypoint for a pose 100 units tall, neck at the origin
_BASE = {
    "nose": (0, -12),
    "neck": (0, 0),
    "r_eye": (-3, -15),
    "l_eye": (3, -15),
    "r_ear": (-6, -13),
    "l_ear": (6, -13),
    "r_elbow": (-20, 22),
    "l_elbow": (20, 22),
    "r_wrist": (-21, 42),
    "l_wrist": (21, 42),
}


def _body(state, rng):
    wide = 18 if state != "C" else 4
    hips = 10 if state != "C" else 3
    body = dict(_BASE)
    body.update(
        {
            "r_shoulder": (-wide, 4),
            "l_shoulder": (wide, 4),
            "r_hip": (-hips, 45),
            "l_hip": (hips, 45),
        }
    )
    if state == "NC":
        legs = {
            "r_knee": (-hips, 70),
            "l_knee": (hips, 70),
            "r_ankle": (-hips, 95),
            "l_ankle": (hips, 95),
        }
    elif state == "C":
        stride = rng.uniform(14, 24)
        legs = {
            "r_knee": (-stride / 2, 70),
            "l_knee": (stride / 2, 70),
            "r_ankle": (-stride, 95),
            "l_ankle": (stride, 94),
        }
    else:
        lift = rng.uniform(6, 12)
        legs = {
            "r_knee": (-hips, 70 - lift / 2),
            "l_knee": (hips, 70),
            "r_ankle": (-hips, 95 - lift),
            "l_ankle": (hips, 95),
        }
    body.update(legs)
    return np.array([body[name] for name in _LAYOUT.keypoints], dtype=float)


def crossing_poses(n_pedestrians=24, poses_per_pedestrian=8, *, noise=4.0, seed=0):
    """``X (n, 54)`` coco18 with confidences, ``y`` states, ``groups`` pedestrian ids."""
    rng = np.random.RandomState(seed)
    states = np.resize(["C", "NC", "LONG"], n_pedestrians)
    X, y, groups = [], [], []
    for ped, state in enumerate(states):
        scale, origin = rng.uniform(0.6, 2.0), rng.uniform(100, 900, size=2)
        body = _body(state, rng)
        for _ in range(poses_per_pedestrian):
            xy = origin + scale * (body + rng.normal(0, noise, size=body.shape))
            conf = rng.uniform(0.5, 1.0, size=(len(body), 1))
            X.append(np.hstack([xy, conf]).ravel())
            y.append(state)
            groups.append(f"ped_{ped}")
    return np.array(X), np.array(y, dtype=object), np.array(groups)


def write_poses_csv(path, **kwargs):
    """:func:`crossing_poses` as the CSV ``skcross compare --data`` reads."""
    import pandas as pd

    from skcross import keypoint_columns

    X, y, groups = crossing_poses(**kwargs)
    frame = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    frame.insert(0, "label", y)
    frame.insert(0, "ped_id", groups)
    frame.to_csv(path, index=False)
    return path
