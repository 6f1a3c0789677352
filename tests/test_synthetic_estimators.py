"""The estimator-error presets of the synthetic generator, against a real OpenPose record."""

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skcross import STABLE_KEYPOINTS
from skcross.datasets import (
    ESTIMATOR_PRESETS,
    EstimatorErrorModel,
    load_synthetic,
    make_crossing_poses,
    make_crossing_sequences,
)
from skcross.datasets._simulator._estimator_noise import OKS_SIGMAS, estimate_keypoints

REAL = Path(__file__).parent / "data" / "pie_openpose_set05" / "presence.csv"
REAL_HEIGHTS = REAL.with_name("stable_y.csv")
LOWER = [("r_hip", "r_knee"), ("r_knee", "r_ankle"), ("l_hip", "l_knee"), ("l_knee", "l_ankle")]


@pytest.fixture(scope="module")
def real():
    """Presence of the stable keypoints in the 1,750 detected PIE poses."""
    return pd.read_csv(REAL)[list(STABLE_KEYPOINTS)].astype(bool)


def _presence(bunch):
    return pd.DataFrame({k: bunch.data[f"{k}_x"].notna() for k in STABLE_KEYPOINTS})


@pytest.fixture(scope="module")
def openpose():
    return make_crossing_poses(6000, estimator="openpose", as_frame=True, random_state=0)


def _joint(present):
    """The co-occurrence statistics of lower-body misses."""
    m = ~present
    return {
        "P(r_knee | r_ankle)": (m.r_knee & m.r_ankle).sum() / m.r_ankle.sum(),
        "P(l_knee | l_ankle)": (m.l_knee & m.l_ankle).sum() / m.l_ankle.sum(),
        "P(l_ankle | r_ankle)": (m.l_ankle & m.r_ankle).sum() / m.r_ankle.sum(),
        "P(r_hip | r_knee)": (m.r_hip & m.r_knee).sum() / m.r_knee.sum(),
        "both ankles": (m.r_ankle & m.l_ankle).mean(),
        "both knees": (m.r_knee & m.l_knee).mean(),
    }


def test_the_real_record_is_the_one_described(real):
    assert len(real) == 1750
    assert real.all(axis=1).mean() == pytest.approx(0.72, abs=0.005)
    assert real.neck.mean() == pytest.approx(0.998, abs=0.001)


def test_openpose_marginals_match_the_real_record(real, openpose):
    # 1,750 real poses of 16 pedestrians (SE ~0.01, more with the pedestrians'
    # correlation) against 6,000 synthetic (SE ~0.005): +-0.03 is ~2.5 SE
    synthetic = _presence(openpose)
    for k in STABLE_KEYPOINTS:
        assert synthetic[k].mean() == pytest.approx(real[k].mean(), abs=0.03), k
    assert synthetic.all(axis=1).mean() == pytest.approx(real.all(axis=1).mean(), abs=0.03)
    # how many stable keypoints a pose misses: 0, 1, 2-3, 4+
    bins = [-1, 0, 1, 3, 9]
    real_n = pd.cut((~real).sum(axis=1), bins).value_counts(normalize=True, sort=False)
    syn_n = pd.cut((~synthetic).sum(axis=1), bins).value_counts(normalize=True, sort=False)
    np.testing.assert_allclose(syn_n.to_numpy(), real_n.to_numpy(), atol=0.04)


def _other_keypoints(present):
    """Presence of the keypoints that are not stable, by kind (left and right
    averaged), and how often both or one of a pair are found."""
    out = {"nose": present["nose"].mean()}
    for kind in ("eye", "ear", "elbow", "wrist"):
        right, left = present[f"r_{kind}"], present[f"l_{kind}"]
        out[kind] = (right.mean() + left.mean()) / 2
        out[f"both {kind}s"] = (right & left).mean()
        out[f"one {kind}"] = (right ^ left).mean()
    out["both ears, no nose"] = (present["r_ear"] & present["l_ear"] & ~present["nose"]).mean()
    return out


