"""Synthetic tracks with a state change, for the Time-To-Event test."""

import numpy as np
import pytest

from skcross import keypoint_columns
from skcross.datasets import TRANSITIONS, make_crossing_sequences


def _height(d):
    return d[["l_ankle_y", "r_ankle_y"]].max(axis=1) - d.neck_y


def test_table_layout_and_attrs():
    seq = make_crossing_sequences(10, frames_before=5, frames_after=15, random_state=0)
    assert list(seq.columns) == ["ped_id", "frame", "label"] + keypoint_columns(
        "coco18", confidence=True
    )
    assert len(seq) == 10 * 20
    assert seq.groupby("ped_id").frame.apply(list).map(lambda f: f == list(range(20))).all()
    assert seq.attrs["event_frame"] == 5 and seq.attrs["fps"] == 30
    # every transition appears, each pedestrian once
    assert sorted(set(seq.attrs["transitions"].values())) == sorted(TRANSITIONS)
    bare = make_crossing_sequences(2, with_confidence=False, layout="body25", random_state=0)
    assert list(bare.columns[3:]) == keypoint_columns("body25")


def test_label_changes_once_at_the_event_frame():
    seq = make_crossing_sequences(15, random_state=1)
    event = seq.attrs["event_frame"]
    for ped_id, track in seq.groupby("ped_id"):
        old, new = seq.attrs["transitions"][ped_id].split("->")
        labels = track.label.to_numpy()
        assert (labels[:event] == old).all() and (labels[event:] == new).all()


def test_seeded_and_validated():
    a = make_crossing_sequences(4, random_state=7)
    b = make_crossing_sequences(4, random_state=7)
    assert a.equals(b)
    with pytest.raises(ValueError, match="NC->C"):
        make_crossing_sequences(2, transitions=["NC->X"])


def test_motion_is_smooth_in_time():
    seq = make_crossing_sequences(
        25, noise=0.0, occlusion_rate=0.0, transition_duration=0.5, random_state=2
    )
    for _, track in seq.groupby("ped_id"):
        xy = track[["neck_x", "neck_y", "r_hip_x", "r_hip_y", "l_hip_x", "l_hip_y"]]
        xy = xy.to_numpy().reshape(len(track), 3, 2)
        height = _height(track).median()
        speed = np.linalg.norm(np.diff(xy, axis=0), axis=2)
        jerk = np.linalg.norm(np.diff(xy, n=2, axis=0), axis=2)
        # <= 1.8 m/s at 30 fps, children down to 1 m tall: < 7 % of the height per frame
        assert np.nanmax(speed) < 0.07 * height
        # and no jumps: the velocity changes by under 2.5 % of the height per
        # frame (the largest change is the pelvis at heel strike)
        assert np.nanmax(jerk) < 0.025 * height


@pytest.mark.parametrize("kind", ["NC->C", "C->NC"])
def test_crossing_pedestrians_move_across_the_image_only_while_walking(kind):
    seq = make_crossing_sequences(
        8, transitions=kind, noise=0.0, occlusion_rate=0.0, frames_before=30,
        frames_after=30, transition_duration=0.4, random_state=3,
    )  # fmt: skip
    for _, track in seq.groupby("ped_id"):
        x = track.neck_x.to_numpy()
        height = _height(track).median()
        early, late = np.abs(x[14] - x[0]), np.abs(x[-1] - x[-15])
        walking, standing = (late, early) if kind == "NC->C" else (early, late)
        assert walking > 0.1 * height  # half a second of walking
        assert standing < 0.05 * height  # sway only


def test_long_walkers_change_scale_crossing_ones_move_sideways():
    seq = make_crossing_sequences(
        40, transitions=["NC->LONG", "NC->C"], noise=0.0, occlusion_rate=0.0,
        frames_before=5, frames_after=60, random_state=4,
    )  # fmt: skip
    scale, sideways = {}, {}
    for ped_id, track in seq.groupby("ped_id"):
        # pedestrians may walk out of the frame: use the frames they are in
        seen = track[track.neck_x.notna() & track.r_hip_y.notna() & track.l_hip_y.notna()]
        seen = seen[seen.frame >= 5]
        torso = ((seen.r_hip_y + seen.l_hip_y) / 2 - seen.neck_y).to_numpy()
        x = seen.neck_x.to_numpy()
        scale[ped_id] = abs(np.log(np.median(torso[-5:]) / np.median(torso[:5])))
        sideways[ped_id] = abs(x[-1] - x[0]) / np.median(torso) / (seen.frame.iloc[-1] - 5)
    kinds = seq.attrs["transitions"]
    long = [p for p in kinds if kinds[p] == "NC->LONG"]
    cross = [p for p in kinds if kinds[p] == "NC->C"]

    def median(values, peds):
        return np.median([values[p] for p in peds])

    assert median(scale, long) > 3 * median(scale, cross)
    # per frame; LONG walkers off the axis drift sideways as they approach or recede
    assert median(sideways, cross) > 1.5 * median(sideways, long)
