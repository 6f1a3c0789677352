"""The compiled predictor inside a model file: written by save_model, read with numpy
alone by ``load_model(kind="predictor")`` and ``skcross predict``, and what each path imports."""

import io
import json
import zipfile

import numpy as np
import pytest

from skcross import CompiledPipeline, load_model, make_logreg_baseline, save_model
from skcross.cli import main
from skcross.datasets import make_crossing_poses
from skcross.models import BUILTIN_MODEL, make_trainable_model
from skcross.models._files import _without_predictor, has_predictor

from helpers import heavy_modules_after

TINY_MLP = {"hidden_layer_sizes": (16,), "max_epochs": 3, "random_state": 0}
HEAVY = ("torch", "skorch", "skops", "sklearn", "scipy")


@pytest.fixture(scope="module")
def frame():
    return make_crossing_poses(240, random_state=0, as_frame=True)


@pytest.mark.parametrize("name", ["paper", "robust"])
def test_the_predictor_answers_as_the_pipeline(frame, tmp_path, name):
    model = make_trainable_model(name, params=TINY_MLP).fit(frame.data, frame.target)
    path = save_model(model, tmp_path / f"{name}.skcross")
    assert has_predictor(path)
    fast = load_model(path, kind="predictor")
    assert isinstance(fast, CompiledPipeline) and fast.layout_ == "coco18"
    assert fast.classes_.tolist() == model.classes_.tolist()
    assert fast.feature_names_in_.tolist() == list(model.feature_names_in_)
    X = frame.data.iloc[:60]
    np.testing.assert_allclose(fast.predict_proba(X), model.predict_proba(X), atol=1e-5)
    assert (fast.predict(X) == model.predict(X)).all()
    assert (fast.usable_mask(X) == (fast.usable_mask(X.to_numpy()))).all()


def test_the_predictor_members_are_json_and_npy_without_pickles(frame, tmp_path):
    model = make_trainable_model("robust", params=TINY_MLP).fit(frame.data, frame.target)
    path = save_model(model, tmp_path / "robust.skcross")
    with zipfile.ZipFile(path) as archive:
        description = json.loads(archive.read("predictor.json"))
        arrays = [n for n in archive.namelist() if n.startswith("predictor/")]
        assert arrays and all(n.endswith(".npy") for n in arrays)
        for name in arrays:  # plain numeric arrays: allow_pickle=False reads them
            values = np.load(io.BytesIO(archive.read(name)), allow_pickle=False)
            assert values.dtype.kind in "fi"
    assert description["format"] == "skcross-compiled-pipeline"
    assert description["classes"] == ["C", "LONG", "NC"]


def test_an_old_file_without_the_predictor_still_loads_both_ways(frame, tmp_path):
    model = make_trainable_model("paper", params=TINY_MLP).fit(frame.data, frame.target)
    old = _without_predictor(save_model(model, tmp_path / "new.skcross"), tmp_path / "old.skcross")
    assert not has_predictor(old)
    X = frame.data.iloc[:20]
    np.testing.assert_array_equal(load_model(old).predict_proba(X), model.predict_proba(X))
    fast = load_model(old, kind="predictor")  # through skops, then compiled
    np.testing.assert_allclose(fast.predict_proba(X), model.predict_proba(X), atol=1e-5)


def test_a_model_that_does_not_compile_has_no_predictor(frame, tmp_path):
    logreg = make_logreg_baseline().fit(frame.data, frame.target)
    path = save_model(logreg, tmp_path / "logreg.skcross")
    assert not has_predictor(path)
    with pytest.raises(ValueError, match="(?s)does not compile to a predictor.*kind='pipeline'"):
        load_model(path, kind="predictor")
    with pytest.raises(ValueError, match=r"kind must be one of \['auto', 'predictor', 'pipel"):
        load_model(path, kind="fast")
    # by default, a model without a predictor comes back as its pipeline
    assert type(load_model(path)) is type(logreg)