def test_openpose_finds_the_other_keypoints_as_often_as_in_the_real_record():
    names = ["nose", "r_eye", "l_eye", "r_ear", "l_ear", "r_elbow", "l_elbow", "r_wrist", "l_wrist"]
    truth = _other_keypoints(pd.read_csv(REAL)[names].astype(bool))
    # the face shows by where a pedestrian faces, which is drawn per pedestrian:
    # 6,000 poses (300 pedestrians) leave the nose's share +-0.03; 30,000 do not
    poses = make_crossing_poses(30000, estimator="openpose", as_frame=True, random_state=0).data
    synthetic = _other_keypoints(pd.DataFrame({k: poses[f"{k}_x"].notna() for k in names}))
    for kind in ("nose", "eye", "ear", "elbow", "wrist"):  # calibrated on these
        assert synthetic[kind] == pytest.approx(truth[kind], abs=0.03), kind
    # not fitted: which of a pair show follows from the viewpoint (one ear of a
    # side view, both of a front or back view); the real record is 16 pedestrians
    for name in truth.keys() - {"nose", "eye", "ear", "elbow", "wrist"}:
        assert synthetic[name] == pytest.approx(truth[name], abs=0.11), name


def test_openpose_misses_go_together_as_in_the_real_record(real, openpose):
    # the conditionals rest on ~250-400 real misses (SE ~0.025-0.03): +-0.07;
    # the joint rates on all 1,750 poses: +-0.03
    synthetic, truth = _joint(_presence(openpose)), _joint(real)
    for name, value in truth.items():
        tol = 0.03 if name.startswith("both") else 0.07
        assert synthetic[name] == pytest.approx(value, abs=tol), name


def test_openpose_loses_the_lower_body_from_the_feet_up(real, openpose):
    # OpenPose attaches limbs from the neck outward: never a knee without its
    # hip, an ankle without its knee; the real record has not one exception
    for record in (real, _presence(openpose)):
        for parent, child in LOWER:
            assert not (record[child] & ~record[parent]).any(), (parent, child)
    # elbows and wrists too (not stable keypoints, but the same rule)
    d = openpose.data
    assert not (d.r_wrist_x.notna() & d.r_elbow_x.isna()).any()


def _shape(heights):
    """Scale-free shape statistics of complete poses, from their keypoints' heights."""
    y = heights.dropna()
    neck = y.neck_y
    span = (y.r_ankle_y + y.l_ankle_y) / 2 - neck
    return pd.DataFrame(
        {
            "hips below the neck": ((y.r_hip_y + y.l_hip_y) / 2 - neck) / span,
            "knees below the neck": ((y.r_knee_y + y.l_knee_y) / 2 - neck) / span,
            "shoulders below the neck": ((y.r_shoulder_y + y.l_shoulder_y) / 2 - neck) / span,
            "shoulder height difference": (y.r_shoulder_y - y.l_shoulder_y) / span,
        }
    )


@pytest.fixture(scope="module")
def real_shape():
    return _shape(pd.read_csv(REAL_HEIGHTS))


def _openpose_shape(openpose):
    return _shape(openpose.data[[f"{k}_y" for k in STABLE_KEYPOINTS]])


def test_openpose_body_proportions_match_the_real_record(real_shape, openpose):
    # where estimators mark hips and knees (not Drillis & Contini's landmarks,
    # which give 0.37 and 0.68): the medians over 1,257 complete real poses
    real, synthetic = real_shape.median(), _openpose_shape(openpose).median()
    assert real["hips below the neck"] == pytest.approx(0.413, abs=0.002)
    for name in ("hips below the neck", "knees below the neck", "shoulders below the neck"):
        assert synthetic[name] == pytest.approx(real[name], abs=0.01), name


