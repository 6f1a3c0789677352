"""Model files (save_model / load_model), training with a held-out score, the built-in model."""

import json
import warnings
import zipfile

import numpy as np
import pandas as pd
import pytest
import torch
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.pipeline import make_pipeline

import skcross
from skcross import (
    InconsistentSkcrossVersionWarning,
    load_model,
    make_logreg_baseline,
    read_model_metadata,
    save_model,
)
from skcross.datasets import make_crossing_poses
from skcross.models import (
    BUILTIN_MODEL,
    BUILTIN_RECIPE,
    _builtin,
    build_builtin_model,
    make_trainable_model,
    train_model,
)
from skcross.models.build_builtin import main as build_builtin_main
from skcross.pose._layouts import layout_columns

TINY_MLP = {"hidden_layer_sizes": (16,), "max_epochs": 3}


@pytest.fixture(scope="module")
def poses():
    return make_crossing_poses(240, random_state=0)


@pytest.fixture(scope="module")
def frame():
    return make_crossing_poses(240, random_state=0, as_frame=True)


def _rewrite_metadata(path, **changes):
    """Rewrite a model file with some metadata entries changed."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    metadata = json.loads(members["metadata.json"])
    metadata.update(changes)
    members["metadata.json"] = json.dumps(metadata).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


@pytest.mark.parametrize(
    "name, params",
    [("paper", TINY_MLP), ("svm", {"C": 10.0}), ("logreg", {"C": 0.1})],
)
def test_round_trip_gives_identical_probabilities(poses, tmp_path, name, params):
    X, y, groups = poses
    model = make_trainable_model(name, params=params).fit(X, y)
    path = save_model(model, tmp_path / f"{name}.skcross")
    loaded = load_model(path, kind="pipeline")
    assert type(loaded) is type(model)
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    assert loaded.classes_.tolist() == model.classes_.tolist()


def test_the_file_holds_no_pickle_and_the_mlp_as_float32_arrays(poses, tmp_path):
    X, y, _ = poses
    model = make_trainable_model("paper", params=TINY_MLP).fit(X, y)
    path = save_model(model, tmp_path / "paper.skcross")
    with zipfile.ZipFile(path) as archive:
        names = sorted(archive.namelist())
        # and the compiled predictor's members (tests/test_model_predictor.py)
        assert [n for n in names if not n.startswith("predictor")] == [
            "estimator.skops",
            "metadata.json",
        ]
        inner = zipfile.ZipFile(archive.open("estimator.skops"))
        assert not any(name.endswith((".pkl", ".pickle")) for name in inner.namelist())
    # the loaded MLP's torch module is rebuilt from float32 weights, and refits
    mlp = load_model(path, kind="pipeline").named_steps["mlp"]
    weights = [p.detach().numpy() for p in mlp.net_.module_.parameters()]
    assert all(w.dtype == np.float32 for w in weights)
    assert sum(w.size for w in weights) == 18 * 16 + 16 + 16 * 3 + 3


def test_saving_leaves_the_model_untouched(poses, tmp_path):
    X, y, _ = poses
    model = make_trainable_model("paper", params=TINY_MLP).fit(X, y)
    net = model.named_steps["mlp"].net_
    before = model.predict_proba(X)
    save_model(model, tmp_path / "m.skcross")
    assert model.named_steps["mlp"].net_ is net
    np.testing.assert_array_equal(model.predict_proba(X), before)


def test_metadata_records_the_model_and_what_the_caller_adds(frame, tmp_path):
    model = make_logreg_baseline(layout="coco18").fit(frame.data, frame.target)
    path = save_model(model, tmp_path / "m.skcross", metadata={"note": np.float32(0.5)})
    meta = read_model_metadata(path)
    assert meta["format"] == "skcross-model" and meta["format_version"] == 1
    assert meta["skcross_version"] == skcross.__version__
    assert meta["layout"] == "coco18"
    assert meta["layout_keypoints"] == list(skcross.get_layout("coco18").keypoints)
    assert meta["classes"] == ["C", "LONG", "NC"]
    assert meta["n_features_in"] == 54
    assert meta["feature_names_in"] == list(frame.data.columns)
    assert meta["steps"] == ["select", "normalize", "impute", "scale", "logreg"]
    assert set(meta["versions"]) == {"scikit-learn", "skops", "torch", "numpy"}
    assert meta["note"] == 0.5
    assert load_model(path, return_metadata=True)[1] == meta


def test_train_model_scores_held_out_pedestrians_then_fits_everything(poses):
    X, y, groups = poses
    model, meta = train_model(
        make_trainable_model("logreg"), X, y, groups, description="test poses", recipe={"a": 1}
    )
    assert meta["data"] == {
        "description": "test poses",
        "n_poses": 240,
        "n_pedestrians": len(np.unique(groups)),
        "class_counts": {k: int((y == k).sum()) for k in ("C", "LONG", "NC")},
    }
    scores = meta["scores"]
    assert "by pedestrian" in scores["split"]
    assert 0 < scores["n_test"] < 240 and scores["n_test_pedestrians"] >= 1
    assert 0 <= scores["balanced_accuracy"] <= 1
    assert meta["recipe"] == {"a": 1}
    # the returned model saw every pose: refitting on all of them changes nothing
    refit = make_trainable_model("logreg").fit(X, y)
    np.testing.assert_allclose(model.predict_proba(X), refit.predict_proba(X))


def test_train_model_needs_enough_pedestrians(poses):
    X, y, groups = poses
    few = np.where(groups == groups[0], 0, 1)
    with pytest.raises(ValueError, match="needs at least 5 pedestrians; the data has 2"):
        train_model(make_trainable_model("logreg"), X, y, few)
    with pytest.raises(ValueError, match=r"test_size must be in \(0, 0.5\]"):
        train_model(make_trainable_model("logreg"), X, y, groups, test_size=0.6)


def test_train_model_refuses_one_class_and_labels_outside_the_classes(poses):
    X, y, groups = poses
    only_c = y == "C"
    # a one-class model would score 1.000 and answer C for every pose
    for labels in (("C", "NC", "LONG"), None):
        with pytest.raises(ValueError, match=r"C: \d+"):
            train_model(
                make_trainable_model("logreg"), X[only_c], y[only_c], groups[only_c], labels=labels
            )
    with pytest.raises(ValueError, match=r"at least 2 distinct classes \(y holds C: \d+\)"):
        train_model(
            make_trainable_model("logreg"), X[only_c], y[only_c], groups[only_c], labels=None
        )
    walk = y.copy()
    walk[::7] = "WALK"
    with pytest.raises(ValueError, match=r"y holds labels \['WALK'\] outside labels="):
        train_model(make_trainable_model("logreg"), X, walk, groups)
    # labels=None takes y's classes, however they are spelled
    model, _ = train_model(make_trainable_model("logreg"), X, walk, groups, labels=None)
    assert list(model.classes_) == ["C", "LONG", "NC", "WALK"]
    # a missing label is named by its rows, as compare_models names it
    blank = y.astype(object)
    blank[[2, 5]] = None
    missing = r"y has 2 missing value\(s\) \(NaN/None\) at row\(s\) 2, 5"
    for labels in (("C", "NC", "LONG"), None):
        with pytest.raises(ValueError, match=missing):
            train_model(make_trainable_model("logreg"), X, blank, groups, labels=labels)
    with pytest.raises(ValueError, match=r"names \['C'\] twice"):
        train_model(make_trainable_model("logreg"), X, y, groups, labels=("C", "NC", "C"))


def test_the_trained_svm_is_make_svm_baseline_with_probabilities(poses):
    X, y, _ = poses
    trained = make_trainable_model("svm", params={"C": 10.0})
    assert trained.get_params()["svm__estimator__C"] == 10.0
    built = skcross.make_svm_baseline(C=10.0, probability=True, random_state=0)
    assert repr(built.named_steps["svm"]) == repr(trained.named_steps["svm"])
    assert not hasattr(skcross.make_svm_baseline(), "predict_proba")
    proba = built.fit(X, y).predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


@pytest.mark.parametrize("alias, name", [("paper", "mlp"), ("mlp", "mlp")])
def test_make_trainable_model_and_make_model_take_every_name(alias, name):
    assert name in skcross.available_models()
    built = make_trainable_model(alias, params=TINY_MLP)
    assert list(built.named_steps) == list(skcross.make_model(alias).named_steps)
    assert skcross.default_param_grid(alias) == skcross.default_param_grid(name)


def test_a_pickle_is_refused_without_running_it(tmp_path):
    import pickle

    marker = tmp_path / "ran"

    class RunsCode:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    path = tmp_path / "model.joblib"
    path.write_bytes(pickle.dumps(RunsCode()))
    with pytest.raises(ValueError, match="is a pickle/joblib file.*skcross train or skcross.save"):
        load_model(path)
    assert not marker.exists()


@pytest.mark.parametrize("compress", [3, ("gzip", 3), ("bz2", 9), ("xz", 3), ("lzma", 3)])
def test_a_compressed_joblib_file_is_refused_as_a_pickle_without_running_it(tmp_path, compress):
    import joblib

    marker = tmp_path / "ran"

    class RunsCode:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    path = tmp_path / "model.joblib"
    # an array first: bz2 gives no byte before a whole block (900 kB) is read
    payload = [np.random.RandomState(0).random_sample(2**17), RunsCode()]
    joblib.dump(payload, path, compress=compress)
    with pytest.raises(ValueError, match="is a pickle/joblib file.*skcross train or skcross.save"):
        load_model(path)
    assert not marker.exists()
    # the same compression of something else is just not a model file
    other = tmp_path / "other.bin"
    other.write_bytes(path.read_bytes()[:2] + b"not a compressed stream")
    with pytest.raises(ValueError, match=r"not a skcross model file \(not a ZIP archive\)"):
        load_model(other)


def test_loading_a_file_from_another_version_warns(poses, tmp_path):
    X, y, _ = poses
    path = save_model(make_logreg_baseline().fit(X, y), tmp_path / "old.skcross")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_model(path)  # this version: no warning
    _rewrite_metadata(path, skcross_version="0.0.1")
    with pytest.warns(
        InconsistentSkcrossVersionWarning, match="saved by skcross 0.0.1 under skcross"
    ):
        load_model(path)


def test_a_newer_format_is_refused(poses, tmp_path):
    X, y, _ = poses
    path = save_model(make_logreg_baseline().fit(X, y), tmp_path / "new.skcross")
    _rewrite_metadata(path, format_version=2)
    with pytest.raises(ValueError, match="format version 2; this skcross .* reads up to 1"):
        load_model(path)


def test_predicting_poses_of_another_layout_fails(frame, tmp_path):
    model = make_logreg_baseline(layout="coco18").fit(frame.data, frame.target)
    loaded = load_model(save_model(model, tmp_path / "coco18.skcross"))
    # keypoints are read by name, so a BODY_25 table (a superset of COCO-18's
    # names) is fine; COCO-17 has no neck: the error names the layout and the fix
    coco17 = make_crossing_poses(30, random_state=1, layout="coco17", as_frame=True).data
    with pytest.raises(ValueError, match=r"coco17.*convert_layout"):
        loaded.predict(coco17)
    body25 = make_crossing_poses(30, random_state=1, layout="body25", as_frame=True).data
    assert len(loaded.predict(body25)) == 30


def test_a_file_whose_metadata_names_another_layout_is_refused(poses, tmp_path):
    X, y, _ = poses
    path = save_model(make_logreg_baseline().fit(X, y), tmp_path / "m.skcross")
    _rewrite_metadata(path, layout="body25")
    with pytest.raises(ValueError, match="metadata says layout 'body25' but its model reads"):
        load_model(path)


class Shift(TransformerMixin, BaseEstimator):
    """A user's own transformer: not trusted by default."""

    def fit(self, X, y=None):
        self.n_features_in_ = np.shape(X)[1]
        return self

    def transform(self, X):
        return np.asarray(X) + 1.0


