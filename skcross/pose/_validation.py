"""Input validation for fitted estimators, with a shortcut for plain arrays.

scikit-learn's ``validate_data`` costs tens of microseconds per call whatever
the input size (dataframe detection, dtype bookkeeping, tag lookups), which
dominates predicting one pose. A plain 2-D float ndarray of the fitted width,
fed to an estimator fitted without feature names, needs none of that; every
other input goes through ``validate_data`` unchanged.
"""

import numpy as np
from sklearn.utils.validation import validate_data

__all__ = ["format_rows", "validate_fitted_input"]


def format_rows(rows, limit=20):
    """``"3, 8, 12 and 5 more"``: the first ``limit`` row labels, for error messages."""
    rows = list(rows)
    more = len(rows) - limit
    return ", ".join(map(str, rows[:limit])) + (f" and {more} more" if more > 0 else "")


def validate_fitted_input(estimator, X, *, dtype, allow_nan):
    """``validate_data(estimator, X, reset=False, ...)``, fast for plain arrays.

    Parameters
    ----------
    estimator : fitted estimator
        Has ``n_features_in_``.
    X : object
        Input to validate.
    dtype : numpy dtype
        dtype of the returned array.
    allow_nan : bool
        Whether NaN is accepted (infinity never is).

    Returns
    -------
    X : ndarray of shape (n_samples, n_features_in_)
        Validated, of ``dtype``.
    """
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
    return validate_data(
        estimator,
        X,
        reset=False,
        dtype=dtype,
        ensure_all_finite="allow-nan" if allow_nan else True,
    )