def test_openpose_jitter_matches_the_real_spread(real_shape, openpose):
    def spread(values):
        return values.quantile(0.9) - values.quantile(0.1)

    real, synthetic = real_shape, _openpose_shape(openpose)
    # the two shoulders' heights: jitter plus a little body tilt (0.046 real;
    # the 0.6 assumed before gave 0.24)
    name = "shoulder height difference"
    assert spread(synthetic[name]) == pytest.approx(spread(real[name]), rel=0.2)
    # the neck is the shoulders' midpoint, to a few thousandths of the span
    name = "shoulders below the neck"
    assert spread(real[name]) < 0.01 and spread(synthetic[name]) < 0.01


def test_topdown_hips_are_least_reliable_and_most_poses_are_partial():
    b = make_crossing_poses(4000, estimator="topdown", layout="coco17", require_neck=False,
                            as_frame=True, random_state=0)  # fmt: skip
    d = b.data
    present = pd.DataFrame({k: d[f"{k}_x"].notna() for k in STABLE_KEYPOINTS[1:]})
    rate = present.mean()
    assert rate.idxmin() in ("r_hip", "l_hip")
    assert rate[["r_hip", "l_hip"]].max() < rate.drop(["r_hip", "l_hip"]).min()
    assert present.all(axis=1).mean() < 0.5
    # heatmaps are thresholded one by one: an ankle without its knee happens
    assert (present.r_ankle & ~present.r_knee).mean() > 0.01
    # thresholded at 0.3: present keypoints have at least that, many not much more
    conf = d.filter(like="_c").to_numpy()
    assert conf[conf > 0].min() >= 0.3
    assert ((conf > 0) & (conf < 0.5)).sum() / (conf > 0).sum() > 0.05


def test_topdown_neck_is_the_shoulders_midpoint():
    b = make_crossing_poses(500, estimator="topdown", noise=0.0, as_frame=True,
                            require_neck=False, random_state=0)  # fmt: skip
    d = b.data
    both = d.r_shoulder_x.notna() & d.l_shoulder_x.notna()
    np.testing.assert_array_equal(d.neck_x.notna(), both)
    np.testing.assert_allclose(d.neck_x[both], (d.r_shoulder_x + d.l_shoulder_x)[both] / 2)
    np.testing.assert_allclose(d.neck_c[both], np.minimum(d.r_shoulder_c, d.l_shoulder_c)[both])


def test_clean_is_the_old_near_complete_behaviour():
    b = make_crossing_poses(5000, estimator="clean", as_frame=True, random_state=0)
    assert _presence(b).all(axis=1).mean() == pytest.approx(0.93, abs=0.02)
    assert sum(b.n_undetected.values()) == 0
    X, _, _ = make_crossing_poses(300, random_state=0)  # the default
    np.testing.assert_array_equal(X, make_crossing_poses(300, estimator="clean", random_state=0)[0])


@pytest.mark.parametrize("estimator", ["clean", "openpose", "topdown", "mixed"])
def test_confidences_are_consistent_with_the_misses(estimator):
    X, _, _ = make_crossing_poses(
        1500, estimator=estimator, undetected="keep", require_neck=False, random_state=0
    )
    cube = X.reshape(len(X), -1, 3)
    missing = np.isnan(cube[:, :, 0])
    np.testing.assert_array_equal(missing, np.isnan(cube[:, :, 1]))
    np.testing.assert_array_equal(missing, cube[:, :, 2] == 0)
    present = cube[:, :, 2][~missing]
    assert present.min() >= 0.1 and present.max() <= 1.0
    # the low-confidence keypoints are the imprecise ones (checked in
    # test_synthetic_physics); here: some present keypoints are unsure
    assert (present < 0.5).mean() > 0.02


def test_jitter_follows_the_oks_sigma_and_the_body_scale():
    n = 20000
    model = dataclasses.replace(
        ESTIMATOR_PRESETS["clean"], base_difficulty=dict.fromkeys(OKS_SIGMAS, 0.0),
        gross_error_rate=0.0, occlusion_rate=0.0,
    )  # fmt: skip
    true = {k: np.zeros((n, 2)) for k in ("nose", "r_hip")}

    def spread(height, kp):
        out = estimate_keypoints(
            np.random.RandomState(0), true, ["nose", "r_hip"], height_px=np.full(n, height),
            side_view=np.zeros(n), facing=np.ones(n), model=model, quality=np.zeros(n),
        )  # fmt: skip
        return np.nanmedian(np.abs(out[:, ["nose", "r_hip"].index(kp), 0]))

    # hips' sigma is 0.107, the nose's 0.026; twice the height, twice the error
    assert spread(200, "r_hip") / spread(200, "nose") == pytest.approx(0.107 / 0.026, rel=0.1)
    assert spread(400, "nose") / spread(200, "nose") == pytest.approx(2.0, rel=0.15)


