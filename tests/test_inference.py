"""compile_pipeline: the numpy predictor reproduces the fitted pipeline."""

import pickle
import warnings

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
from skcross.pose._invalid import NAN_ROWS_NOTE

from helpers import PIPELINE_CONFIGS, fit_pipeline, heavy_modules_after, make_raw_poses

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

    # the compiled predictor says what the pipeline's normalizer says, word for word
    with pytest.warns(InvalidPoseWarning) as compiled_warning:
        fast.predict(bad)
    with pytest.warns(InvalidPoseWarning) as pipeline_warning:
        pipe.predict(bad)
    message = str(compiled_warning[0].message)
    assert message == str(pipeline_warning[0].message)
    assert message.endswith(f"at row(s) 0, 1. {NAN_ROWS_NOTE}")

    pipe.set_params(normalize__on_invalid="raise")
    strict = compile_pipeline(pipe)
    with pytest.raises(ValueError, match=r"row\(s\) 0, 1") as compiled_error:
        strict.predict(bad)
    with pytest.raises(ValueError, match=r"row\(s\) 0, 1") as pipeline_error:
        pipe.predict(bad)
    assert str(compiled_error.value) == str(pipeline_error.value)
    assert str(compiled_error.value).endswith(
        "Drop them, or pass on_invalid='nan' to emit NaN rows instead."
    )
    with pytest.raises(ValueError) as one_pose_error:  # the one-pose path, too
        strict.predict(bad[1])
    with pytest.raises(ValueError) as pipeline_error:
        pipe.predict(bad[1:2])
    assert str(one_pose_error.value) == str(pipeline_error.value)


def test_bad_input_errors():
    X, y = make_raw_poses(120)
    fast = compile_pipeline(fit_pipeline(X, y))
    with pytest.raises(ValueError, match="54 values each"):
        fast.predict(X[:, :40])
    with pytest.raises(ValueError, match="36 values each.*add a confidence"):
        fast.predict(X[:, :36])
    with pytest.raises(ValueError, match="at least one pose"):
        fast.predict(X[:0])
    bad = X[:2].copy()
    bad[1, 40] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        fast.predict(bad)
    with pytest.raises(ValueError, match="infinity"):
        fast.predict(bad[1])  # the one-pose path checks too


def test_one_pose_infinity_check_reads_every_value():
    """The one-pose path scans a row for infinity only when its sum is not
    finite: NaN beside an infinity, +inf beside -inf and a finite row whose sum
    overflows are all read as the batch path reads them."""
    X, y = make_raw_poses(120)
    fast = compile_pipeline(fit_pipeline(X, y))
    for values in ([np.nan, np.inf], [np.inf, -np.inf], [-np.inf]):
        bad = X[:1].copy()
        bad[0, [0, 40, 41][: len(values)]] = values
        for rows in (bad, np.vstack([bad, X[:1]])):
            with pytest.raises(ValueError, match="infinity"):
                fast.predict(rows)
    huge = X[:4].copy()
    huge[:, [0, 1]] = 1.7e308  # the nose: not read; the sum of its x and y overflows
    assert_one_pose_path_is_exact(fast, huge)
    np.testing.assert_array_equal(fast.transform(huge), fast.transform(X[:4]))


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


def test_one_pose_through_a_wide_layer():
    # a 520 x 520 float32 layer (over 1 MiB), one pose at a time and as a batch
    X, y = make_raw_poses(150, seed=4)
    pipe = make_paper_pipeline(hidden_layer_sizes=(520, 520), max_epochs=1, random_state=0)
    pipe.set_params(normalize__on_invalid="nan").fit(X, y)
    fast = compile_pipeline(pipe)
    expected = pipe.predict_proba(X[:6])
    one_by_one = np.vstack([fast.predict_proba(X[i]) for i in range(6)])
    np.testing.assert_allclose(one_by_one, expected, atol=1e-5)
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


