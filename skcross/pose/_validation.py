"""Input validation for fitted estimators, with a shortcut for plain arrays.

scikit-learn's ``validate_data`` costs tens of microseconds per call whatever
the input size (dataframe detection, dtype bookkeeping, tag lookups), which
dominates predicting one pose. A plain 2-D float ndarray of the fitted width,
fed to an estimator fitted without feature names, needs none of that; every
other input goes through ``validate_data`` unchanged.
"""

import numpy as np

__all__ = ["int64_values", "validate_fitted_input"]


def int64_values(values):
    """``(integers, bad)``: ``values`` as int64, and where they are not whole numbers
    that fit int64 (text, missing, a fraction, 1e20): the one rule of frame numbers
    in tables, readers and the track linker.

    Integers are taken as they are, never through float64, so frame
    ``2**53 + 1`` stays itself; ``bad`` entries hold 0 in ``integers``.

    Examples
    --------
    >>> from skcross.pose._validation import int64_values
    >>> ints, bad = int64_values([2**53 + 1, 7])
    >>> ints.tolist(), bad.tolist()
    ([9007199254740993, 7], [False, False])
    >>> int64_values([1.0, 1.5, 1e20, None, "x"])[1].tolist()
    [False, True, True, True, True]
    """
    import pandas as pd

    numbers = pd.to_numeric(pd.Series(values), errors="coerce")
    missing = numbers.isna().to_numpy()
    if numbers.dtype.kind in "iu" or (numbers.dtype.kind == "O" and not missing.any()):
        try:  # integer columns, and Python ints beyond int64 (an object column)
            as_int = [int(v) for v in numbers] if numbers.dtype.kind == "O" else numbers
            big = np.asarray([not -(2**63) <= int(v) < 2**63 for v in as_int], dtype=bool)
            if not big.any():
                return np.asarray(as_int, dtype=np.int64).reshape(-1), big
            return np.where(big, 0, np.asarray(as_int, dtype=object)).astype(np.int64), big
        except (TypeError, ValueError):
            pass
    floats = numbers.to_numpy(dtype=np.float64, na_value=np.nan)
    bad = ~(np.isfinite(floats) & (floats % 1 == 0) & (np.abs(floats) < 2.0**63))
    return np.where(bad, 0, floats).astype(np.int64), bad


def validate_fitted_input(estimator, X, *, dtype, allow_nan):
    """``validate_data(estimator, X, reset=False, ...)`` of a fitted ``estimator``, fast
    for plain arrays: ``X`` as an ``(n_samples, n_features_in_)`` array of ``dtype``;
    NaN is accepted with ``allow_nan``, infinity never."""
    if (
        type(X) is np.ndarray
        and X.ndim == 2
        and X.shape[0] > 0
        and X.dtype.kind == "f"
        and X.shape[1] == estimator.n_features_in_
        and not hasattr(estimator, "feature_names_in_")
    ):
        X_checked = X.astype(dtype, copy=False)
        if allow_nan:
            clean = not np.isinf(X_checked).any()
        else:
            clean = np.isfinite(X_checked).all()
        if clean:
            return X_checked
    # anything else, including bad values, gets scikit-learn's checks and errors
    # (imported here: readers and the compiled predictor use this module without it)
    from sklearn.utils.validation import validate_data

    return validate_data(
        estimator,
        X,
        reset=False,
        dtype=dtype,
        ensure_all_finite="allow-nan" if allow_nan else True,
    )
