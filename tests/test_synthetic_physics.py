"""The physical model behind the synthetic poses, piece by piece."""

import numpy as np
import pytest

from skcross.datasets import make_crossing_poses
from skcross.datasets._simulator._camera import place_on_ground, project
from skcross.datasets._simulator._estimator_noise import estimate_keypoints
from skcross.datasets._simulator._motion import cadence, gait_posture, step_length
from skcross.datasets._simulator._skeleton import forward_kinematics, sample_bodies, zero_posture


@pytest.fixture
def bodies():
    return sample_bodies(np.random.RandomState(0), 2000, child_fraction=0.2)


def test_anthropometry(bodies):
    child = bodies["child"]
    assert 0.1 < child.mean() < 0.3
    assert bodies["stature"][~child].mean() == pytest.approx(1.70, abs=0.03)
    assert bodies["stature"][child].max() <= 1.45 < bodies["stature"][~child].mean()
    leg = (bodies["thigh"] + bodies["shank"]) / bodies["stature"]
    assert leg[child].mean() < leg[~child].mean()  # children have shorter legs
    assert (bodies["head"] / bodies["stature"])[child].mean() > 1.1
    ratio = bodies["shoulder_width"] / bodies["hip_width"]
    assert ratio.std() > 0.05 and 1.1 < ratio.mean() < 1.6


def test_upright_skeleton_stands_on_the_ground(bodies):
    pts = forward_kinematics(bodies, zero_posture(2000))
    H = bodies["stature"]
    assert np.allclose(np.minimum(pts["l_heel"][:, 2], pts["l_big_toe"][:, 2]), 0)
    assert np.allclose(pts["neck"][:, 2] / H, 0.83, atol=0.03)
    assert np.all(pts["head"][:, 2] / H > 0.95) and np.all(pts["head"][:, 2] / H < 1.08)
    assert np.all(pts["nose"][:, 0] > 0)  # the face looks forward (+f)
    assert np.all(pts["l_shoulder"][:, 1] > 0) and np.all(pts["r_hip"][:, 1] < 0)
    assert np.allclose(pts["hip"], (pts["r_hip"] + pts["l_hip"]) / 2)


def test_upright_keypoints_stand_at_the_body_scales_heights(bodies):
    # the "body" scale reads segment lengths as fractions of stature from these heights
    from skcross.pose._rules import ANKLE_HEIGHT, HIP_HEIGHT, KNEE_HEIGHT, SHOULDER_HEIGHT

    pts = forward_kinematics(bodies, zero_posture(2000))
    H, adult = bodies["stature"], ~bodies["child"]
    assert np.allclose(pts["r_shoulder"][:, 2] / H, SHOULDER_HEIGHT)
    assert np.allclose(pts["l_ankle"][:, 2] / H, ANKLE_HEIGHT)
    for name, height in (("r_hip", HIP_HEIGHT), ("l_knee", KNEE_HEIGHT)):  # legs vary by 3 %
        assert np.median(pts[name][adult, 2] / H[adult]) == pytest.approx(height, abs=0.005)