def _table(X, layout="coco18", seed=0):
    """X as a reader's table: metadata columns in front, keypoint columns by name."""
    rng = np.random.RandomState(seed)
    frame = pd.DataFrame(X, columns=keypoint_columns(layout, confidence=True))
    meta = pd.DataFrame(
        {
            "video": "video_0001",
            "frame": np.arange(len(X)),
            "person": rng.randint(0, 3, len(X)),
            "xtl": 1.0,
            "ytl": 2.0,
            "xbr": 3.0,
            "ybr": 4.0,
        }
    )
    return pd.concat([meta, frame], axis=1)


def test_dataframes_one_rule_in_every_backend():
    X, y = make_raw_poses(150, seed=7)
    table = _table(X)
    pipe = fit_pipeline(table, y)
    fast = compile_pipeline(pipe)
    # fitted on the keypoint columns only: the metadata is not a feature
    assert pipe.n_features_in_ == 54 and "video" not in pipe.feature_names_in_
    expected = fit_pipeline(X, y).predict_proba(X)
    np.testing.assert_allclose(pipe.predict_proba(table), expected, atol=1e-12)
    # any order, extra columns (metadata, another layout's keypoints): same answer
    other = table.assign(l_big_toe_x=1.0, l_big_toe_y=2.0, label="C")
    other = other[other.columns[::-1]]
    for backend in (pipe, fast):
        np.testing.assert_allclose(backend.predict_proba(other), expected, atol=1e-6)
        with pytest.raises(ValueError, match=r"columns \['speed'\] that are neither"):
            backend.predict(table.assign(speed=1.0))
        with pytest.raises(ValueError, match=r"lacks the fitted columns \['neck_c'\]"):
            backend.predict(table.drop(columns="neck_c"))


def test_arrays_into_a_pipeline_fitted_on_a_table_in_layout_order_or_not():
    X, y = make_raw_poses(150, seed=10)
    table = _table(X)
    pipe = fit_pipeline(table, y)  # the layout's columns, in layout order
    with warnings.catch_warnings():  # scikit-learn's, for an array given by position
        warnings.filterwarnings("error", "X does not have valid feature names")
        np.testing.assert_array_equal(pipe.predict_proba(X), pipe.predict_proba(table))
        reshaped = X.reshape(len(X), 18, 3)
        np.testing.assert_array_equal(pipe.predict_proba(reshaped), pipe.predict_proba(table))
    # fitted on the columns in another order, an array is taken in that order
    # (scikit-learn's rule, as the compiled predictor does) and warned about
    reversed_table = table[keypoint_columns("coco18", confidence=True)[::-1]]
    pipe = fit_pipeline(reversed_table, y)
    expected = compile_pipeline(pipe).predict_proba(reversed_table.to_numpy())
    with pytest.warns(UserWarning, match="X does not have valid feature names"):
        np.testing.assert_allclose(
            pipe.predict_proba(reversed_table.to_numpy()), expected, atol=1e-6
        )


def test_reader_table_into_a_pipeline_fitted_on_arrays():
    X, y = make_raw_poses(150, seed=8)
    pipe = fit_pipeline(X, y)
    fast = compile_pipeline(pipe)
    expected = pipe.predict_proba(X)
    table = _table(X)
    # MMPose / ultralytics spelling of the COCO names and of the confidences
    spelled = {"l": "left", "r": "right", "c": "score"}
    renamed = table.rename(
        columns=lambda c: "_".join(spelled.get(part, part) for part in c.split("_"))
    )
    assert "left_shoulder_score" in renamed
    for backend in (pipe, fast):
        np.testing.assert_allclose(backend.predict_proba(table), expected, atol=1e-6)
        np.testing.assert_allclose(backend.predict_proba(renamed), expected, atol=1e-6)
    with pytest.raises(ValueError, match=r"look like layout 'coco17'.*convert_layout"):
        coco17 = keypoint_columns("coco17", confidence=True)
        pipe.predict(table[["video", *coco17]])