def test_unknown_types_are_refused_unless_trusted(poses, tmp_path):
    X, y, _ = poses
    model = make_pipeline(Shift(), make_logreg_baseline()).fit(X, y)
    path = save_model(model, tmp_path / "custom.skcross")
    with pytest.raises(ValueError, match=r"holds types skcross does not trust: \[.*Shift'\]"):
        load_model(path)
    trusted = [f"{Shift.__module__}.Shift"]
    loaded = load_model(path, trusted=trusted)
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))


def test_not_a_model_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="model file not found"):
        load_model(tmp_path / "missing.skcross")
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    with pytest.raises(ValueError, match="not a skcross model file \\(not a ZIP archive\\)"):
        load_model(text)
    other = tmp_path / "other.zip"
    with zipfile.ZipFile(other, "w") as archive:
        archive.writestr("readme.txt", "hi")
    with pytest.raises(ValueError, match="lacks metadata.json"):
        read_model_metadata(other)


def test_bad_models_and_metadata_are_refused_and_nothing_is_written(poses, tmp_path):
    X, y, _ = poses
    path = tmp_path / "m.skcross"
    with pytest.raises(ValueError, match="needs a fitted estimator"):
        save_model(make_logreg_baseline(), path)
    fitted = make_logreg_baseline().fit(X, y)
    with pytest.raises(ValueError, match="must be JSON-serializable"):
        save_model(fitted, path, metadata={"when": object()})
    with pytest.raises(ValueError, match=r"metadata\['layout'\] = 'body25' contradicts"):
        save_model(fitted, path, metadata={"layout": "body25"})
    assert list(tmp_path.iterdir()) == []


