import numpy as np
import pandas as pd
import pytest

from skcross import STABLE_KEYPOINTS, available_layouts, get_layout, keypoint_columns
from skcross.pose._input import flatten_pose_array, keypoint_xy
from skcross.pose._layouts import keypoint_column, layout_columns, split_keypoint_column

COCO18 = layout_columns("coco18")


def test_registry_names_and_orders():
    assert available_layouts() == ("body25", "coco17", "coco18", "halpe26")
    coco18 = get_layout("coco18").keypoints
    assert coco18 == (
        "nose", "neck", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow",
        "l_wrist", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
        "r_eye", "l_eye", "r_ear", "l_ear",
    )  # fmt: skip
    coco17 = get_layout("coco17")
    assert coco17.n_keypoints == 17 and "neck" not in coco17.keypoints
    assert coco17.keypoints[5:7] == ("l_shoulder", "r_shoulder")
    body25 = get_layout("body25")
    assert body25.n_keypoints == 25
    assert body25.keypoints[8] == "mid_hip" and body25.keypoints[24] == "r_heel"
    assert get_layout("halpe26").index("neck") == 18
    for name in available_layouts():
        layout = get_layout(name)
        assert len(set(layout.keypoints)) == layout.n_keypoints
        missing = set(STABLE_KEYPOINTS) - set(layout.keypoints) - {"neck"}
        assert not missing, (name, missing)


def test_unknown_layout_lists_known_ones():
    with pytest.raises(ValueError, match="Unknown keypoint layout 'mpii'.*'body25', 'coco17'"):
        get_layout("mpii")


def test_keypoint_columns():
    assert keypoint_columns("coco18", confidence=True, keypoints=["neck"]) == [
        "neck_x", "neck_y", "neck_c",
    ]  # fmt: skip
    assert len(keypoint_columns("body25")) == 50


def test_flatten_3d_and_reject_bad_channels():
    cube = np.arange(2 * 18 * 3, dtype=float).reshape(2, 18, 3)
    flat = flatten_pose_array(cube)
    assert flat.shape == (2, 54)
    np.testing.assert_array_equal(flat[0, :3], cube[0, 0])
    with pytest.raises(ValueError, match=r"\(n_samples, n_keypoints, 2\).*got shape \(2, 18, 4\)"):
        flatten_pose_array(np.zeros((2, 18, 4)))


def test_keypoint_xy_confidence_rules():
    X = np.zeros((1, 54))
    cube = X.reshape(1, 18, 3)
    cube[0, :, 0] = np.arange(18)
    cube[0, :, 2] = 0.9
    cube[0, 2, 2] = 0.0  # r_shoulder undetected
    cube[0, 8, 2] = 0.3  # r_hip weak
    xy = keypoint_xy(X, COCO18, ["neck", "r_shoulder", "r_hip"])
    assert xy[0, 0, 0] == 1 and np.isnan(xy[0, 1]).all() and xy[0, 2, 0] == 8
    xy = keypoint_xy(X, COCO18, ["neck", "r_hip"], min_confidence=0.5)
    assert np.isnan(xy[0, 1]).all()


def test_keypoint_xy_by_name_ignores_order_and_reports_missing_columns():
    df = pd.DataFrame({"neck_y": [2.0], "neck_x": [1.0], "neck_c": [0.0], "r_hip_x": [3.0]})
    with pytest.raises(ValueError, match=r"lacks the 'coco18' keypoint columns \['r_hip_y'\]"):
        keypoint_xy(df.to_numpy(), COCO18, ["neck", "r_hip"], feature_names=df.columns)
    xy = keypoint_xy(df.to_numpy(), COCO18, ["neck"], feature_names=df.columns)
    assert np.isnan(xy).all()  # confidence 0 -> missing


def test_keypoint_xy_reads_a_pose_table_by_name_and_rejects_infinity():
    table = pd.DataFrame(
        {
            "video": ["a", "b", "c"],  # not read
            "r_hip_y": pd.array([5.0, None, 6.0], dtype="Float64"),  # pd.NA: missing
            "neck_x": [1.0, 2.0, 3.0],
            "neck_y": [4.0, 5.0, 6.0],
            "r_hip_x": [7.0, 8.0, 9.0],
            "neck_c": [0.9, 0.0, np.nan],  # r_hip has no confidence: present
        },
        index=[10, 11, 12],
    )
    xy = keypoint_xy(table, COCO18, ["r_hip", "neck"])
    np.testing.assert_array_equal(
        xy, [[[7, 5], [1, 4]], [[8, np.nan], [np.nan, np.nan]], [[9, 6], [np.nan, np.nan]]]
    )
    with pytest.raises(ValueError, match=r"lacks the 'coco18' keypoint columns \['l_hip_x'"):
        keypoint_xy(table, COCO18, ["neck", "l_hip"])
    table.loc[12, "neck_c"] = -np.inf
    with pytest.raises(
        ValueError, match=r"infinite values in the columns \['neck_c'\] at row\(s\) 12;"
    ):
        keypoint_xy(table, COCO18, ["neck"])


def test_keypoint_column_names_one_channel_and_splits_back():
    assert keypoint_column("r_hip", "c") == "r_hip_c"
    for name in keypoint_columns("halpe26", confidence=True):
        assert keypoint_column(*split_keypoint_column(name)) == name
    for name in ("xtl", "r_hip_z", "hip", 3):
        assert split_keypoint_column(name) == (None, None)


