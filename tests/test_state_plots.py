"""skcross.metrics' pictures of predicted states: a track's states, skeletons, a summary."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex

from skcross import get_layout, keypoint_columns
from skcross.metrics import (
    frame_image_path,
    plot_skeleton,
    plot_state_summary,
    plot_track,
    plot_track_states,
    state_colors,
)


def _pose(layout="coco18"):
    names = get_layout(layout).keypoints
    rng = np.random.RandomState(0)
    return np.column_stack([rng.uniform(100, 200, len(names)), rng.uniform(50, 400, len(names))])


def test_skeleton_draws_the_layout_edges_in_the_state_colour():
    for layout in ("coco18", "coco17", "body25", "halpe26"):
        ax = plot_skeleton(_pose(layout), layout, states=["LONG"])
        limbs = [line for line in ax.lines if line.get_linestyle() == "-"]
        assert len(limbs) == len(get_layout(layout).edges)
        assert {to_hex(line.get_color()) for line in limbs} == {state_colors(["LONG"])["LONG"]}


def test_skeleton_leaves_out_missing_keypoints_and_no_state_is_grey():
    pose = _pose()
    neck = get_layout("coco18").index("neck")
    pose[neck] = 0.0  # (0, 0) without a confidence: not found
    ax = plot_skeleton(pose, "coco18", states=[None])
    touching = [e for e in get_layout("coco18").edge_indices() if neck in e]
    limbs = [line for line in ax.lines if line.get_linestyle() == "-"]
    assert len(limbs) == len(get_layout("coco18").edges) - len(touching)
    assert {to_hex(line.get_color()) for line in limbs} == {to_hex("0.6")}
    assert ax.get_ylim()[0] > ax.get_ylim()[1]  # image coordinates: y down
    with pytest.raises(ValueError, match="2 states for 1 poses"):
        plot_skeleton(pose, "coco18", states=["C", "NC"])
    with pytest.raises(ValueError, match="layout 'coco18'"):
        plot_skeleton(np.zeros((17, 2)), "coco18")
    for shape in ((17, 3), (2, 18, 4)):  # the message names the layout's k and the shape given
        with pytest.raises(ValueError, match=rf"layout 'coco18'.*k = 18; got shape \({shape[0]}, "):
            plot_skeleton(np.zeros(shape), "coco18")


def test_skeleton_over_an_image_and_from_a_table():
    image = np.zeros((480, 640, 3))
    table = pd.DataFrame([_pose().ravel()], columns=keypoint_columns("coco18"))
    ax = plot_skeleton(table, "coco18", states=["C"], image=image)
    assert len(ax.images) == 1
    with pytest.raises(ValueError, match="lacks the 'coco18' keypoint columns"):
        plot_skeleton(table.drop(columns=["neck_x"]), "coco18")


def _track(n=20, smoothed=True):
    rng = np.random.RandomState(1)
    proba = rng.dirichlet([1, 1, 1], n)
    track = pd.DataFrame(proba, columns=["p_C", "p_NC", "p_LONG"])
    track.insert(0, "state", np.array(["C", "NC", "LONG"])[proba.argmax(axis=1)])
    track.insert(0, "frame", np.arange(n)[::-1])  # any row order
    track.loc[3, ["state", "p_C", "p_NC", "p_LONG"]] = [None, np.nan, np.nan, np.nan]
    if smoothed:
        track["state_smoothed"] = "C"
        for c in ("C", "NC", "LONG"):
            track[f"p_{c}_smoothed"] = 1.0 if c == "C" else 0.0
    return track.assign(video="v", track=0)


def test_track_states_strips_and_lines():
    track = _track()
    ax = plot_track_states(track, labels="state")
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels == ["smoothed", "state", "label", "p = 0", "p = 1"]
    # one cell per frame and strip; a line per state per pose, and smoothed
    assert len(ax.patches) >= 3 * len(track)
    assert len([line for line in ax.lines if len(line.get_xdata()) == len(track)]) == 6
    ax = plot_track_states(_track(smoothed=False))
    assert [t.get_text() for t in ax.get_yticklabels()] == ["state", "p = 0", "p = 1"]
    with pytest.raises(ValueError, match="lack the columns"):
        plot_track_states(track.drop(columns=["frame"]))
    with pytest.raises(ValueError, match="3 labels for 20 rows"):
        plot_track_states(track, labels=["C"] * 3)


def test_track_figure_and_summary(tmp_path):
    track = _track(8)
    poses = pd.DataFrame([_pose().ravel()] * 8, columns=keypoint_columns("coco18"))
    figure = plot_track(track, poses, layout="coco18", n_poses=4)
    assert len(figure.axes) == 1 + 4
    with pytest.raises(ValueError, match="7 poses for 8 rows"):
        plot_track(track, poses.iloc[:7], layout="coco18")
    other = _track(5).assign(track=1, state_smoothed=None)
    ax = plot_state_summary([track, other])
    assert [t.get_text() for t in ax.get_yticklabels()] == ["v / 0 (8)", "v / 1 (5)"]
    assert "13 poses, 2 tracks" == ax.get_title()


def test_frame_image_path_patterns(tmp_path):
    (tmp_path / "video_0001").mkdir()
    for name in ("00007.png", "frame_8.jpg", "notes.txt"):
        (tmp_path / "video_0001" / name).write_bytes(b"")
    (tmp_path / "42.png").write_bytes(b"")
    assert frame_image_path(tmp_path, "video_0001", 7).name == "00007.png"
    assert frame_image_path(tmp_path, "video_0001", 8).name == "frame_8.jpg"
    assert frame_image_path(tmp_path, "other", 42).name == "42.png"
    assert frame_image_path(tmp_path, "video_0001", 9) is None


def test_a_pose_that_is_not_usable_is_drawn_without_a_state():
    track = _track(smoothed=False).assign(usable=True)
    track.loc[5, "usable"] = False  # the model's answer is there, not to be trusted
    ax = plot_track_states(track)
    white = [p for p in ax.patches if p.get_facecolor()[:3] == (1.0, 1.0, 1.0)]
    assert len(white) == 2  # row 3 has no state, row 5 is not usable
    gaps = [np.isnan(line.get_ydata()).sum() for line in ax.lines if len(line.get_xdata()) == 20]
    assert gaps == [2, 2, 2]
    summary = plot_state_summary(track)
    assert [t.get_text() for t in summary.get_legend().get_texts()][-1] == "no state"
