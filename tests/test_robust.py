"""A model that knows which keypoints are missing: indicators, keypoint dropout,
the robust pipeline, and training that stops on a diverging loss."""

import pickle

import numpy as np
import onnxruntime as ort
import pandas as pd
import pytest
import torch
from sklearn.utils._param_validation import InvalidParameterError
from skorch.dataset import Dataset

from skcross import (
    PoseMLP,
    PoseMLPClassifier,
    available_models,
    compile_pipeline,
    default_param_grid,
    export_onnx,
    load_model,
    make_model,
    make_paper_pipeline,
    make_robust_pipeline,
    usable_mask,
)
from skcross.datasets import make_crossing_poses

pytestmark = pytest.mark.filterwarnings("ignore::skcross.InvalidPoseWarning")

TINY = {"hidden_layer_sizes": (16,), "max_epochs": 3, "random_state": 0}


def normalized_poses(n=240, seed=0, missing=0.15):
    """Learnable 18-column 'normalized poses' with NaN keypoints."""
    rng = np.random.RandomState(seed)
    X = rng.normal(size=(n, 18))
    y = np.where(X[:, 2] + X[:, 3] > 0, "C", "NC")
    hidden = rng.rand(n, 9) < missing
    X.reshape(n, 9, 2)[hidden] = np.nan
    return X, y


def training_batches(clf, X, y, *, training=True):
    """The batches skorch's public get_iterator gives the fitted net."""
    dataset = Dataset(X.astype(np.float32), np.zeros(len(X), dtype=np.int64))
    return torch.cat([xb for xb, _ in clf.net_.get_iterator(dataset, training=training)])


def test_indicator_module_zeroes_missing_keypoints_and_appends_one_flag_per_keypoint():
    module = PoseMLP(n_features=6, n_classes=2, hidden_layer_sizes=(4,), missing_indicator=True)
    assert module.layers[0].in_features == 9  # 6 coordinates + 3 keypoint flags
    # the second keypoint lacks only its x: it is missing as a whole
    X = torch.tensor([[1.0, 2.0, float("nan"), 4.0, float("nan"), float("nan")]])
    encoded = torch.tensor([[1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]])
    torch.testing.assert_close(module(X), module.layers(encoded))


def test_standardizing_module_reads_a_missing_keypoint_as_the_mean():
    mean, scale = (1.0, 2.0, 3.0, 4.0), (2.0, 0.5, 1.0, 4.0)
    module = PoseMLP(
        n_features=4, n_classes=2, hidden_layer_sizes=(4,), missing_indicator=True,
        input_mean=mean, input_scale=scale,
    )  # fmt: skip
    X = torch.tensor([[3.0, 1.0, float("nan"), 8.0]])
    encoded = torch.tensor([[1.0, -2.0, 0.0, 0.0, 0.0, 1.0]])  # (x - mean) / scale
    torch.testing.assert_close(module(X), module.layers(encoded))
    assert set(module.state_dict()) >= {"input_mean", "input_scale"}  # saved with the weights


def test_standardize_learns_the_training_columns_mean_and_spread_without_missing_values():
    X, y, _ = make_crossing_poses(300, estimator="openpose", random_state=0)
    pipe = make_robust_pipeline(hidden_layer_sizes=(8,), max_epochs=2, random_state=0).fit(X, y)
    features = pipe[:2].transform(X)
    module = pipe[-1].net_.module_
    np.testing.assert_allclose(module.input_mean.numpy(), np.nanmean(features, axis=0), rtol=1e-5)
    spread = np.nanstd(features, axis=0)
    assert (spread[:2] == 0).all()  # the neck, the centre, does not vary: its scale stays 1
    expected = np.where(spread > 0, spread, 1.0)
    np.testing.assert_allclose(module.input_scale.numpy(), expected, rtol=1e-5)
    # and the compiled predictor, which standardizes the same way, agrees
    batch = X[:50].copy()
    batch[0, 3] = np.nan  # a neck without its x
    np.testing.assert_allclose(
        compile_pipeline(pipe).predict_proba(batch), pipe.predict_proba(batch), atol=1e-6
    )


def test_missing_indicator_classifier_reads_nan_and_the_plain_one_still_refuses_it():
    X, y = normalized_poses()
    clf = PoseMLPClassifier(missing_indicator=True, **TINY).fit(X, y)
    assert clf.net_.module_.layers[0].in_features == 27
    proba = clf.predict_proba(np.full((2, 18), np.nan))
    assert np.isfinite(proba).all()
    assert clf.score(X, y) > 0.7
    with pytest.raises(ValueError, match="NaN"):
        PoseMLPClassifier(**TINY).fit(X, y)
    with pytest.raises(ValueError, match="infinity|inf"):
        clf.predict(np.where(np.isnan(X), np.inf, X)[:3])


