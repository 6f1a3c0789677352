"""link_tracks and track_agreement on hand-made detections (and the vendored JAAD sample)."""

import numpy as np
import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross.tracking import link_tracks, track_agreement
from skcross.tracking._link import NO_TRACK

# a standing pedestrian in coco18 order, 1 unit tall (feet at y = 0.5), image y down
_SHAPE = np.array(
    [
        [0.00, -0.45],  # nose
        [0.00, -0.33],  # neck
        [-0.10, -0.32],  # r_shoulder
        [-0.13, -0.15],  # r_elbow
        [-0.14, 0.00],  # r_wrist
        [0.10, -0.32],  # l_shoulder
        [0.13, -0.15],  # l_elbow
        [0.14, 0.00],  # l_wrist
        [-0.07, 0.02],  # r_hip
        [-0.07, 0.26],  # r_knee
        [-0.07, 0.50],  # r_ankle
        [0.07, 0.02],  # l_hip
        [0.07, 0.26],  # l_knee
        [0.07, 0.50],  # l_ankle
        [-0.03, -0.47],  # r_eye
        [0.03, -0.47],  # l_eye
        [-0.06, -0.46],  # r_ear
        [0.06, -0.46],  # l_ear
    ]
)


def _pose(x, y, height, rng, noise=2.0):
    """One detection's ``x, y, c`` values: the shape at (x, y), ``height`` px tall."""
    xy = _SHAPE * height + [x, y] + rng.normal(0, noise, size=_SHAPE.shape)
    return np.c_[xy, np.full(len(xy), 0.9)].ravel()


def _table(detections, video="clip"):
    """Pose table from ``(frame, name, x, y, height)``; ``name`` is kept as ``truth``."""
    rng = np.random.default_rng(0)
    rows = [[video, f, i, name, *_pose(x, y, h, rng)] for i, (f, name, x, y, h) in
            enumerate(detections)]  # fmt: skip
    columns = ["video", "frame", "person", "truth", *keypoint_columns("coco18", confidence=True)]
    table = pd.DataFrame(rows, columns=columns)
    table.attrs["layout"] = "coco18"
    return table


def _one_track_per_truth(linked):
    per_truth = linked.groupby("truth").track.nunique()
    per_track = linked.groupby("track").truth.nunique()
    return (per_truth == 1).all() and (per_track == 1).all()


def test_two_pedestrians_walking_past_each_other():
    # A walks right, B walks left, slightly farther away: they overlap mid-way
    detections = []
    for f in range(40):
        detections.append((f, "A", 600 + 12 * f, 500, 250))
        detections.append((f, "B", 1080 - 12 * f, 480, 230))
    linked = link_tracks(_table(detections))
    assert linked.track.nunique() == 2
    assert _one_track_per_truth(linked)


def test_a_gap_of_missed_frames_keeps_the_track():
    frames = [*range(0, 20), *range(26, 40)]  # frames 20-25 without detections
    detections = [(f, "A", 300 + 8 * f, 500, 250) for f in frames]
    assert link_tracks(_table(detections), max_gap=10).track.nunique() == 1
    # a gap longer than max_gap ends the track
    assert link_tracks(_table(detections), max_gap=3).track.nunique() == 2


def test_a_young_track_survives_only_as_many_missed_frames_as_it_has_detections():
    # detected twice, then 3 missed frames: a new track
    detections = [(f, "A", 300, 500, 250) for f in (0, 1, 5)]
    assert link_tracks(_table(detections), max_gap=10).track.nunique() == 2
    detections = [(f, "A", 300, 500, 250) for f in (0, 1, 2, 5)]
    assert link_tracks(_table(detections), max_gap=10).track.nunique() == 1


def test_a_fast_pedestrian_is_followed_across_a_gap_by_its_velocity():
    # 60 px a frame on a 250 px pose: after 3 missed frames 0.96 pose sizes away
    frames = [*range(0, 6), *range(9, 14)]
    detections = [(f, "A", 300 + 60 * f, 500, 250) for f in frames]
    assert link_tracks(_table(detections)).track.nunique() == 1
    assert link_tracks(_table(detections), constant_velocity=False).track.nunique() == 2


def test_the_assignment_links_as_many_tracks_as_it_can():
    # frame 1: the detection nearest A is B's (B has no other within the
    # gate); closest pairs first would end B's track, the assignment keeps both
    detections = [(0, "A", 500, 500, 250), (0, "B", 555, 500, 250)]
    detections += [(1, "B", 525, 500, 250), (1, "A", 462.5, 500, 250)]
    linked = link_tracks(_table(detections), constant_velocity=False)
    assert linked.track.nunique() == 2
    assert _one_track_per_truth(linked)