def test_gait_cycle(bodies):
    n = bodies["stature"].size
    speed = np.full(n, 1.35)
    # heel strike: right foot ahead, left behind; arms swing the other way
    strike = forward_kinematics(bodies, gait_posture(np.zeros(n), speed, bodies))
    assert np.all(strike["r_ankle"][:, 0] > strike["l_ankle"][:, 0] + 0.2 * bodies["stature"])
    assert np.all(strike["l_wrist"][:, 0] > strike["r_wrist"][:, 0])
    # mid-swing (70 %): the right knee is flexed, its foot off the ground
    swing = gait_posture(np.full(n, 0.7), speed, bodies)
    assert np.all(np.rad2deg(swing["knee_r"]) > 45)
    pts = forward_kinematics(bodies, swing)
    assert np.all(pts["r_heel"][:, 2] > pts["l_heel"][:, 2] + 0.03)
    # half a cycle later the legs have swapped roles
    half = gait_posture(np.full(n, 0.5), speed, bodies)
    start = gait_posture(np.zeros(n), speed, bodies)
    assert np.allclose(half["thigh_l"], start["thigh_r"]) and np.allclose(
        half["knee_r"], start["knee_l"]
    )
    # walking faster: longer steps, higher cadence, bigger thigh excursion
    H = np.full(3, 1.7)
    v = np.array([0.8, 1.35, 1.8])
    assert np.all(np.diff(step_length(v, H)) > 0) and np.all(np.diff(cadence(v, H)) > 0)
    assert cadence(np.array([1.35]), np.array([1.7]))[0] == pytest.approx(1.91, abs=0.05)
    sub = {k: val[:3] for k, val in bodies.items()}
    thigh = [gait_posture(np.full(3, p), v, sub)["thigh_r"] for p in np.linspace(0, 1, 21)]
    assert np.all(np.diff(np.ptp(thigh, axis=0)) > 0)


def test_projection_of_a_pinhole_camera():
    camera = {"focal": np.array([1000.0]), "height": np.array([1.5]),
              "pitch": np.array([0.0]), "roll": np.array([0.0])}  # fmt: skip
    pts = {
        "axis": np.array([[0.0, 1.5, 10.0]]),  # on the optical axis
        "ground": np.array([[0.0, 0.0, 10.0]]),
        "right": np.array([[2.0, 1.5, 10.0]]),
    }
    px = project(pts, camera)
    assert px["axis"].tolist() == [[960.0, 540.0]]
    assert px["ground"].tolist() == [[960.0, 540.0 + 150.0]]  # 1.5 m below, 10 m away
    assert px["right"].tolist() == [[1160.0, 540.0]]
    camera["pitch"] = np.deg2rad([5.0])  # looking down moves the horizon up
    assert project(pts, camera)["axis"][0, 1] < 540
    # facing the camera (heading 180), the person's left is on the image's right
    body = {"p": np.array([[0.0, 0.3, 1.0]])}
    ground = place_on_ground(body, np.array([[0.0, 10.0]]), np.array([np.pi]))
    assert ground["p"][0, 0] == pytest.approx(0.3) and ground["p"][0, 2] == pytest.approx(10.0)


def test_confidence_is_consistent_with_the_error():
    rng = np.random.RandomState(0)
    n = 4000
    true = {"r_wrist": np.zeros((n, 2)), "neck": np.zeros((n, 2)), "l_wrist": np.zeros((n, 2))}
    side = np.full(n, 1.0)  # the left side faces the camera, the right arm is far
    out = estimate_keypoints(rng, true, list(true), height_px=np.full(n, 200.0),
                             side_view=side, facing=np.zeros(n))  # fmt: skip
    conf = out[:, :, 2]
    err = np.linalg.norm(out[:, :, :2], axis=2)
    assert conf[:, 1].mean() > conf[:, 2].mean() > conf[:, 0].mean()  # neck > near > far arm
    assert np.isnan(err[:, 0]).mean() > np.isnan(err[:, 2]).mean()  # far wrist is missed more
    ok = ~np.isnan(err)
    high, low = ok & (conf > 0.7), ok & (conf > 0.1) & (conf < 0.4)
    assert np.median(err[low]) > 2 * np.median(err[high])
    # jitter scales with the person's image height
    neck = {"neck": np.zeros((n, 2))}
    small, big = (
        estimate_keypoints(np.random.RandomState(1), neck, ["neck"],
                           height_px=np.full(n, h), side_view=side, facing=side)
        for h in (100.0, 400.0)
    )  # fmt: skip
    assert np.nanmedian(np.abs(big[:, 0, 0])) > 2 * np.nanmedian(np.abs(small[:, 0, 0]))


