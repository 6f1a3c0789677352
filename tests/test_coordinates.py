"""Coordinates: pixels by default, 0..1 refused unless declared, to_pixels undoes
anisotropic normalizations; OpenPose's (0, 0) is "not found" without a confidence."""

import warnings

import numpy as np
import pandas as pd
import pytest

from skcross import (
    compile_pipeline,
    keypoint_columns,
    make_paper_pipeline,
    to_pixels,
    usable_mask,
)
from skcross.datasets import load_jaad

from helpers import make_toy_poses

REFUSED = r"lie in \[0, 1\]"


@pytest.fixture(scope="module")
def toy():
    X, y = make_toy_poses(30, seed=1)
    pipe = make_paper_pipeline(hidden_layer_sizes=(16,), max_epochs=5, random_state=0)
    return X, pipe.fit(X, y)


def _image_normalized(X, size=(1920, 1080)):
    cube = X.reshape(len(X), -1, 3).copy()
    cube[:, :, :2] /= np.asarray(size, dtype=float)
    return cube.reshape(len(X), -1)


def test_pipeline_and_compiled_refuse_unit_coordinates(toy):
    X, pipe = toy
    unit = _image_normalized(X)
    with pytest.raises(ValueError, match=REFUSED):
        pipe.predict(unit)
    fast = compile_pipeline(pipe)
    with pytest.raises(ValueError, match=REFUSED):
        fast.predict(unit)
    with pytest.raises(ValueError, match=REFUSED):  # the one-pose path
        fast.predict(unit[0])
    with pytest.raises(ValueError, match=REFUSED):
        make_paper_pipeline(max_epochs=1).fit(unit, np.array(["C", "NC", "LONG"] * 30))
    # pixels pass, and so do poses with no coordinate at all
    pipe.predict(X)
    fast.predict(X[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.predict(np.full((1, X.shape[1]), np.nan))


def test_declared_coordinates_give_the_pixel_states(toy):
    X, pipe = toy
    expected = pipe.predict(X)
    back = to_pixels(_image_normalized(X), "image-normalized", image_size=(1920, 1080),
                     layout="coco18")  # fmt: skip
    np.testing.assert_allclose(back, X, rtol=1e-12)
    assert (pipe.predict(back) == expected).all()
    # an isotropic normalization (a square crop) is fine as it is, once declared
    square = X.reshape(len(X), -1, 3).copy()
    square[:, :, :2] /= 2000.0
    square = square.reshape(len(X), -1)
    pipe.set_params(select__coordinates="normalized")
    try:
        assert (pipe.predict(square) == expected).all()
        assert (compile_pipeline(pipe).predict(square[0]) == expected[0]).all()
    finally:
        pipe.set_params(select__coordinates="pixels")


def test_to_pixels_crop_normalized_table():
    table = pd.DataFrame(
        {"neck_x": [0.5, 0.0, 0.25], "neck_y": [0.2, 0.0, 0.5], "neck_c": [0.9, 0.0, 0.8],
         "r_hip_x": [0.4, 0.0, 0.0], "r_hip_y": [0.6, 0.0, 0.0], "frame": [1, 2, 3],
         "xtl": 100.0, "ytl": 50.0, "xbr": 140.0, "ybr": 150.0}
    )  # fmt: skip
    out = to_pixels(table, "crop-normalized")
    assert out[["neck_x", "neck_y"]].values.tolist()[0] == [120.0, 70.0]
    # (0, 0) without a confidence is "not found": NaN, not the box's corner
    assert np.isnan(out.loc[2, ["r_hip_x", "r_hip_y"]].to_numpy(dtype=float)).all()
    assert np.isnan(out.loc[1, ["neck_x", "neck_y"]].to_numpy(dtype=float)).all()  # conf 0
    assert out["frame"].tolist() == [1, 2, 3] and table.loc[0, "neck_x"] == 0.5  # a copy
    with pytest.raises(ValueError, match="box columns"):
        to_pixels(table.drop(columns=["xtl"]), "crop-normalized")
    with pytest.raises(ValueError, match="image_size"):
        to_pixels(table, "image-normalized")
    with pytest.raises(ValueError, match="coordinates must be one of"):
        to_pixels(table, "metres")
    with pytest.raises(ValueError, match="layout"):
        to_pixels(np.zeros((2, 36)), "image-normalized", image_size=(10, 10))
    assert to_pixels(table, "pixels") is table


def test_zero_keypoints_are_missing_without_confidences(toy):
    X, pipe = toy
    xy = X.reshape(len(X), -1, 3)[:, :, :2].reshape(len(X), -1).copy()
    fitted = make_paper_pipeline(hidden_layer_sizes=(16,), max_epochs=5, random_state=0)
    fitted.fit(xy, pipe.predict(X))
    neck = keypoint_columns("coco18").index("neck_x")
    zeroed = xy.copy()
    zeroed[:, neck : neck + 2] = 0.0
    nan = xy.copy()
    nan[:, neck : neck + 2] = np.nan
    assert not usable_mask(fitted, zeroed).any()  # no neck: no centre
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        np.testing.assert_array_equal(fitted.predict_proba(zeroed), fitted.predict_proba(nan))
        fast = compile_pipeline(fitted)
        np.testing.assert_allclose(fast.predict_proba(zeroed), fitted.predict_proba(nan), atol=1e-6)
    # a confidence above 0 says the keypoint is there, even at (0, 0)
    with_conf = X.copy()
    with_conf[:, 3:5] = 0.0  # COCO-18 neck x, y; its confidence stays
    assert usable_mask(pipe, with_conf).all()


def test_jaad_sample_rewritten_is_refused_then_the_same(jaad_sample_dir, toy):
    _, pipe = toy
    table = load_jaad(jaad_sample_dir, jaad_sample_dir / "openpose")
    xs = [c for c in keypoint_columns("coco18") if c.endswith("_x") and c in table]
    ys = [c for c in keypoint_columns("coco18") if c.endswith("_y") and c in table]
    crop = table.copy()
    crop[xs] = (table[xs].to_numpy() - table[["xtl"]].to_numpy()) / (
        table["xbr"] - table["xtl"]
    ).to_numpy()[:, None]
    crop[ys] = (table[ys].to_numpy() - table[["ytl"]].to_numpy()) / (
        table["ybr"] - table["ytl"]
    ).to_numpy()[:, None]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = pipe.predict(table)
        with pytest.raises(ValueError, match=REFUSED):
            pipe.predict(crop)
        assert (pipe.predict(to_pixels(crop, "crop-normalized")) == expected).all()
