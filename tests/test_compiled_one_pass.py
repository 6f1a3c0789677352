"""The compiled predictor's one pass (usable_and_proba) answers as its two calls
(usable_mask, predict_proba) do, and skcross predict reads it."""

import warnings

import numpy as np
import pandas as pd

from skcross import InvalidPoseWarning, compile_pipeline, load_model, make_paper_pipeline
from skcross.datasets import make_crossing_poses
from skcross.deploy._predict import VideoPredictor
from skcross.models._builtin import keypoints_in_layout


def _separate(fast, X):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InvalidPoseWarning)
        return fast.usable_mask(X), fast.predict_proba(X)


def test_one_pass_equals_the_two_calls_on_real_poses(jaad_alphapose_path):
    fast = load_model()
    X = keypoints_in_layout(pd.read_parquet(jaad_alphapose_path), fast.layout_)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InvalidPoseWarning)  # the mask counts them
        usable, proba = fast.usable_and_proba(X)
    assert 0 < usable.sum() < len(usable)  # the real sample has unusable poses
    expected_usable, expected_proba = _separate(fast, X)
    np.testing.assert_array_equal(usable, expected_usable)
    np.testing.assert_array_equal(proba, expected_proba)


def test_a_refused_pose_gets_no_probabilities():
    X, y, _ = make_crossing_poses(40, random_state=0)
    pipe = make_paper_pipeline(hidden_layer_sizes=(4,), max_epochs=1, random_state=0)
    pipe.set_params(normalize__on_invalid="raise").fit(X, y)
    fast = compile_pipeline(pipe)
    X = X.copy()
    X[[1, 5]] = np.nan  # nobody there
    usable, proba = fast.usable_and_proba(X)
    assert np.flatnonzero(~usable).tolist() == [1, 5]
    assert np.isnan(proba[~usable]).all()
    np.testing.assert_array_equal(proba[usable], fast.predict_proba(X[usable]))
    # skcross predict: the compiled one pass and the pipeline's two calls agree
    table = make_crossing_poses(40, random_state=0, as_frame=True).data
    table.iloc[[1, 5]] = np.nan
    table = table.assign(video="v", frame=range(len(table)), track=0)
    table.attrs["layout"] = fast.layout_
    compiled = VideoPredictor(pipe).predict(table, "t")
    piped = VideoPredictor(pipe)
    piped.predictor, piped.compiled = pipe, False
    expected = piped.predict(table, "t")
    assert compiled["usable"].tolist() == expected["usable"].tolist()
    pd.testing.assert_frame_equal(compiled, expected, atol=1e-6)


def test_a_pipelines_one_pass_reads_the_poses_once_and_answers_as_its_two_calls():
    from unittest import mock

    from skcross import StablePoseSelector, usable_mask
    from skcross.pose._usable import usable_and_proba

    X, y, _ = make_crossing_poses(40, random_state=0)
    X[[1, 5]] = np.nan  # nobody there
    for on_invalid in ("nan", "raise"):
        pipe = make_paper_pipeline(hidden_layer_sizes=(4,), max_epochs=1, random_state=0)
        pipe.set_params(normalize__on_invalid=on_invalid).fit(np.delete(X, [1, 5], 0), y[2:])
        transform = StablePoseSelector.transform
        with mock.patch.object(StablePoseSelector, "transform", autospec=True) as spy:
            spy.side_effect = transform
            usable, proba = usable_and_proba(pipe, X)
        assert spy.call_count == 1  # the selector reads and checks the poses once
        np.testing.assert_array_equal(usable, usable_mask(pipe, X))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InvalidPoseWarning)
            if on_invalid == "nan":
                np.testing.assert_array_equal(proba, pipe.predict_proba(X))
            else:  # the usable poses alone, NaN for the others
                np.testing.assert_array_equal(proba[usable], pipe.predict_proba(X[usable]))
                assert np.isnan(proba[~usable]).all()