def test_whole_skeleton_misses_are_counted_not_rows():
    b = make_crossing_poses(8000, estimator="openpose", as_frame=True, random_state=0)
    assert len(b.data) == 8000
    assert not b.data.filter(like="_x").isna().all(axis=1).any()
    lost = sum(b.n_undetected.values())
    assert lost / (lost + 8000) == pytest.approx(0.18, abs=0.015)  # JAAD, OpenPose
    assert set(b.n_undetected) == {"C", "NC", "LONG"}
    assert "without a detected skeleton" in b.DESCR


def test_whole_skeleton_misses_can_be_kept_as_empty_rows():
    b = make_crossing_poses(8000, estimator="openpose", undetected="keep", as_frame=True,
                            random_state=0)  # fmt: skip
    empty = b.data.filter(like="_x").isna().all(axis=1)
    assert empty.mean() == pytest.approx(0.18, abs=0.015)
    assert sum(b.n_undetected.values()) == empty.sum()
    assert (b.data.filter(like="_c")[empty] == 0).all().all()
    assert b.target[empty].notna().all()  # labelled like the pedestrian's other frames


def test_detections_without_a_neck_are_drawn_again_and_counted():
    b = make_crossing_poses(3000, estimator="topdown", as_frame=True, random_state=0)
    assert b.data.neck_x.notna().all()
    assert sum(b.n_without_neck.values()) > 30  # a missing shoulder loses the derived neck
    free = make_crossing_poses(3000, estimator="topdown", require_neck=False, as_frame=True,
                               random_state=0)  # fmt: skip
    assert free.data.neck_x.isna().sum() > 30 and sum(free.n_without_neck.values()) == 0
    assert not free.data.filter(like="_x").isna().all(axis=1).any()  # still all detected
    # kept undetected frames are not "without a neck": they stay empty
    kept = make_crossing_poses(3000, estimator="topdown", undetected="keep", as_frame=True,
                               random_state=0)  # fmt: skip
    empty = kept.data.filter(like="_x").isna().all(axis=1)
    assert empty.sum() == sum(kept.n_undetected.values()) > 100
    assert kept.data.neck_x[~empty].notna().all()
    hopeless = EstimatorErrorModel("blind", base_difficulty=dict.fromkeys(OKS_SIGMAS, 5.0))
    with pytest.raises(ValueError, match="'blind' reports a pose with a neck too rarely"):
        make_crossing_poses(20, estimator=hopeless, random_state=0)


def test_mixed_sees_each_pedestrian_with_one_estimator():
    b = make_crossing_poses(3000, estimator="mixed", as_frame=True, random_state=0)
    per_ped = b.metadata.estimator.groupby(b.groups).nunique()
    assert (per_ped == 1).all()
    share = b.metadata.estimator.value_counts(normalize=True)
    assert set(share.index) == {"openpose", "topdown"} and share.min() > 0.3


def test_load_synthetic_default_has_partial_poses_and_clean_is_available():
    b = load_synthetic(as_frame=True)
    assert len(b.data) == 12756
    complete = _presence(b).all(axis=1).mean()
    assert 0.5 < complete < 0.7  # a default model sees many partial poses
    assert b.metadata.estimator.nunique() == 2
    clean = load_synthetic(estimator="clean", as_frame=True)
    assert _presence(clean).all(axis=1).mean() == pytest.approx(0.93, abs=0.02)
    counts = clean.target.value_counts().to_dict()
    assert counts == {"C": 4805, "LONG": 4096, "NC": 3855}