def test_keypoint_dropout_hides_training_keypoints_only_and_at_its_rate():
    X, y = normalized_poses(missing=0.0)
    clf = PoseMLPClassifier(missing_indicator=True, keypoint_dropout=0.3, **TINY).fit(X, y)
    hidden = torch.isnan(training_batches(clf, X, y)).view(-1, 9, 2)
    assert torch.equal(hidden[..., 0], hidden[..., 1])  # whole keypoints, x and y together
    assert 0.25 < hidden[..., 0].float().mean().item() < 0.35
    assert not torch.isnan(training_batches(clf, X, y, training=False)).any()
    # drawn anew for each batch draw (each epoch), not one fixed mask
    again = torch.isnan(training_batches(clf, X, y)).view(-1, 9, 2)
    assert not torch.equal(hidden, again)


def test_occlusion_dropout_hides_the_body_from_the_feet_up():
    X, y = normalized_poses(n=2000, missing=0.0)
    clf = PoseMLPClassifier(missing_indicator=True, occlusion_dropout=0.5, **TINY)
    clf.set_params(max_epochs=1).fit(X, y)
    hidden = torch.isnan(training_batches(clf, X, y)).view(-1, 9, 2)[..., 0].numpy()
    hips, knees, ankles = hidden[:, 3:5], hidden[:, 5:7], hidden[:, 7:9]
    assert not hidden[:, :3].any()  # never the neck or the shoulders
    assert (ankles >= knees).all() and (knees >= hips).all()  # bottom-up, per leg
    assert 0.4 < ankles.any(axis=1).mean() < 0.6
    one_leg = ankles.sum(axis=1) == 1
    assert 0.1 < one_leg.mean() < 0.25  # a third of the occluders hide one leg


def test_dropout_is_seeded_and_leaves_the_global_torch_rng_alone():
    X, y = normalized_poses()
    params = dict(missing_indicator=True, keypoint_dropout=0.2, occlusion_dropout=0.2, **TINY)
    state = torch.random.get_rng_state()
    first = PoseMLPClassifier(**params).fit(X, y).predict_proba(X)
    assert torch.equal(state, torch.random.get_rng_state())
    np.testing.assert_array_equal(first, PoseMLPClassifier(**params).fit(X, y).predict_proba(X))
    params.update(random_state=1)
    assert not np.array_equal(first, PoseMLPClassifier(**params).fit(X, y).predict_proba(X))
    # and the dropout changes the fit: without it, other weights
    plain = PoseMLPClassifier(missing_indicator=True, **TINY).fit(X, y).predict_proba(X)
    assert not np.array_equal(first, plain)


@pytest.mark.parametrize(
    "params, n_features, error, message",
    [
        ({"keypoint_dropout": 1.0}, 18, InvalidParameterError, "keypoint_dropout"),
        ({"occlusion_dropout": -0.1}, 18, InvalidParameterError, "occlusion_dropout"),
        ({"missing_indicator": "yes"}, 18, InvalidParameterError, "missing_indicator"),
        ({"keypoint_dropout": 0.1}, 18, ValueError, "set missing_indicator=True"),
        ({"missing_indicator": True}, 17, ValueError, "odd number of features"),
        (
            {"missing_indicator": True, "occlusion_dropout": 0.1},
            20,
            ValueError,
            "the 18 columns of StablePoseSelector",
        ),
    ],
)
def test_invalid_missing_value_parameters_are_named(params, n_features, error, message):
    X = np.random.RandomState(0).normal(size=(20, n_features))
    with pytest.raises(error, match=message):
        PoseMLPClassifier(**TINY, **params).fit(X, ["C", "NC"] * 10)


def test_a_diverging_loss_stops_fit_with_a_clear_error():
    X, y = normalized_poses(missing=0.0)
    with pytest.raises(ValueError, match=r"Training diverged: the train loss is nan at epoch"):
        PoseMLPClassifier(lr=1e6, validation_fraction=0, **TINY).fit(1e3 * X, y)


def test_nan_probabilities_never_become_the_first_class():
    X, y = normalized_poses(missing=0.0)
    clf = PoseMLPClassifier(**TINY).fit(X, y)
    with torch.no_grad():
        clf.net_.module_.layers[0].weight[0, 0] = float("nan")
    with pytest.raises(ValueError, match=r"\d+ pose\(s\) have NaN probabilities, at row\(s\) 0"):
        clf.predict(X[:4])


