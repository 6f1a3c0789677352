"""A separable toy problem in raw COCO-18 pixels, for pipeline tests."""

import numpy as np

from skcross import get_layout

# a standing body in metres, y down, neck at the origin (x, y per keypoint)
_BODY = {
    "nose": (0.0, -0.2), "neck": (0.0, 0.0), "r_shoulder": (-0.2, 0.0),
    "r_elbow": (-0.25, 0.3), "r_wrist": (-0.25, 0.55), "l_shoulder": (0.2, 0.0),
    "l_elbow": (0.25, 0.3), "l_wrist": (0.25, 0.55), "r_hip": (-0.12, 0.55),
    "r_knee": (-0.12, 0.95), "r_ankle": (-0.12, 1.35), "l_hip": (0.12, 0.55),
    "l_knee": (0.12, 0.95), "l_ankle": (0.12, 1.35), "r_eye": (-0.03, -0.23),
    "l_eye": (0.03, -0.23), "r_ear": (-0.07, -0.2), "l_ear": (0.07, -0.2),
}  # fmt: skip


def make_toy_poses(n_per_class=60, seed=0):
    """Raw COCO-18 poses (x, y, c) for C (stride in x), NC (feet together),
    LONG (narrow, one foot raised), at random pixel scales and positions."""
    rng = np.random.RandomState(seed)
    names = get_layout("coco18").keypoints
    base = np.array([_BODY[name] for name in names])
    r_ankle, l_ankle = names.index("r_ankle"), names.index("l_ankle")
    r_knee, l_knee = names.index("r_knee"), names.index("l_knee")
    poses, labels = [], []
    for label in ("C", "NC", "LONG"):
        for _ in range(n_per_class):
            p = base + rng.normal(0, 0.015, base.shape)
            if label == "C":
                stride = rng.uniform(0.25, 0.4)
                p[[r_ankle, r_knee], 0] -= [stride, stride / 2]
                p[[l_ankle, l_knee], 0] += [stride, stride / 2]
            elif label == "LONG":
                lift = rng.uniform(0.12, 0.2)
                p[:, 0] *= 0.6  # seen from the front: narrower
                p[[r_ankle, r_knee], 1] -= [lift, lift / 2]
            scale = rng.uniform(100, 400)  # pixels per metre
            offset = rng.uniform([100, 100], [1700, 500])
            xy = p * scale + offset
            conf = rng.uniform(0.6, 1.0, size=(len(names), 1))
            poses.append(np.hstack([xy, conf]).ravel())
            labels.append(label)
    order = rng.permutation(len(labels))
    return np.array(poses)[order], np.array(labels)[order]
