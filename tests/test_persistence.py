"""Pickled skcross estimators carry the skcross version that wrote them."""

import pickle
import warnings

import joblib
import numpy as np
import pytest

import skcross._version
from skcross import (
    FangFeatures,
    InconsistentSkcrossVersionWarning,
    PoseMLPClassifier,
    PoseNormalizer,
    StablePoseSelector,
)

from helpers import make_toy_poses

ESTIMATORS = ["StablePoseSelector", "PoseNormalizer", "FangFeatures", "PoseMLPClassifier"]


@pytest.fixture(scope="module")
def fitted():
    """Each skcross estimator fitted on its own stage of the toy poses, with its input."""
    X, y = make_toy_poses(n_per_class=20)
    selector = StablePoseSelector().fit(X)
    selected = selector.transform(X)
    normalizer = PoseNormalizer().fit(selected)
    normalized = normalizer.transform(selected)
    mlp = PoseMLPClassifier((8,), max_epochs=2, random_state=0).fit(normalized, y)
    return {
        "StablePoseSelector": (selector, X),
        "PoseNormalizer": (normalizer, selected),
        "FangFeatures": (FangFeatures().fit(normalized), normalized),
        "PoseMLPClassifier": (mlp, normalized),
    }


def _output(estimator, X):
    method = estimator.predict_proba if hasattr(estimator, "predict_proba") else estimator.transform
    return np.asarray(method(X))


def _dumped_by(version, estimator, monkeypatch):
    with monkeypatch.context() as patch:
        patch.setattr(skcross._version, "__version__", version)
        return pickle.dumps(estimator)


@pytest.mark.parametrize("name", ESTIMATORS)
@pytest.mark.parametrize("dump", ["pickle", "joblib"])
def test_round_trip_keeps_state_without_warning(fitted, name, dump, tmp_path):
    estimator, X = fitted[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning fails the round trip
        if dump == "pickle":
            data = pickle.dumps(estimator)
            assert b"_skcross_version" in data
            loaded = pickle.loads(data)
        else:
            joblib.dump(estimator, tmp_path / "model.joblib")
            loaded = joblib.load(tmp_path / "model.joblib")
    assert type(loaded) is type(estimator)
    assert set(loaded.__dict__) == set(estimator.__dict__)  # the version is not an attribute
    np.testing.assert_array_equal(_output(loaded, X), _output(estimator, X))


@pytest.mark.parametrize("name", ESTIMATORS)
def test_pickle_from_another_version_warns_naming_both(fitted, name, monkeypatch):
    estimator, X = fitted[name]
    data = _dumped_by("0.0.1-old", estimator, monkeypatch)
    current = skcross._version.__version__
    with pytest.warns(InconsistentSkcrossVersionWarning) as record:
        loaded = pickle.loads(data)
    (warning,) = record
    message = str(warning.message)
    assert f"{name} saved by skcross 0.0.1-old under skcross {current}" in message
    assert warning.message.original_version == "0.0.1-old"
    assert warning.message.current_version == current
    assert warning.message.estimator_name == name
    np.testing.assert_array_equal(_output(loaded, X), _output(estimator, X))


def test_state_without_a_recorded_version_warns(fitted):
    estimator, _ = fitted["PoseNormalizer"]
    state = estimator.__getstate__()
    del state["_skcross_version"]
    restored = PoseNormalizer.__new__(PoseNormalizer)
    with pytest.warns(InconsistentSkcrossVersionWarning, match="saved by skcross unrecorded"):
        restored.__setstate__(state)


def test_a_selector_stored_without_its_resolved_layout_resolves_it_on_load(fitted):
    selector, X = fitted["StablePoseSelector"]
    state = selector.__getstate__()
    assert "layout_columns_" not in state  # stored as before the attribute existed
    restored = StablePoseSelector.__new__(StablePoseSelector)
    restored.__setstate__(state)
    assert restored.layout_columns_ is selector.layout_columns_
    np.testing.assert_array_equal(restored.transform(X), selector.transform(X))
    unfitted = pickle.loads(pickle.dumps(StablePoseSelector()))
    assert not hasattr(unfitted, "layout_columns_")


def test_the_warning_pickles_for_worker_processes():
    warning = InconsistentSkcrossVersionWarning(
        estimator_name="FangFeatures", current_version="2", original_version="1"
    )
    assert str(pickle.loads(pickle.dumps(warning))) == str(warning)
