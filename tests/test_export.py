"""export_onnx: onnxruntime runs the whole pipeline as the pipeline does."""

# onnx and onnxruntime come with the `test` extra: a missing one fails here
import numpy as np
import onnx
import onnxruntime as ort
import pandas as pd
import pytest

from skcross import export_onnx, keypoint_columns, make_paper_pipeline

from helpers import PIPELINE_CONFIGS, fit_pipeline, make_raw_poses

pytestmark = pytest.mark.filterwarnings("ignore::skcross.InvalidPoseWarning")


def run(model, X, dtype=np.float32):
    session = ort.InferenceSession(model.SerializeToString())
    return session.run(None, {"poses": np.asarray(X, dtype=dtype)})


def normalizable(pipe, X):
    return ~np.isnan(pipe[:2].transform(X)).all(axis=1)


@pytest.mark.parametrize("layout, confidence, params", PIPELINE_CONFIGS)
@pytest.mark.parametrize("input_dtype", ["float32", "float64"])
def test_onnx_matches_predict_proba(layout, confidence, params, input_dtype):
    X, y = make_raw_poses(300, layout, confidence=confidence, seed=1)
    pipe = fit_pipeline(X, y, layout=layout, **params)
    model = export_onnx(pipe, input_dtype=input_dtype)
    labels, proba, ok = run(model, X, dtype=input_dtype)
    expected = pipe.predict_proba(X)
    assert proba.shape == expected.shape
    np.testing.assert_allclose(proba, expected, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(labels.astype(str), pipe.predict(X))
    np.testing.assert_array_equal(ok, normalizable(pipe, X))
    # both kinds of missing keypoints and some non-normalizable poses occur
    assert np.isnan(X).any()
    if confidence:
        assert (X[:, 2::3] == 0).any()
    assert 0 < (~ok).sum() < len(X)


def test_onnx_one_pose_and_missing_keypoints_by_hand():
    X, y = make_raw_poses(200, seed=2)
    pipe = fit_pipeline(X, y)
    pose = X[:1].copy()
    pose[0, 3:6] = [200.0, 100.0, 0.9]  # a present neck
    variants = [pose.copy() for _ in range(5)]
    variants[1][0, 24:26] = np.nan  # r_hip (keypoint 8) coordinates NaN
    variants[2][0, 29] = 0.0  # r_knee (keypoint 9) confidence 0
    variants[3][0, 27:29] = np.nan  # r_knee coordinates NaN
    variants[4][0, 5] = 0.0  # neck confidence 0: not normalizable
    batch = np.vstack(variants)
    labels, proba, ok = run(export_onnx(pipe), batch)
    np.testing.assert_allclose(proba, pipe.predict_proba(batch), atol=1e-5)
    np.testing.assert_array_equal(ok, [True, True, True, True, False])
    # the hip really is missing in the pipeline's selected keypoints (r_hip is 3rd)
    assert np.isnan(pipe[:1].transform(batch[1:2])[0, 6:8]).all()
    one_label, one_proba, _ = run(export_onnx(pipe), batch[:1])
    np.testing.assert_allclose(one_proba, proba[:1], atol=1e-6)


def test_onnx_from_dataframe_pipeline_and_integer_labels(tmp_path):
    X, y = make_raw_poses(200, seed=3)
    frame = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    frame = frame.drop(columns=["l_knee_c"])
    y_int = np.searchsorted(np.unique(y), y)
    pipe = fit_pipeline(frame, y_int)
    path = tmp_path / "pipe.onnx"
    model = export_onnx(pipe, path)
    assert path.stat().st_size > 0
    labels, proba, _ = run(onnx.load(path), frame.to_numpy())
    np.testing.assert_allclose(proba, pipe.predict_proba(frame), atol=1e-5)
    assert labels.dtype == np.int64
    np.testing.assert_array_equal(labels, pipe.predict(frame))
    assert model.opset_import[0].version == 17


def test_onnx_errors():
    with pytest.raises(ValueError, match="input_dtype"):
        export_onnx(make_paper_pipeline(), input_dtype="int8")
    with pytest.raises(Exception, match="not fitted"):
        export_onnx(make_paper_pipeline())


def test_onnx_exports_a_dropout_model():
    X, y = make_raw_poses(80)
    pipe = fit_pipeline(X, y, dropout=0.3)
    label, proba, _ = run(export_onnx(pipe), X)
    np.testing.assert_allclose(proba, pipe.predict_proba(X), rtol=0, atol=1e-5)


def test_onnx_bool_classes_give_bool_labels():
    X, y = make_raw_poses(120, seed=4)
    y_bool = y == "C"
    pipe = fit_pipeline(X, y_bool)
    labels, proba, _ = run(export_onnx(pipe), X)
    assert labels.dtype == np.bool_
    np.testing.assert_array_equal(labels, pipe.predict(X))