def test_robust_pipeline_steps_defaults_and_parameter_routing():
    pipe = make_robust_pipeline("coco17", min_confidence=0.3, keypoint_dropout=0.3, max_epochs=7)
    assert list(pipe.named_steps) == ["select", "normalize", "mlp"]
    params = pipe.get_params()
    assert (params["select__layout"], params["select__min_confidence"]) == ("coco17", 0.3)
    assert (params["normalize__scale"], params["normalize__center"]) == ("body", "neck_or_hips")
    assert params["normalize__on_invalid"] == "nan"
    assert params["mlp__missing_indicator"] is True
    assert (params["mlp__keypoint_dropout"], params["mlp__max_epochs"]) == (0.3, 7)
    assert (params["mlp__occlusion_dropout"], params["mlp__dropout"]) == (0.1, 0.2)
    assert params["mlp__standardize"] and params["mlp__hidden_layer_sizes"] == (256, 256)
    # the paper pipeline stays the paper's
    paper = make_paper_pipeline().get_params()
    assert paper["normalize__scale"] == "yrange" and paper["mlp__missing_indicator"] is False
    assert "robust" in available_models() and default_param_grid("robust") == {}
    assert make_model("robust", max_epochs=2).get_params()["mlp__max_epochs"] == 2


def test_robust_pipeline_answers_a_batch_with_bad_detections_and_deploys_the_same():
    X, y, _ = make_crossing_poses(300, estimator="openpose", random_state=0)
    pipe = make_robust_pipeline(hidden_layer_sizes=(16, 16), max_epochs=3, random_state=0)
    pipe.fit(X, y)
    batch = X[:20].copy()
    batch[3] = np.nan  # nothing detected
    batch[5, 1::3] = 50.0  # flat: every keypoint at one height
    labels = pipe.predict(batch)
    assert len(labels) == 20 and set(labels) <= {"C", "NC", "LONG"}
    usable = usable_mask(pipe, batch)
    assert not usable[3] and not usable[5] and usable[np.r_[0:3, 6:20]].all()
    fast = compile_pipeline(pipe)
    np.testing.assert_allclose(fast.predict_proba(batch), pipe.predict_proba(batch), atol=1e-6)
    np.testing.assert_array_equal(fast.usable_mask(batch), usable)
    session = ort.InferenceSession(export_onnx(pipe).SerializeToString())
    onnx_labels, onnx_proba = session.run(
        ["label", "probabilities"], {"poses": batch.astype(np.float32)}
    )
    np.testing.assert_allclose(onnx_proba, pipe.predict_proba(batch), atol=1e-6)
    np.testing.assert_array_equal(onnx_labels, labels)


def test_a_robust_model_file_round_trips(tmp_path):
    from skcross import load_model, save_model

    X, y, _ = make_crossing_poses(150, estimator="openpose", random_state=1)
    pipe = make_robust_pipeline(hidden_layer_sizes=(8,), max_epochs=2, random_state=0).fit(X, y)
    path = save_model(pipe, tmp_path / "robust.skcross")
    loaded = load_model(path, kind="pipeline")
    assert loaded[-1].net_.module_.missing_indicator
    np.testing.assert_array_equal(loaded.predict_proba(X), pipe.predict_proba(X))


def test_a_model_pickled_before_the_new_parameters_loads_with_their_defaults():
    X, y = normalized_poses(missing=0.0)
    clf = PoseMLPClassifier(**TINY).fit(X, y)
    state = clf.__getstate__()
    for name in ("missing_indicator", "standardize", "keypoint_dropout", "occlusion_dropout"):
        del state[name]  # as an older skcross wrote it
    del clf.net_.module_.__dict__["standardize"]  # its torch module had no such attribute
    old = pickle.loads(pickle.dumps(PoseMLPClassifier.__new__(PoseMLPClassifier)))
    old.__setstate__(pickle.loads(pickle.dumps(state)))
    assert (old.missing_indicator, old.keypoint_dropout, old.occlusion_dropout) == (False, 0, 0)
    assert old.standardize is False and old.net_.module_.standardize is False
    np.testing.assert_array_equal(old.predict(X), clf.predict(X))


def test_the_builtin_model_compiles_and_exports_within_1e_6():
    # a real-sized standardizing net (the built-in one): tiny test nets hide rounding
    model = load_model(kind="pipeline")
    bunch = make_crossing_poses(300, estimator="mixed", as_frame=True, random_state=5)
    poses = bunch.data
    expected = model.predict_proba(poses)
    np.testing.assert_allclose(compile_pipeline(model).predict_proba(poses), expected, atol=1e-6)
    session = ort.InferenceSession(export_onnx(model).SerializeToString())
    rows = poses[list(model.feature_names_in_)].to_numpy(np.float32)
    _, proba, _ = session.run(None, {"poses": rows})
    same = pd.DataFrame(rows.astype(np.float64), columns=model.feature_names_in_)
    np.testing.assert_allclose(proba, model.predict_proba(same), atol=1e-6)