def test_a_new_pedestrian_entering_gets_the_next_track():
    detections = [(f, "A", 300 + 8 * f, 500, 250) for f in range(20)]
    detections += [(f, "B", 1500 - 8 * f, 520, 260) for f in range(8, 20)]
    detections.sort(key=lambda d: d[0])
    linked = link_tracks(_table(detections))
    assert _one_track_per_truth(linked)
    assert linked.groupby("truth").track.first().to_dict() == {"A": 0, "B": 1}


def test_rows_and_columns_are_kept_in_order():
    detections = [(f, n, x + 8 * f, 500, 250) for f in range(10) for n, x in (("A", 0), ("B", 900))]
    table = _table(detections).sample(frac=1.0, random_state=0)  # rows in any order
    linked = link_tracks(table)
    assert linked.index.equals(table.index)
    assert list(linked.columns) == [*table.columns, "track"]
    pd.testing.assert_frame_equal(linked.drop(columns="track"), table)
    assert linked.track.dtype == np.int64
    assert _one_track_per_truth(linked)
    # numbered by first appearance whatever the row order
    assert sorted(linked.track.unique()) == [0, 1]
    assert link_tracks(table).track.equals(linked.track)  # deterministic


def test_an_existing_track_column_is_replaced():
    table = _table([(f, "A", 300, 500, 250) for f in range(5)]).assign(track=7)
    assert link_tracks(table).track.tolist() == [0] * 5


def test_tracks_never_span_videos_and_are_numbered_within_each():
    one = _table([(f, "A", 300 + 8 * f, 500, 250) for f in range(10)], video="v1")
    two = _table(
        [(f, n, x + 8 * f, 500, 250) for f in range(10) for n, x in (("B", 300), ("C", 1200))],
        video="v2",
    )
    both = pd.concat([two, one], ignore_index=True)
    both.attrs["layout"] = "coco18"
    linked = link_tracks(both)
    # as skcross predict numbers them (video by video): (video, track) is the key
    tracks = linked.groupby("video").track.unique().map(sorted).to_dict()
    assert tracks == {"v1": [0], "v2": [0, 1]}
    assert linked.groupby(["video", "track"]).truth.nunique().eq(1).all()
    alone = link_tracks(one.assign(video="v1"), layout="coco18")
    assert alone.track.tolist() == linked.track[linked.video == "v1"].tolist()


def test_missing_keypoints_and_unusable_detections():
    table = _table([(f, "A", 300 + 8 * f, 500, 250) for f in range(10)])
    table.loc[3, ["l_ankle_x", "l_ankle_y"]] = np.nan  # not found: NaN
    table.loc[4, "r_knee_c"] = 0.0  # not found: confidence 0
    blank = table.iloc[[5]].assign(person=9, truth="nobody")
    blank[[c for c in table.columns if c.endswith(("_x", "_y"))]] = np.nan
    table = pd.concat([table, blank], ignore_index=True)
    linked = link_tracks(table, layout="coco18")
    assert linked.track[linked.truth == "A"].nunique() == 1
    # a detection without any keypoint cannot be linked: it belongs to no track
    assert linked.track.iloc[-1] == NO_TRACK == -1
    assert linked.track.nunique() == 2  # A's track and "none", no track of its own
    assert len(linked) == len(table)


def test_empty_tables_and_tables_without_usable_keypoints():
    table = _table([(f, "A", 300, 500, 250) for f in range(3)])
    assert link_tracks(table.iloc[:0]).track.tolist() == []
    table[[c for c in table.columns if c.endswith("_c")]] = 0.0
    assert link_tracks(table).track.tolist() == [NO_TRACK] * 3


def test_a_detection_with_keypoints_on_one_line_is_measured_by_its_width():
    # only the neck and shoulders (one image row): the pose size is their width
    table = _table([(f, "A", 300 + 3 * f, 500, 250) for f in range(6)])
    kept = {"neck", "r_shoulder", "l_shoulder"}
    for kp in keypoint_columns("coco18", confidence=True):
        if kp.rsplit("_", 1)[0] not in kept and kp.endswith("_c"):
            table[kp] = 0.0
    table[["neck_y", "r_shoulder_y", "l_shoulder_y"]] = 420.0
    assert link_tracks(table).track.nunique() == 1


