"""What the width-dependent sklearn checks verify, on pose-shaped data.

tests/test_common.py lists some checks as expected failures for the three pose
transformers because those checks fit on 1, 2, 3 or 5 arbitrary columns. The
properties behind them are tested here, for each of the three, with inputs a
pose layout accepts: raw COCO-18 poses for the selector, its 9 stable
keypoints for the normalizer, normalized poses (NaN where missing) for the
Fang features. So are the input checks the width-dependent ones also make:
1-D input raises, object and integer dtypes are read as floats, and fitting
on one sample works.
"""

import copy
import pickle
import warnings

import joblib
import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.utils._testing import create_memmap_backed_data

from skcross import (
    FangFeatures,
    InvalidPoseWarning,
    PoseNormalizer,
    StablePoseSelector,
    keypoint_columns,
)


def _poses(n=40, seed=0, conf=True):
    rng = np.random.RandomState(seed)
    cube = rng.uniform(0, 400, size=(n, 18, 3))
    cube[..., 2] = rng.uniform(0.2, 1.0, size=(n, 18)) if conf else 1.0
    return cube.reshape(n, -1)


def _stable(n=40, seed=0):
    return StablePoseSelector().fit_transform(_poses(n, seed))


def _normalized(n=40, seed=0):
    # min_confidence 0.3 leaves some keypoints missing: NaN reaches the features
    # (and some poses lose their neck: all-NaN rows, which Fang takes as well)
    stable = StablePoseSelector(min_confidence=0.3).fit_transform(_poses(n, seed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InvalidPoseWarning)
        return PoseNormalizer(on_invalid="nan").fit_transform(stable)


CASES = [
    pytest.param((StablePoseSelector(min_confidence=0.3), _poses), id="selector"),
    pytest.param((PoseNormalizer(on_invalid="nan"), _stable), id="normalizer"),
    pytest.param((FangFeatures(), _normalized), id="fang"),
]


@pytest.fixture(params=CASES)
def case(request):
    estimator, make = request.param
    return clone(estimator), make


def test_fit_returns_self_and_leaves_params(case):
    est, make = case
    params = copy.deepcopy(est.get_params())
    assert est.fit(make()) is est
    assert est.get_params() == params
    assert est.n_features_in_ == make().shape[1]


def test_transform_leaves_state_unchanged(case):
    est, make = case
    est.fit(make())
    before = copy.deepcopy(est.__dict__)
    est.transform(make(seed=1))
    assert est.__dict__.keys() == before.keys()
    for key, value in before.items():
        np.testing.assert_equal(est.__dict__[key], value)


def test_idempotent_order_and_subset_invariant(case):
    est, make = case
    X, other = make(), make(seed=2)
    first = est.fit(X).transform(other)
    second = est.fit(X).fit(X).transform(other)
    np.testing.assert_array_equal(first, second)
    order = np.random.RandomState(0).permutation(len(other))
    np.testing.assert_array_equal(est.transform(other[order]), first[order])
    parts = [est.transform(other[i : i + 7]) for i in range(0, len(other), 7)]
    np.testing.assert_array_equal(np.concatenate(parts), first)
    np.testing.assert_array_equal(est.transform(other[:1]), first[:1])


@pytest.mark.parametrize("dump", ["pickle", "joblib"])
def test_pickle_round_trip(case, dump, tmp_path):
    est, make = case
    est.fit(make())
    if dump == "pickle":
        loaded = pickle.loads(pickle.dumps(est))
    else:
        joblib.dump(est, tmp_path / "est.joblib")
        loaded = joblib.load(tmp_path / "est.joblib")
    np.testing.assert_array_equal(loaded.transform(make(seed=3)), est.transform(make(seed=3)))


def test_readonly_float32_fortran_and_list_input(case):
    est, make = case
    X = make()
    expected = clone(est).fit(X).transform(X)
    for variant in (
        create_memmap_backed_data(X),
        np.asfortranarray(X),
        X.astype(np.float32),
        X.tolist(),
    ):
        out = clone(est).fit(variant).transform(variant)
        assert out.dtype == np.float64
        np.testing.assert_allclose(out, expected, rtol=1e-6, atol=1e-4)


class _ArrayLike:
    """An array-like that only converts (``__array__``): numpy functions such as
    ``np.ndim`` on it raise, as on scikit-learn's check_transformer_data_not_an_array."""

    def __init__(self, data):
        self.data = np.asarray(data)

    def __array__(self, dtype=None, copy=None):
        return self.data if dtype is None else self.data.astype(dtype)

    def __array_function__(self, func, types, args, kwargs):
        raise TypeError(f"do not call {func.__name__} on an array-like")


def test_array_like_input_is_converted_first(case):
    est, make = case
    X = make()
    expected = clone(est).fit(X).transform(X)
    out = clone(est).fit(_ArrayLike(X)).transform(_ArrayLike(X))
    np.testing.assert_array_equal(out, expected)


def test_dataframe_feature_names(case):
    est, make = case
    X = make()
    columns = (
        keypoint_columns("coco18", confidence=True)
        if isinstance(est, StablePoseSelector)
        else list(StablePoseSelector().fit(_poses(2)).get_feature_names_out())
    )
    df = pd.DataFrame(X, columns=columns)
    est.fit(df)
    np.testing.assert_array_equal(est.feature_names_in_, columns)
    if isinstance(est, StablePoseSelector):
        # fitted on the layout's columns in layout order, an array's order: the
        # array is named by them (skcross.pose._input), no warning
        with warnings.catch_warnings():
            warnings.filterwarnings("error", "X does not have valid feature names")
            np.testing.assert_array_equal(est.transform(X), est.transform(df))
    else:
        with pytest.warns(UserWarning, match="fitted with feature names"):
            est.transform(X)


def test_feature_count_mismatch(case):
    est, make = case
    X = make()
    est.fit(X)
    with pytest.raises(ValueError, match=f"expecting {X.shape[1]} features"):
        est.transform(np.hstack([X, X]))


def test_1d_input_raises(case):
    # a single pose passed flat is refused, not read as one column of many poses
    est, make = case
    X = make()
    with pytest.raises(ValueError, match="Expected 2D array, got 1D array"):
        clone(est).fit(X[0])
    est.fit(X)
    with pytest.raises(ValueError, match="Expected 2D array, got 1D array"):
        est.transform(X[0])


def test_object_dtype_input(case):
    est, make = case
    X = make()
    expected = clone(est).fit(X).transform(X)
    out = clone(est).fit(X.astype(object)).transform(X.astype(object))
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, expected)
    text = X.astype(object)
    text[3, 1] = "abc"
    with pytest.raises(ValueError, match="could not convert string to float: 'abc'"):
        clone(est).fit(text)
    with pytest.raises(ValueError, match="could not convert string to float: 'abc'"):
        clone(est).fit(X).transform(text)