def test_a_failed_save_keeps_the_previous_file(poses, tmp_path):
    X, y, _ = poses
    path = save_model(make_logreg_baseline().fit(X, y), tmp_path / "m.skcross")
    before = path.read_bytes()
    unstorable = make_logreg_baseline().fit(X, y)
    unstorable.named_steps["logreg"].extra_ = torch.zeros(2)  # skops stores no tensors
    with pytest.raises(ValueError, match="skops cannot store this model"):
        save_model(unstorable, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.skcross"]


def test_builtin_model_loads_with_its_metadata_and_predicts_above_chance():
    model, meta = load_model(return_metadata=True)
    assert meta == read_model_metadata()
    assert meta["skcross_version"] == skcross.__version__, (
        "the built-in model was written by another version: rebuild it with "
        "`python -m skcross.models.build_builtin`"
    )
    assert meta["recipe"] == BUILTIN_RECIPE
    assert meta["layout"] == BUILTIN_RECIPE["layout"] and meta["classes"] == ["C", "LONG", "NC"]
    # every other frame of the real train split's 323 pedestrians, and the synthetic set
    sources = meta["data"]["sources"]
    assert sources["real"]["n_poses"] == 21168 and sources["real"]["n_pedestrians"] == 323
    assert sources["synthetic"]["n_poses"] == 6535
    assert "MIT licence" in sources["real"]["description"]
    # once on the 6,702 poses of the 27 val videos: measured 0.761 per pose, 0.809
    # smoothed (chance 1/3), every class's recall 0.66 or more
    scores = meta["scores"]
    assert (scores["split"], scores["n_test"], scores["n_test_videos"]) == ("val", 6702, 27)
    assert scores["per_pose"]["balanced_accuracy"] > 0.76
    assert scores["smoothed"]["balanced_accuracy"] > 0.80
    assert min(scores["per_pose"]["recall"].values()) > 0.66
    assert meta["feature_names_in"] == skcross.keypoint_columns("coco17", confidence=True)
    poses = make_crossing_poses(600, random_state=123, as_frame=True, layout="coco17")
    y = poses.target.to_numpy()
    chance = max(np.mean(y == label) for label in ("C", "NC", "LONG"))
    assert np.mean(model.predict(poses.data) == y) > chance + 0.1
    # package data small enough to ship
    assert BUILTIN_MODEL.stat().st_size < 3_000_000


def test_model_files_keep_the_selectors_layout_and_loading_resolves_it(poses, tmp_path):
    X, y, _ = poses
    model = make_logreg_baseline().fit(X, y)
    path = save_model(model, tmp_path / "m.skcross")
    with zipfile.ZipFile(path) as archive:
        stored = zipfile.ZipFile(archive.open("estimator.skops")).read("schema.json")
    assert b"layout_columns_" not in stored  # a file as before the attribute
    # the built-in file was written before it: its selector resolves the layout on load
    for loaded in (load_model(path, kind="pipeline"), load_model(kind="pipeline")):
        selector = loaded.named_steps["select"]
        assert selector.layout_columns_ is layout_columns(selector.layout)


def test_the_builtin_model_takes_arrays_in_layout_order_without_a_warning():
    model = load_model()  # fitted on a table
    poses = make_crossing_poses(60, random_state=1, as_frame=True, layout="coco17").data
    array = poses[skcross.keypoint_columns("coco17", confidence=True)].to_numpy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", skcross.InvalidPoseWarning)
        expected = model.predict_proba(poses)
        warnings.simplefilter("error", UserWarning)  # feature names, among others
        np.testing.assert_array_equal(model.predict_proba(array), expected)


TINY_RECIPE = dict(
    BUILTIN_RECIPE,
    params={**BUILTIN_RECIPE["params"], "hidden_layer_sizes": [8], "max_epochs": 2},
)


def test_the_builtin_recipe_reproduces(jaad_alphapose_path):
    first, meta = build_builtin_model(TINY_RECIPE, data=jaad_alphapose_path)
    second, again = build_builtin_model(TINY_RECIPE, data=jaad_alphapose_path.parent)
    table = pd.read_parquet(jaad_alphapose_path)
    X = _builtin.keypoints_in_layout(table, BUILTIN_RECIPE["layout"])
    np.testing.assert_array_equal(first.predict_proba(X), second.predict_proba(X))
    assert meta == again and meta["recipe"] == TINY_RECIPE
    # trained on the train split's real poses (every other frame) and the synthetic set
    real = meta["data"]["sources"]["real"]
    train = table[(table["split"] == "train") & table["label_paper"].notna()]
    assert real["n_pedestrians"] == train["ped_id"].nunique()
    assert 0 < real["n_poses"] <= len(train)
    assert "MIT licence" in real["description"] and "JAAD" in real["description"]
    assert "load_synthetic" in meta["data"]["sources"]["synthetic"]["description"]
    # scored once on the val videos, per pose and smoothed, with every class's recall
    scores = meta["scores"]
    val = table[table["split"] == "val"]
    assert scores["split"] == "val" and scores["n_test"] == val["label_paper"].notna().sum()
    for part in ("per_pose", "smoothed"):
        assert set(scores[part]["recall"]) == {"C", "NC", "LONG"}
        assert 0.0 <= scores[part]["balanced_accuracy"] <= 1.0


def test_the_builtin_recipe_can_train_on_real_poses_alone(jaad_alphapose_path):
    recipe = dict(TINY_RECIPE, synthetic_share=0.0)
    _, meta = build_builtin_model(recipe, data=jaad_alphapose_path)
    assert set(meta["data"]["sources"]) == {"real"}
    assert "load_synthetic" not in meta["data"]["description"]


def test_the_builtin_recipe_says_where_the_real_poses_are_missing(tmp_path):
    with pytest.raises(FileNotFoundError, match="build_builtin --data PATH"):
        build_builtin_model(TINY_RECIPE, data=tmp_path)


def test_the_real_and_synthetic_poses_weigh_by_their_share_and_class():
    y = np.array(["C"] * 6 + ["NC"] * 2 + ["C", "NC", "LONG", "LONG"])
    source = np.array(["real"] * 8 + ["synthetic"] * 4)
    weights = _builtin.source_weights(y, source, 0.25)
    assert weights.mean() == pytest.approx(1.0)
    real, synthetic = weights[source == "real"].sum(), weights[source == "synthetic"].sum()
    assert synthetic / (real + synthetic) == pytest.approx(0.25)
    # within a source, every class weighs alike
    assert weights[:6].sum() == pytest.approx(weights[6:8].sum())
    assert weights[8] == pytest.approx(weights[9]) == pytest.approx(weights[10:].sum())


def test_every_nth_frame_keeps_each_pedestrians_first_frame_and_every_step_after():
    table = pd.DataFrame({"ped_id": ["a"] * 5 + ["b"] * 3, "frame": [4, 0, 1, 2, 3, 9, 7, 8]})
    kept = _builtin.every_nth_frame(table, 2)
    assert kept.values.tolist() == [["a", 0], ["a", 2], ["a", 4], ["b", 7], ["b", 9]]
    assert _builtin.every_nth_frame(table, 1) is table


def test_the_build_script_writes_a_loadable_builtin(
    monkeypatch, tmp_path, capsys, jaad_alphapose_path
):
    monkeypatch.setattr(_builtin, "BUILTIN_RECIPE", TINY_RECIPE)
    out = tmp_path / "default.skcross"
    assert build_builtin_main(["--out", str(out), "--data", str(jaad_alphapose_path)]) == 0
    printed = capsys.readouterr().out
    assert "held-out (val" in printed and "smoothed: balanced accuracy" in printed
    model, meta = load_model(out, kind="pipeline", return_metadata=True)
    assert meta["recipe"] == TINY_RECIPE
    assert model.named_steps["mlp"].hidden_layer_sizes == [8]


def test_mlp_weights_that_do_not_fit_the_network_are_refused(poses, tmp_path):
    import skops.io as sio

    X, y, _ = poses
    path = save_model(make_trainable_model("paper", params=TINY_MLP).fit(X, y), tmp_path / "m")
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    stored = members["estimator.skops"]
    raw = sio.loads(stored, trusted=sio.get_untrusted_types(data=stored))
    weights = raw.named_steps["mlp"].net_  # stored as arrays, not yet a torch net
    weights.state["layers.0.weight"] = weights.state["layers.0.weight"][:, :5]
    members["estimator.skops"] = sio.dumps(raw)
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(ValueError, match="its MLP weights do not fit its network"):
        load_model(path, kind="pipeline")


def test_a_fitted_search_round_trips(poses, tmp_path):
    from sklearn.model_selection import GridSearchCV

    X, y, _ = poses
    search = GridSearchCV(
        make_trainable_model("paper", params=TINY_MLP), {"mlp__lr": [0.1, 0.2]}, cv=2
    ).fit(X, y)
    # its unfitted ``estimator`` holds an MLP without a net; skops does not trust
    # the scorer and splitter objects of a search by default
    extra = [
        "sklearn.metrics._scorer._PassthroughScorer",
        "sklearn.model_selection._split.StratifiedKFold",
    ]
    loaded = load_model(save_model(search, tmp_path / "search.skcross"), trusted=extra)
    np.testing.assert_array_equal(loaded.predict_proba(X), search.predict_proba(X))
