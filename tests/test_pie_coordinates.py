"""PIE-style crop coordinates (0..1 of each pedestrian's crop, no boxes), on a trimmed copy
of the released PIE set 05 OpenPose table (tests/data/pie_openpose_set05/poses.csv)."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skcross import load_model, make_robust_pipeline
from skcross.cli import main
from skcross.datasets import make_crossing_poses, read_poses
from skcross.pose._input import read_keypoints
from skcross.pose._layouts import layout_columns


def _with_confidences(table):
    """Confidence 1 where a keypoint is present, 0 where not, as ``skcross predict`` fills
    them in."""
    present = read_keypoints(table, COCO18).present.astype(float)
    return table.assign(
        **{f"{kp}_c": present[:, i] for i, kp in enumerate(COCO18.layout.keypoints)}
    )


COCO18 = layout_columns("coco18")


PIE = Path(__file__).parent / "data" / "pie_openpose_set05" / "poses.csv"
BOX = {"xtl": 800.0, "ytl": 400.0, "xbr": 860.0, "ybr": 560.0}  # a 60 x 160 px crop


def test_the_table_is_read_as_released_and_refused_as_pixels():
    table = read_poses(PIE)
    assert table.attrs["layout"] == "coco18" and len(table) == 28
    xy = table[[c for c in table.columns if c.endswith(("_x", "_y"))]].to_numpy()
    assert np.nanmin(xy) >= 0 and np.nanmax(xy) <= 1  # crop-relative
    for model in (load_model(), make_robust_pipeline(hidden_layer_sizes=(8,), max_epochs=1)):
        if not hasattr(model, "classes_"):
            model.fit(*make_crossing_poses(60, random_state=0)[:2])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(ValueError, match=r"lie in \[0, 1\].*crop-normalized"):
                model.predict(_with_confidences(table))


def test_crop_normalized_without_boxes_is_refused_naming_the_box_columns():
    with pytest.raises(ValueError) as caught:
        read_poses(PIE, coordinates="crop-normalized")
    message = str(caught.value)
    assert str(PIE) in message and "crop-normalized" in message
    assert "['xtl', 'ytl', 'xbr', 'ybr']" in message and "'normalized'" in message


def test_crop_normalized_with_boxes_is_brought_to_pixels(tmp_path):
    released = pd.read_csv(PIE)
    boxed = tmp_path / "pie_boxes.csv"
    released.assign(**BOX).to_csv(boxed, index=False)
    pixels = read_poses(boxed, coordinates="crop-normalized")
    np.testing.assert_allclose(pixels["neck_x"], released["neck_x"] * 60 + 800)
    np.testing.assert_allclose(pixels["neck_y"], released["neck_y"] * 160 + 400)
    assert pixels["neck_x"].isna().sum() == released["neck_x"].isna().sum()  # no pose: none
    model = load_model()  # COCO-17 keypoints by name; in pixels now, so not refused
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        usable = model.usable_mask(_with_confidences(pixels))
    assert usable.sum() > 0 and not usable[:4].any()  # the 4 rows without a pose


def test_the_other_declarations(tmp_path):
    table = read_poses(PIE, coordinates="normalized")  # square crops: read as they are
    pd.testing.assert_frame_equal(table, read_poses(PIE))
    scaled = read_poses(PIE, coordinates="image-normalized", image_size=(1920, 1080))
    np.testing.assert_allclose(scaled["neck_y"], table["neck_y"] * 1080)
    with pytest.raises(ValueError, match=r"image_size=\(width, height\)"):
        read_poses(PIE, coordinates="image-normalized")
    with pytest.raises(ValueError, match=r"coordinates must be one of"):
        read_poses(PIE, coordinates="crop")


def test_the_command_line_refuses_it_alike(tmp_path, capsys):
    out = str(tmp_path / "states.csv")
    assert main(["predict", str(PIE), "--out", out, "--quiet"]) != 0
    assert "lie in [0, 1]" in capsys.readouterr().err
    args = ["predict", str(PIE), "--out", out, "--coordinates", "crop-normalized"]
    assert main(args) != 0
    err = capsys.readouterr().err
    assert "lacks the box columns ['xtl', 'ytl', 'xbr', 'ybr']" in err