def test_layout_from_columns_without_attrs():
    table = _table([(f, "A", 300, 500, 250) for f in range(3)])
    table.attrs = {}
    assert link_tracks(table).track.tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match="no known layout"):
        link_tracks(table.drop(columns=["nose_x"]))


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda t: t.drop(columns="video"), r"lacks the columns \['video'\]"),
        (lambda t: t.assign(frame=t.frame + 0.5), "integer frame numbers; rows"),
        (
            lambda t: t.assign(video=[None, "clip", "clip"]),
            r"'video' has missing values in rows",
        ),
        (lambda t: t.drop(columns="l_ear_y"), r"lacks the 'coco18' keypoint columns \['l_ear_y'\]"),
        # infinity is broken input, not a missing keypoint (NaN or confidence 0)
        (
            lambda t: t.assign(r_hip_x=[0.0, np.inf, 1.0]),
            r"infinite values in the columns \['r_hip_x'\] at row\(s\) 1;",
        ),
    ],
)
def test_bad_tables_are_named(change, match):
    table = _table([(f, "A", 300, 500, 250) for f in range(3)])
    with pytest.raises(ValueError, match=match):
        link_tracks(change(table), layout="coco18")


@pytest.mark.parametrize(
    "params",
    [{"max_gap": 0}, {"max_distance": 0}, {"layout": "mpii"}, {"constant_velocity": "yes"}],
)
def test_bad_parameters(params):
    table = _table([(0, "A", 300, 500, 250)])
    with pytest.raises(ValueError, match=next(iter(params))):
        link_tracks(table, **params)


def test_track_agreement():
    assert track_agreement(["a", "a", "b", "b"], [5, 5, 6, 6]) == 1.0
    # a pedestrian split in two tracks loses its smaller part
    assert track_agreement(["a"] * 4 + ["b"] * 2, [0, 0, 0, 1, 2, 2]) == pytest.approx(5 / 6)
    # a track cannot be the track of two pedestrians
    assert track_agreement(["a"] * 3 + ["b"] * 2, [0] * 5) == pytest.approx(3 / 5)
    # both pedestrians' majority is track 0: b (3) gets it, a gets track 1 (1)
    ids = ["a", "a", "a", "b", "b", "b", "b"]
    assert track_agreement(ids, [0, 0, 1, 0, 0, 0, 1]) == pytest.approx(4 / 7)
    with pytest.raises(ValueError, match="same length"):
        track_agreement(["a"], [0, 1])
    with pytest.raises(ValueError, match="empty"):
        track_agreement([], [])
    with pytest.raises(ValueError, match=r"tracks has missing values at positions \[1\]"):
        track_agreement(["a", "b"], [0, None])


def test_tracks_agree_with_jaad_ids_on_the_vendored_sample(jaad_sample_dir):
    from skcross.datasets import load_jaad, read_openpose

    poses = read_openpose(jaad_sample_dir / "openpose")
    linked = link_tracks(poses)
    data = load_jaad(jaad_sample_dir, poses)
    # a track is (video, track): numbered within each video
    tracks = linked.loc[data.attrs["pose_index"], ["video", "track"]]
    pairs = list(zip(tracks.video, tracks.track, strict=True))
    assert track_agreement(list(zip(data.video, data.ped_id, strict=True)), pairs) >= 0.95


def test_pedestrians_are_kept_apart_on_the_vendored_sample(jaad_sample_dir):
    # every annotated box with a detection in it: 9 pedestrians, 5 of them in one
    # crowd of video 0067, where a track lost behind others took over the next
    # pedestrian to appear there (their main parts made 6 tracks before)
    from skcross.datasets import load_jaad, read_openpose

    poses = read_openpose(jaad_sample_dir / "openpose")
    linked = link_tracks(poses)
    every_box = {
        "min_box_width": None,
        "min_mean_confidence": None,
        "min_keypoint_confidence": None,
        "drop_occluded": None,
        "min_keypoints_in_box": 1,
    }
    data = load_jaad(jaad_sample_dir, poses, **every_box)
    tracks = linked["track"].loc[data.attrs["pose_index"]].to_numpy()
    main = (
        pd.Series(tracks)
        .groupby([data["video"].to_numpy(), data["ped_id"].to_numpy()])
        .agg(lambda t: t.value_counts().index[0])
    )
    assert len(main) == 9
    assert main.reset_index().groupby("level_0")[0].nunique().sum() >= 8


def test_a_lost_track_is_continued_only_close_to_where_it_was():
    # A walks right and is lost for 3 frames; B appears 0.25 pose sizes from where
    # A would be: within the gate of a track seen in the frame before, not of a lost one
    a = [(f, "A", 300 + 8 * f, 500, 250) for f in range(10)]
    b = [(f, "B", 300 + 8 * f + 60, 500, 250) for f in range(13, 20)]
    linked = link_tracks(_table(a + b))
    assert linked.groupby("truth").track.first().to_dict() == {"A": 0, "B": 1}
    # the same B right after A (no frame missed) is within the gate: one track
    b_next = [(f, "B", 300 + 8 * f + 60, 500, 250) for f in range(10, 17)]
    assert link_tracks(_table(a + b_next)).track.nunique() == 1
