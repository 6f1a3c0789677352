"""validate_fitted_input: the fast path accepts and rejects what validate_data does."""

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.validation import validate_data

from skcross import PoseMLPClassifier, PoseNormalizer, StablePoseSelector
from skcross.pose._validation import validate_fitted_input


def _fitted():
    rng = np.random.RandomState(0)
    X = rng.uniform(0, 100, (40, 36))
    selector = StablePoseSelector().fit(X)
    normalizer = PoseNormalizer().fit(selector.transform(X))
    return X, selector, normalizer


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("order", ["C", "F"])
def test_same_array_as_validate_data(dtype, order):
    X, selector, _ = _fitted()
    X = np.array(X, dtype=dtype, order=order)
    X[3, 5] = np.nan
    fast = validate_fitted_input(selector, X, dtype=np.float64, allow_nan=True)
    slow = validate_data(selector, X, reset=False, dtype=np.float64, ensure_all_finite="allow-nan")
    assert fast.dtype == np.float64
    np.testing.assert_array_equal(fast, slow)


# 1e300 does not fit float32: numpy warns on the cast, for sklearn too
@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
def test_rejects_what_validate_data_rejects():
    X, selector, normalizer = _fitted()
    bad = X.copy()
    bad[0, 0] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        validate_fitted_input(selector, bad, dtype=np.float64, allow_nan=True)
    with pytest.raises(ValueError, match="expecting 36 features"):
        validate_fitted_input(selector, X[:, :34], dtype=np.float64, allow_nan=True)
    with pytest.raises(ValueError, match="0 sample"):
        validate_fitted_input(selector, X[:0], dtype=np.float64, allow_nan=True)
    # a NaN where the estimator does not allow it
    clf = PoseMLPClassifier((4,), max_epochs=1, random_state=0).fit(X[:, :4], [0, 1] * 20)
    with_nan = X[:, :4].copy()
    with_nan[1, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        validate_fitted_input(clf, with_nan, dtype=np.float32, allow_nan=False)
    # float64 values beyond float32's range become inf: rejected like sklearn
    with pytest.raises(ValueError, match="infinity|too large"):
        clf.predict(np.full((1, 4), 1e300))


def test_other_inputs_take_the_validate_data_path():
    X, selector, _ = _fitted()
    listed = validate_fitted_input(selector, X.tolist(), dtype=np.float64, allow_nan=True)
    np.testing.assert_array_equal(listed, X)
    frame = pd.DataFrame(X[:, :4], columns=list("abcd"))
    named = PoseNormalizer().fit(frame)
    with pytest.raises(ValueError, match="feature names"):
        validate_fitted_input(named, frame[list("dcba")], dtype=np.float64, allow_nan=True)
    # an array for an estimator fitted on names: sklearn's warning is kept
    with pytest.warns(UserWarning, match="valid feature names"):
        validate_fitted_input(named, X[:, :4], dtype=np.float64, allow_nan=True)


def test_check_numbers_names_source_column_and_rows():
    from skcross.pose._input import check_numbers

    table = pd.DataFrame(
        {"nose_x": [1.0, 2.0, 3.0], "neck_x": ["1.5", "abc", None], "neck_y": ["x", "2", "y"]},
        index=[10, 11, 12],  # rows of the file, as a chunked reader gives them
    )
    check_numbers(table, ["nose_x"], "poses.csv")  # numeric columns pass
    with pytest.raises(ValueError, match=r"poses.csv: column 'neck_x' .* row\(s\) 11 .*'abc'"):
        check_numbers(table, ["nose_x", "neck_x"], "poses.csv")  # a missing value is fine
    with pytest.raises(ValueError, match=r"'neck_y' .* row\(s\) 10, 12 "):
        check_numbers(table, ["neck_y"], "poses.csv")
