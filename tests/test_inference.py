"""compile_pipeline: the numpy predictor reproduces the fitted pipeline."""

import pickle

import numpy as np
import pandas as pd
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skcross import (
    InvalidPoseWarning,
    compile_pipeline,
    keypoint_columns,
    make_paper_pipeline,
)

from helpers import PIPELINE_CONFIGS, fit_pipeline, make_raw_poses

# the random poses below include some without a neck: imputed, with a warning
pytestmark = pytest.mark.filterwarnings("ignore::skcross.InvalidPoseWarning")


def assert_same_predictions(fast, pipe, X):
    expected_proba = pipe.predict_proba(X)
    expected_features = pipe[:-1].transform(X)
    proba = fast.predict_proba(X)
    features = fast.transform(X)
    labels = fast.predict(X)
    np.testing.assert_allclose(features, expected_features, rtol=0, atol=1e-12)
    np.testing.assert_allclose(proba, expected_proba, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(labels, pipe.classes_[expected_proba.argmax(axis=1)])
    assert labels.dtype == pipe.classes_.dtype


@pytest.mark.parametrize("layout, confidence, params", PIPELINE_CONFIGS)
def test_compiled_matches_pipeline(layout, confidence, params):
    X, y = make_raw_poses(300, layout, confidence=confidence)
    pipe = fit_pipeline(X, y, layout=layout, **params)
    fast = compile_pipeline(pipe)
    assert fast.n_features_in_ == X.shape[1]
    assert_same_predictions(fast, pipe, X)
    # the missing keypoints really were exercised
    assert np.isnan(pipe[:1].transform(X)).any()
    assert_one_pose_path_is_exact(fast, X)


def assert_one_pose_path_is_exact(fast, X):
    """One pose takes a Python-float path: it must give the batch's bits."""
    one_by_one = np.vstack([fast.transform(X[i : i + 1]) for i in range(len(X))])
    np.testing.assert_array_equal(one_by_one, fast.transform(X))


def test_compiled_matches_pipeline_on_dataframes_by_name():
    X, y = make_raw_poses(200)
    columns = keypoint_columns("coco18", confidence=True)
    frame = pd.DataFrame(X, columns=columns)
    # shuffled columns and no confidence for the right hip: present by default
    frame = frame.drop(columns=["r_hip_c"]).iloc[:, ::-1]
    pipe = fit_pipeline(frame, y)
    fast = compile_pipeline(pipe)
    assert list(fast.feature_names_in_) == list(frame.columns)
    assert_same_predictions(fast, pipe, frame)
    assert_one_pose_path_is_exact(fast, frame.to_numpy())
    # unlike the pipeline, it also reads a frame with the columns in another order
    np.testing.assert_array_equal(
        fast.predict_proba(frame[sorted(frame.columns)]), fast.predict_proba(frame)
    )


def test_single_pose_shapes():
    X, y = make_raw_poses(120)
    pipe = fit_pipeline(X, y)
    fast = compile_pipeline(pipe)
    expected = fast.predict_proba(X[:3])
    np.testing.assert_allclose(fast.predict_proba(X[0]), expected[:1])
    np.testing.assert_allclose(fast.predict_proba(X[0].reshape(18, 3)), expected[:1])
    np.testing.assert_allclose(fast.predict_proba(X[:3].reshape(3, 18, 3)), expected)
    np.testing.assert_allclose(fast.predict_proba(X[:3].tolist()), expected)
    np.testing.assert_allclose(fast.predict_proba(X[:3].astype(np.float32)), expected, atol=1e-5)
    assert fast(X[0]).shape == (1,)
    np.testing.assert_array_equal(fast(X[:3]), fast.predict(X[:3]))


def test_invalid_poses_follow_on_invalid():
    X, y = make_raw_poses(120)
    pipe = fit_pipeline(X, y)
    bad = X[:4].copy()
    bad[0, 3:6] = [np.nan, np.nan, 1.0]  # neck (keypoint 1) missing
    bad[1, 0::3] = 5.0
    bad[1, 1::3] = 7.0  # every keypoint at the same height: height 0
    fast = compile_pipeline(pipe)
    with pytest.warns(InvalidPoseWarning, match=r"2 pose\(s\).*row\(s\) 0, 1"):
        proba = fast.predict_proba(bad)
    with pytest.warns(InvalidPoseWarning):
        np.testing.assert_allclose(proba, pipe.predict_proba(bad), atol=1e-5)

    pipe.set_params(normalize__on_invalid="raise")
    strict = compile_pipeline(pipe)
    with pytest.raises(ValueError, match=r"row\(s\) 0, 1"):
        strict.predict(bad)
    with pytest.raises(ValueError, match=r"row\(s\) 0, 1"):
        pipe.predict(bad)


def test_bad_input_errors():
    X, y = make_raw_poses(120)
    fast = compile_pipeline(fit_pipeline(X, y))
    with pytest.raises(ValueError, match="54 values each"):
        fast.predict(X[:, :36])
    with pytest.raises(ValueError, match="at least one pose"):
        fast.predict(X[:0])
    bad = X[:2].copy()
    bad[1, 40] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        fast.predict(bad)
    with pytest.raises(ValueError, match="infinity"):
        fast.predict(bad[1])  # the one-pose path checks too


def test_rejects_other_pipelines():
    X, y = make_raw_poses(60)
    with pytest.raises(TypeError, match="paper pipeline"):
        compile_pipeline(make_pipeline(StandardScaler()))
    pipe = fit_pipeline(X, y)
    pipe.set_params(impute__add_indicator=True)
    with pytest.raises(ValueError, match="indicator"):
        compile_pipeline(pipe)
    with pytest.raises(Exception, match="not fitted"):
        compile_pipeline(make_paper_pipeline())


def test_compiled_is_a_snapshot_and_pickles():
    X, y = make_raw_poses(150)
    pipe = fit_pipeline(X, y)
    fast = compile_pipeline(pipe)
    before = fast.predict_proba(X)
    pipe.set_params(mlp__random_state=1).fit(X, y)  # refit: new weights
    np.testing.assert_array_equal(fast.predict_proba(X), before)
    assert np.abs(pipe.predict_proba(X) - before).max() > 1e-3
    restored = pickle.loads(pickle.dumps(fast))
    np.testing.assert_array_equal(restored.predict_proba(X), before)
    assert "layers=[18, 16, 16, 3]" in repr(fast)


def test_one_pose_through_a_swept_wide_layer():
    # a 520 x 520 float32 layer is over 1 MiB: one pose sweeps it in halves
    X, y = make_raw_poses(150, seed=4)
    pipe = make_paper_pipeline(hidden_layer_sizes=(520, 520), max_epochs=1, random_state=0)
    pipe.set_params(normalize__on_invalid="nan").fit(X, y)
    fast = compile_pipeline(pipe)
    assert fast._halves[1] is not None and fast._halves[0] is None
    expected = pipe.predict_proba(X[:6])
    # consecutive calls alternate the sweep direction: both must agree
    one_by_one = np.vstack([fast.predict_proba(X[i]) for i in range(6)])
    again = np.vstack([fast.predict_proba(X[i]) for i in range(6)])
    np.testing.assert_allclose(one_by_one, expected, atol=1e-5)
    np.testing.assert_allclose(again, one_by_one, atol=1e-6)
    np.testing.assert_allclose(fast.predict_proba(X[:6]), expected, atol=1e-5)


def test_dropout_models_compile_and_nullable_dataframes_work():
    X, y = make_raw_poses(120)
    pipe = fit_pipeline(X, y, dropout=0.3)
    fast = compile_pipeline(pipe)  # dropout is the identity at inference
    assert_same_predictions(fast, pipe, X)
    columns = keypoint_columns("coco18", confidence=True)
    df = pd.DataFrame(X, columns=columns)
    pipe_df = fit_pipeline(df, y)
    nullable = df.convert_dtypes()  # Float64 columns, pd.NA where missing
    assert nullable.isna().to_numpy().any()
    np.testing.assert_allclose(
        compile_pipeline(pipe_df).predict_proba(nullable),
        pipe_df.predict_proba(nullable),
        rtol=0,
        atol=1e-5,
    )
    with pytest.raises(ValueError, match=r"lacks the fitted columns \['neck_x'\]"):
        compile_pipeline(pipe_df).predict(df.drop(columns="neck_x"))