def test_one_pose_as_a_series():
    X, y = make_raw_poses(100, seed=9)
    pipe = fit_pipeline(X, y)
    fast = compile_pipeline(pipe)
    row = pd.Series(X[0], index=keypoint_columns("coco18", confidence=True))
    np.testing.assert_allclose(fast.predict_proba(row), fast.predict_proba(X[:1]))
    np.testing.assert_allclose(fast.predict_proba(pd.Series(X[0])), fast.predict_proba(X[:1]))
    table = _table(X)
    pipe_df = fit_pipeline(table, y)
    fast_df = compile_pipeline(pipe_df)
    np.testing.assert_allclose(
        fast_df.predict_proba(table.iloc[3]), pipe_df.predict_proba(table.iloc[3:4]), atol=1e-6
    )


def test_nan_probabilities_never_become_a_label():
    import dataclasses

    import torch

    from skcross.deploy._compiled import CompiledPipeline, paper_pipeline_parts

    X, y = make_raw_poses(80, seed=11)
    pipe = fit_pipeline(X, y)
    parts = paper_pipeline_parts(pipe)
    biases = list(parts.biases)
    biases[-1] = np.full_like(biases[-1], np.nan)
    broken = CompiledPipeline(dataclasses.replace(parts, biases=tuple(biases)))
    assert np.isnan(broken.predict_proba(X[:3])).all()
    with pytest.raises(ValueError, match=r"3 pose\(s\) have NaN probabilities"):
        broken.predict(X[:3])
    with pytest.raises(ValueError, match="NaN probabilities"):
        broken(X[0])  # the one-pose path too
    with torch.no_grad():
        pipe[-1].net_.module_.layers[0].weight[0, 0] = float("nan")
    with pytest.raises(ValueError, match="non-finite weights"):
        compile_pipeline(pipe)


def test_pipelines_without_an_impute_step():
    from sklearn.pipeline import Pipeline

    from skcross import PoseMLPClassifier, PoseNormalizer, StablePoseSelector

    from helpers import CASES, case_pose, fit_indicator_pipeline

    X, y = make_raw_poses(80, seed=12)
    plain = Pipeline(
        [
            ("select", StablePoseSelector()),
            ("normalize", PoseNormalizer(on_invalid="nan")),
            ("mlp", PoseMLPClassifier(hidden_layer_sizes=(8,), max_epochs=1, random_state=0)),
        ]
    )
    complete = case_pose(CASES[0], "coco18") + np.random.RandomState(0).uniform(0, 5, (15, 54))
    plain.fit(complete, y[:15])
    with pytest.raises(ValueError, match="missing_indicator=True"):
        compile_pipeline(plain)  # NaN would reach the network
    pipe = fit_indicator_pipeline(X, y)
    fast = compile_pipeline(pipe)
    assert "layers=[27, 16, 16, 3]" in repr(fast)
    np.testing.assert_allclose(fast.predict_proba(X), pipe.predict_proba(X), atol=1e-6)
    imputing = fit_pipeline(X, y)
    imputing[-1].missing_indicator = True  # claims indicators its first layer cannot read
    with pytest.raises(ValueError, match="reads 18 inputs; the compiled form feeds it 27"):
        compile_pipeline(imputing)


def test_importing_the_compiler_loads_no_torch():
    # the compiled predictor is for lean deployments; only compiling reads the torch module
    code = "from skcross import compile_pipeline, export_onnx, usable_mask"
    assert heavy_modules_after(code) == "[]"


def test_poses_without_confidences_into_a_model_fitted_with_them():
    # x, y only for a model fitted on x, y, c: an error that says what to add,
    # the same from the pipeline and the compiled predictor, array or table
    X, y = make_raw_poses(100, seed=12)
    table = _table(X)
    xy = X.reshape(len(X), 18, 3)[:, :, :2]
    for fitted_on in (X, table):
        pipe = fit_pipeline(fitted_on, y)
        for backend in (pipe, compile_pipeline(pipe)):
            for poses in (xy.reshape(len(X), -1), xy):
                with pytest.raises(ValueError, match=r"36 values each.*add a confidence"):
                    backend.predict(poses)
            xy_table = table.drop(columns=[c for c in table if c.endswith("_c")])
            with pytest.raises(ValueError, match=r"confidences; add a confidence per keypoint"):
                backend.predict(xy_table)