def test_left_right_swaps_happen_mostly_in_side_views():
    rng = np.random.RandomState(0)
    n = 20000
    true = {"r_knee": np.zeros((n, 2)), "l_knee": np.full((n, 2), 1000.0)}
    kw = dict(height_px=np.full(n, 300.0), facing=np.zeros(n))
    side = estimate_keypoints(rng, true, ["r_knee", "l_knee"], side_view=np.ones(n), **kw)
    front = estimate_keypoints(rng, true, ["r_knee", "l_knee"], side_view=np.zeros(n), **kw)
    swapped_side = np.nanmean(side[:, 0, 0] > 500)
    swapped_front = np.nanmean(front[:, 0, 0] > 500)
    assert 0.05 < swapped_side < 0.12 and 0.02 < swapped_front < 0.05


def test_poses_are_in_the_image_and_sized_like_jaad_pedestrians():
    b = make_crossing_poses(2000, as_frame=True, noise=0.0, random_state=5)
    xs = b.data.filter(like="_x").to_numpy()
    ys = b.data.filter(like="_y").to_numpy()
    assert np.nanmin(xs) > 0 and np.nanmax(xs) < 1920 and np.nanmin(ys) > 0 and np.nanmax(ys) < 1080
    assert np.isnan(xs).mean() < 0.1
    assert b.metadata.height_px.quantile([0.05, 0.95]).between(140, 560).all()
    walking = b.metadata[b.metadata.behaviour == "walking"]
    assert walking.speed_mps.between(0.7, 1.8).all()
    assert walking.gait_phase.between(0, 1).all() and b.metadata.gait_phase.isna().sum() > 0


def test_keypoint_widths_are_those_of_real_poses(bodies):
    # real estimators mark the shoulders 1.5-1.6 times as wide as the hips (PIE's
    # OpenPose 1.5, JAAD's AlphaPose 1.6), the hips about 0.12 of stature apart
    adult = ~bodies["child"]
    ratio = bodies["shoulder_width"] / bodies["hip_width"]
    assert 1.45 < np.median(ratio[adult]) < 1.65
    hips = bodies["hip_width"] / bodies["stature"]
    assert 0.11 < np.median(hips[adult]) < 0.13


def _frontal_spreads(posture_of, bodies):
    """Ankle and knee spreads (left-right, body frame) of postures, over the hip width."""
    pts = forward_kinematics(bodies, posture_of(bodies))
    hips = np.abs(pts["l_hip"][:, 1] - pts["r_hip"][:, 1])
    return (
        np.abs(pts["l_ankle"][:, 1] - pts["r_ankle"][:, 1]) / hips,
        np.abs(pts["l_knee"][:, 1] - pts["r_knee"][:, 1]) / hips,
    )


def test_standing_feet_are_closer_together_than_the_hips(bodies):
    # real standing pedestrians' (JAAD AlphaPose) knees and ankles are 0.86 and 0.80
    # of their hip width apart; the uncalibrated stance put them at 1.12 and 1.25
    from skcross.datasets._simulator._motion import NC_BEHAVIOURS, sample_stance

    behaviour = np.full(bodies["stature"].size, "still")
    assert "still" in NC_BEHAVIOURS
    stance, _ = sample_stance(np.random.RandomState(0), behaviour, bodies)
    ankles, knees = _frontal_spreads(lambda b: stance, bodies)
    assert np.all(ankles < 1.0) and np.all(knees < 1.0)
    assert 0.6 < np.median(ankles) < np.median(knees) < 0.95


def test_walkers_feet_land_near_the_line_of_progression(bodies):
    n = bodies["stature"].size
    phases = np.random.RandomState(0).uniform(size=n)
    ankles, knees = _frontal_spreads(lambda b: gait_posture(phases, np.full(n, 1.35), b), bodies)
    # step width: the ankles about 8-12 cm apart, narrower than the hips (0.2 m)
    assert np.all(ankles < 1.0) and np.all(knees < 1.0)
    width = ankles * bodies["hip_width"]
    assert 0.06 < np.median(width[~bodies["child"]]) < 0.13