def test_keypoint_columns_rejects_names_outside_the_layout():
    assert keypoint_columns("coco17", keypoints=["neck"]) == ["neck_x", "neck_y"]
    with pytest.raises(ValueError, match=r"'coco17' has no keypoints \['banana'\]"):
        keypoint_columns("coco17", keypoints=["neck", "banana"])


def test_convert_layout_keeps_the_confidences_it_has():
    from skcross import StablePoseSelector, convert_layout

    cube = np.zeros((1, 17, 3))
    cube[0, :, 0] = 10.0 + np.arange(17)
    cube[0, :, 1] = 100.0 + np.arange(17)
    cube[0, :, 2] = 0.8
    coco17 = get_layout("coco17")
    cube[0, coco17.index("l_knee"), :] = [0.0, 0.0, 0.0]  # undetected
    df = pd.DataFrame(cube.reshape(1, -1), columns=keypoint_columns("coco17", confidence=True))
    df = df.drop(columns=["nose_c", "r_shoulder_c"])  # only some confidences
    out = convert_layout(df, "coco17", "coco18")
    assert out.loc[0, "l_knee_c"] == 0.0  # still marked missing
    assert "nose_c" not in out and "r_shoulder_c" not in out
    assert out.loc[0, "neck_c"] == 0.8  # from the one shoulder that has one
    stable = StablePoseSelector().fit_transform(out)
    l_knee = STABLE_KEYPOINTS.index("l_knee")
    assert np.isnan(stable[0, 2 * l_knee : 2 * l_knee + 2]).all()
    assert not np.isnan(np.delete(stable[0], [2 * l_knee, 2 * l_knee + 1])).any()


@pytest.mark.parametrize("shape", [(2, 27, 2), (2, 12, 3)])
def test_3d_input_needs_the_layouts_keypoint_count(shape):
    from skcross import StablePoseSelector, convert_layout

    X = np.full(shape, 100.0)  # pixels (all-0..1 coordinates are refused as normalized)
    with pytest.raises(ValueError, match=r"'coco18' must have 18 keypoints.*got shape"):
        StablePoseSelector().fit(X)
    with pytest.raises(ValueError, match=r"'coco18' must have 18 keypoints"):
        convert_layout(X, "coco18", "coco17")
    selector = StablePoseSelector().fit(np.full((2, 54), 100.0))
    with pytest.raises(ValueError, match=r"'coco18' must have 18 keypoints"):
        selector.transform(X)


def test_aliases_and_layout_guess():
    from skcross.pose._layouts import canonical_column, looks_like_layout

    assert canonical_column("left_shoulder_x") == "l_shoulder_x"
    assert canonical_column("right_ankle_score") == "r_ankle_c"
    assert canonical_column("nose_score") == "nose_c"
    assert canonical_column("video") == "video"
    mmpose = [
        f"{kp.replace('l_', 'left_').replace('r_', 'right_')}_{a}"
        for kp in get_layout("coco17").keypoints
        for a in ("x", "y", "score")
    ]
    assert looks_like_layout(mmpose) == "coco17"
    assert looks_like_layout(keypoint_columns("body25")) == "body25"
    assert looks_like_layout(["video", "frame"]) is None


def test_convert_layout_refuses_columns_it_would_make_twice():
    from skcross import convert_layout
    from skcross.datasets import make_crossing_poses

    X, _, _ = make_crossing_poses(5, as_frame=False, random_state=0)
    coco18 = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    # read as COCO-17, the table's own neck would sit beside the derived one
    match = r"already has the columns \['neck_x'.*look like layout 'coco18'"
    with pytest.raises(ValueError, match=match):
        convert_layout(coco18, "coco17", "coco18")


def test_a_layout_is_resolved_once_per_call(monkeypatch):
    # the selector's fit, usable_mask and convert_layout resolve their layout at the edge
    # (layout_columns: names, aliases, sources); transform and the helpers read it
    from skcross import StablePoseSelector, convert_layout, usable_mask
    from skcross.pose import _layouts

    X = pd.DataFrame(
        np.tile(np.arange(54, dtype=float) + 1, (3, 1)),
        columns=keypoint_columns("coco18", confidence=True),
    )
    aliased = X.rename(columns={"l_shoulder_x": "left_shoulder_x"})
    calls = []
    real = _layouts.get_layout
    monkeypatch.setattr(_layouts, "get_layout", lambda layout: calls.append(layout) or real(layout))
    selector = StablePoseSelector().fit(X)
    assert len(calls) == 1
    selector.transform(X)
    assert len(calls) == 1  # transform reads layout_columns_, what fit resolved
    del calls[:]
    usable_mask("coco18", X)
    assert len(calls) == 1  # the selector's fit
    del calls[:]
    convert_layout(aliased, "coco18", "coco17")
    assert calls == ["coco18", "coco17"]
    resolved = _layouts.layout_columns("coco17")
    assert resolved is _layouts.layout_columns(get_layout("coco17"))  # registered: kept
    assert resolved.canonical["left_shoulder_x"] == "l_shoulder_x"
    assert resolved.gathered[:2] == ("r_shoulder", "l_shoulder") and resolved.sources[0] == (0, 1)