def test_load_model_gives_the_predictor_by_default_and_the_pipeline_on_request(frame, tmp_path):
    model = make_trainable_model("robust", params=TINY_MLP).fit(frame.data, frame.target)
    path = save_model(model, tmp_path / "robust.skcross")
    fast, meta = load_model(path, return_metadata=True)
    assert isinstance(fast, CompiledPipeline) and meta["classes"] == fast.classes_.tolist()
    assert fast.n_features_in_ == model.n_features_in_
    pipeline = load_model(path, kind="pipeline")
    assert type(pipeline) is type(model) and list(pipeline.named_steps) == list(model.named_steps)
    X, y = frame.data.iloc[:80], frame.target.iloc[:80]
    weights = np.linspace(0.5, 2.0, len(y))
    assert fast.score(X, y) == pytest.approx(model.score(X, y))
    assert fast.score(X, y, sample_weight=weights) == pytest.approx(
        model.score(X, y, sample_weight=weights)
    )
    with pytest.raises(ValueError, match=r"y must have one label per pose \(80,\)"):
        fast.score(X, y[:5])
    # a snapshot cannot be stored as a model: the pipeline can
    with pytest.raises(ValueError, match=r"save_model stores a fitted scikit-learn estimator"):
        save_model(fast, tmp_path / "fast.skcross")


def test_a_damaged_predictor_is_refused_naming_the_file(frame, tmp_path):
    model = make_trainable_model("paper", params=TINY_MLP).fit(frame.data, frame.target)
    path = save_model(model, tmp_path / "m.skcross")
    with zipfile.ZipFile(path) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    buffer = io.BytesIO()
    np.save(buffer, np.zeros((5, 3), dtype=np.float32))  # not the first layer's shape
    members["predictor/weight_0.npy"] = buffer.getvalue()
    damaged = tmp_path / "damaged.skcross"
    with zipfile.ZipFile(damaged, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(ValueError, match=r"damaged.skcross: its predictor cannot be read"):
        load_model(damaged, kind="predictor")
    with pytest.raises(ValueError, match=r"damaged.skcross: its predictor cannot be read"):
        load_model(damaged)  # the default reads the predictor too
    load_model(damaged, kind="pipeline")  # the pipeline is intact


def test_the_builtin_file_has_its_predictor_and_it_agrees():
    assert has_predictor(BUILTIN_MODEL)
    model, fast = load_model(kind="pipeline"), load_model()
    poses = make_crossing_poses(300, random_state=2, as_frame=True).data
    np.testing.assert_allclose(fast.predict_proba(poses), model.predict_proba(poses), atol=1e-6)


def test_what_each_path_imports(tmp_path):
    light = heavy_modules_after("import skcross; skcross.load_model()", modules=(*HEAVY, "pandas"))
    assert light == "[]"  # numpy alone
    full = heavy_modules_after("import skcross; skcross.load_model(kind='pipeline')", modules=HEAVY)
    assert full == str(sorted(HEAVY))
    sample = "tests/data/jaad_sample/openpose"
    out = tmp_path / "states.csv"
    predict = heavy_modules_after(
        "from skcross.cli import main\n"
        f"assert main(['predict', {sample!r}, '--out', {str(out)!r}, '--quiet']) == 0",
        modules=HEAVY,
    )
    assert predict == "[]"  # linking, the predictor and the CSV: numpy and pandas
    smooth = heavy_modules_after(
        "from skcross.cli import main\n"
        f"assert main(['predict', {sample!r}, '--out', {str(out)!r}, '--quiet', '--smooth',"
        " '--switch-probability', '0.01']) == 0",
        modules=HEAVY,
    )
    assert smooth == "[]"  # CrossingStateFilter's forward filter, without scikit-learn


def test_a_wrong_layout_is_refused_before_the_model_loads(tmp_path, capsys):
    not_a_model = tmp_path / "model.skcross"
    not_a_model.write_text("not a model file")  # loading it would fail
    args = ["predict", "tests/data/jaad_sample/openpose", "--layout", "coco18"]
    assert main([*args, "--out", str(tmp_path / "s.csv"), "--model", str(not_a_model)]) == 2
    err = capsys.readouterr().err
    assert "poses have 25 keypoints but layout 'coco18' has 18" in err
    assert "not a skcross model file" not in err
    missing = tmp_path / "missing.skcross"
    assert main([*args, "--out", str(tmp_path / "s.csv"), "--model", str(missing)]) == 2
    assert "missing.skcross: no such model file" in capsys.readouterr().err