def test_integer_input(case):
    # integer pixels (and 0 / 1 confidences) are read as the same numbers in float
    est, make = case
    X = np.rint(np.nan_to_num(make(), nan=0.0) * 10).astype(np.int64)
    out = clone(est).fit(X).transform(X)
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, clone(est).fit(X.astype(float)).transform(X.astype(float)))


def test_fit_on_one_sample(case):
    # fitting learns the input's width (and names), not statistics of the poses
    est, make = case
    one, other = make(n=1), make(seed=1)
    fitted = clone(est).fit(one)
    assert fitted.n_features_in_ == one.shape[1]
    many = clone(est).fit(make())
    np.testing.assert_array_equal(fitted.transform(other), many.transform(other))
    np.testing.assert_array_equal(fitted.transform(one), many.transform(one))


def test_pipeline_consistency():
    pipe = make_pipeline(StablePoseSelector(), PoseNormalizer(on_invalid="nan"))
    X = _poses()
    np.testing.assert_array_equal(pipe.fit_transform(X), pipe.fit(X).transform(X))
    assert list(pipe.get_feature_names_out())[:2] == ["neck_x", "neck_y"]
    pipe.steps.append(("fang", FangFeatures()))
    np.testing.assert_array_equal(pipe.fit_transform(X), pipe.fit(X).transform(X))
    assert list(pipe.get_feature_names_out())[:2] == ["dx_neck_r_shoulder", "dx_neck_l_shoulder"]
