"""A vehicle's pinhole camera and where pedestrians stand in front of it.

Ground frame
------------
Metres; ``X`` to the camera's right, ``Z`` forward along the camera axis
(the vehicle's direction of travel), height up; the camera is at ``X = Z =
0``. A pedestrian at ``(X, Z)`` with heading ``psi`` faces the direction
``(sin psi, cos psi)``: ``psi = 0`` walks away from the camera along its axis,
``180`` toward it, ``+90`` to the camera's right, ``-90`` to its left.

Camera
------
A 1920 x 1080 image (principal point at its centre), focal length
:data:`FOCAL_PX`, height above the road :data:`CAMERA_HEIGHT_M`, pitch
:data:`PITCH_DEG` (positive looks down) and roll :data:`ROLL_SD_DEG`
(JAAD was filmed with dashboard cameras behind the windshield).
"""

import numpy as np

__all__ = [
    "CAMERA_HEIGHT_M",
    "FOCAL_PX",
    "IMAGE_SIZE",
    "PITCH_DEG",
    "ROLL_SD_DEG",
    "place_on_ground",
    "project",
    "sample_cameras",
]

IMAGE_SIZE = (1920, 1080)
#: Focal length in pixels, uniform: horizontal field of view 65-93 degrees.
FOCAL_PX = (900.0, 1500.0)
#: Camera height above the road in metres, uniform (cars to SUVs).
CAMERA_HEIGHT_M = (1.2, 1.6)
#: Camera pitch in degrees, uniform; positive looks down.
PITCH_DEG = (-2.0, 4.0)
#: Standard deviation of the camera roll, degrees.
ROLL_SD_DEG = 1.0


def sample_cameras(rng, n):
    """Draw ``n`` cameras: dict of ``focal``, ``height``, ``pitch``, ``roll``."""
    return {
        "focal": rng.uniform(*FOCAL_PX, size=n),
        "height": rng.uniform(*CAMERA_HEIGHT_M, size=n),
        "pitch": np.deg2rad(rng.uniform(*PITCH_DEG, size=n)),
        "roll": np.deg2rad(rng.normal(0.0, ROLL_SD_DEG, size=n)),
    }


def place_on_ground(points, position, heading):
    """Body-frame points ``(f, l, u)`` to ground-frame ``(X, up, Z)``.

    Parameters
    ----------
    points : dict of ndarray of shape (n, 3)
    position : ndarray of shape (n, 2)
        Ground position ``(X, Z)`` of the body origin.
    heading : ndarray of shape (n,)
        Direction the body frame's ``f`` axis faces, radians.
    """
    fx, fz = np.sin(heading), np.cos(heading)
    lx, lz = -np.cos(heading), np.sin(heading)
    out = {}
    for name, p in points.items():
        X = position[:, 0] + fx * p[:, 0] + lx * p[:, 1]
        Z = position[:, 1] + fz * p[:, 0] + lz * p[:, 1]
        out[name] = np.stack([X, p[:, 2], Z], axis=1)
    return out


def project(points, camera):
    """Project ground-frame points to pixels.

    Returns
    -------
    dict of ndarray of shape (n, 2)
        ``(u, v)`` pixel coordinates, ``v`` growing downward.
    """
    cx, cy = IMAGE_SIZE[0] / 2, IMAGE_SIZE[1] / 2
    cp, sp = np.cos(camera["pitch"]), np.sin(camera["pitch"])
    cr, sr = np.cos(camera["roll"]), np.sin(camera["roll"])
    out = {}
    for name, p in points.items():
        x, y, z = p[:, 0], camera["height"] - p[:, 1], p[:, 2]
        y, z = y * cp - z * sp, y * sp + z * cp  # pitch down
        x, y = x * cr + y * sr, -x * sr + y * cr  # roll
        out[name] = np.stack([cx + camera["focal"] * x / z, cy + camera["focal"] * y / z], axis=1)
    return out