def test_estimators_are_seeded():
    for estimator in ("openpose", "mixed"):
        a = make_crossing_poses(400, estimator=estimator, as_frame=True, random_state=3)
        b = make_crossing_poses(400, estimator=estimator, as_frame=True, random_state=3)
        pd.testing.assert_frame_equal(a.frame, b.frame)
        pd.testing.assert_frame_equal(a.metadata, b.metadata)
        assert a.n_undetected == b.n_undetected and a.n_without_neck == b.n_without_neck
    s1 = make_crossing_sequences(6, estimator="mixed", random_state=2)
    assert s1.equals(make_crossing_sequences(6, estimator="mixed", random_state=2))


def test_sequences_take_an_estimator():
    seq = make_crossing_sequences(40, estimator="openpose", random_state=0)
    empty = seq.filter(like="_x").isna().all(axis=1)
    assert 0.12 < empty.mean() < 0.24  # frames without a skeleton stay in the track
    clean = make_crossing_sequences(40, random_state=0)
    # (clean tracks lose a frame only when a crosser walks out of the image)
    assert clean.filter(like="_x").isna().all(axis=1).mean() < empty.mean() - 0.1
    present = seq[~empty]
    assert present.r_ankle_x.notna().mean() < clean.r_ankle_x.notna().mean() - 0.05


def test_bad_estimators_are_refused_with_the_choices():
    with pytest.raises(ValueError, match="openpose"):
        make_crossing_poses(10, estimator="vitpose")
    with pytest.raises(ValueError, match="occlusion_reach"):
        EstimatorErrorModel("x", occlusion_reach=(0.5, 0.6, 0.0))
    with pytest.raises(ValueError, match="parsing"):
        EstimatorErrorModel("x", parsing="graph")
    with pytest.raises(ValueError, match="lacks the keypoint kinds"):
        EstimatorErrorModel("x", base_difficulty={"neck": 0.0})


def test_long_walkers_are_seen_obliquely_near_the_vehicle():
    b = make_crossing_poses(3000, poses_per_pedestrian=2, as_frame=True, random_state=1)
    meta = b.metadata[b.target == "LONG"]
    bearing = np.rad2deg(np.arctan2(meta.lateral_m.abs(), meta.distance_m))
    assert (bearing > 25).mean() > 0.1  # close to the vehicle, off to the side
    off_axis = np.abs((meta.heading_deg + 90) % 180 - 90)
    assert (off_axis > 20).mean() > 0.2  # oblique, not straight along the axis
    # and still in the image
    xs = b.data.filter(like="_x").to_numpy()
    assert np.nanmin(xs) >= 0 and np.nanmax(xs) < 1920


def test_alphapose_reports_every_keypoint_low_scored_where_it_guesses(jaad_alphapose_path):
    # AlphaPose (Halpe-26) never leaves a keypoint out: it guesses, with a low score
    b = make_crossing_poses(4000, layout="halpe26", estimator="alphapose", as_frame=True,
                            random_state=0)  # fmt: skip
    conf = b.data.filter(like="_c")
    inside = b.data.filter(like="_x").notna().to_numpy()
    assert inside.mean() > 0.99  # only keypoints outside the image are missing
    assert (conf.to_numpy()[inside] > 0).all()
    # how often each kind scores below 0.5, against the real (trimmed) record
    real = pd.read_parquet(jaad_alphapose_path).filter(like="_c")
    for kind, tolerance in (("hip", 0.04), ("knee", 0.05), ("wrist", 0.08), ("neck", 0.03)):
        columns = [c for c in real.columns if c[:-2].endswith(kind)]
        low_real = (real[columns] < 0.5).to_numpy().mean()
        low_synthetic = (conf[columns] < 0.5).to_numpy().mean()
        assert low_synthetic == pytest.approx(low_real, abs=tolerance), kind
    # the hips are reliable, unlike a thresholded COCO-17 model's
    assert (conf[["r_hip_c", "l_hip_c"]] < 0.5).to_numpy().mean() < 0.1
