"""scikit-learn's estimator checks over every public estimator.

The estimators are found, not listed: every class in the ``__all__`` of
skcross or of a public subpackage (found by walking the package) that is a
scikit-learn ``BaseEstimator`` is checked, so a new estimator or namespace
cannot be left out. ``CrossingStateFilter`` learns nothing and has no fit:
the checks that fit are expected failures for it.

The pose transformers read a fixed layout: ``StablePoseSelector`` needs
``2K`` or ``3K`` columns for its layout (36 or 54 for COCO-18),
``PoseNormalizer`` needs ``x, y`` pairs (an even width) and ``FangFeatures``
needs ``x, y`` pairs of at least two keypoints (an even width >= 4). Some of
scikit-learn's checks fit on 1, 2, 3, 5 or 10 arbitrary columns, which no pose
has, so those checks are listed below as expected failures, each with the
reason. The xfails are strict: a listed check that passes fails the run, so
the list cannot outlive the reason. What those checks verify (pickling,
idempotent fit, order and subset invariance, read-only input, DataFrames,
feature-count errors, 1-D input, object and integer dtypes, one-sample fits
...) is tested on pose-shaped data in ``test_estimator_contract.py``.
"""

import importlib
from functools import partial

import pytest
from sklearn.base import BaseEstimator
from sklearn.utils.estimator_checks import (
    check_param_validation,
    estimator_checks_generator,
    parametrize_with_checks,
)

from helpers.namespaces import public_namespaces

PUBLIC_NAMESPACES = public_namespaces()

FAST_PARAMS = {
    # small and fast: the defaults of PoseMLPClassifier are the paper's 768x768 net
    "PoseMLPClassifier": {"hidden_layer_sizes": (16, 16), "max_epochs": 20, "random_state": 0},
    # check_fit_idempotent transforms 2 columns, one keypoint, which spans no height:
    # no pose can be normalized; the default on_invalid="raise" would raise, "nan"
    # returns NaN rows (with an InvalidPoseWarning), which the check compares
    "PoseNormalizer": {"on_invalid": "nan"},
}

# checks that fit on an odd number of arbitrary columns (1, 3 or 5)
_ODD_WIDTH_CHECKS = [
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_estimators_dtypes",
    "check_estimators_pickle",
    "check_f_contiguous_array_estimator",
    "check_fit2d_predict1d",
    "check_fit_score_takes_y",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_pipeline_consistency",
    "check_transformer_data_not_an_array",
    "check_transformer_general",
    "check_transformer_preserve_dtypes",
]
# further checks that fit on 2, 4 or 10 arbitrary columns: even, but not
# 36 or 54, so they fit no keypoint layout
_OTHER_WIDTH_CHECKS = [
    "check_dtype_object",
    "check_estimators_fit_returns_self",
    "check_estimators_overwrite_params",
    "check_fit2d_1sample",
    "check_fit_check_is_fitted",
    "check_fit_idempotent",
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit",
    "check_readonly_memmap_input",
    # fits on 10 columns; it runs (rather than skipping itself) because
    # conftest.py sets SCIPY_ARRAY_API=1
    "check_array_api_input",
]
# the checks among those that fit on 2 columns: a single keypoint, which has
# no pairs or triangles to describe
_TWO_COLUMN_CHECKS = [
    "check_estimators_fit_returns_self",
    "check_estimators_overwrite_params",
    "check_fit_check_is_fitted",
    "check_fit_idempotent",
    "check_n_features_in",
    "check_readonly_memmap_input",
]

# the checks that fit: CrossingStateFilter learns nothing and has no fit
_FIT_CHECKS = [
    "check_array_api_input",
    "check_complex_data",
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_dtype_object",
    "check_estimator_sparse_array",
    "check_estimator_sparse_matrix",
    "check_estimator_sparse_tag",
    "check_estimators_dtypes",
    "check_estimators_empty_data_messages",
    "check_estimators_fit_returns_self",
    "check_estimators_nan_inf",
    "check_estimators_overwrite_params",
    "check_estimators_pickle",
    "check_f_contiguous_array_estimator",
    "check_fit1d",
    "check_fit2d_1feature",
    "check_fit2d_1sample",
    "check_fit2d_predict1d",
    "check_fit_check_is_fitted",
    "check_fit_idempotent",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_pipeline_consistency",
    "check_positive_only_tag_during_fit",
    "check_readonly_memmap_input",
]

# the checks that fit TrackStateClassifier on arbitrary arrays: it reads a pose table
# (track, frame, the per-pose p_C / p_NC / p_LONG and box columns), which no such array
# is: every check that fits, and the classifier checks (which fit too)
_TRACK_TABLE_CHECKS = [
    *_FIT_CHECKS,
    "check_class_weight_classifiers",
    "check_classifier_data_not_an_array",
    "check_classifiers_classes",
    "check_classifiers_one_label",
    "check_classifiers_regression_target",
    "check_classifiers_train",
    "check_fit_score_takes_y",
    "check_requires_y_none",
    "check_supervised_y_2d",
    "check_supervised_y_no_nan",
]

EXPECTED_FAILED_CHECKS = {
    "CrossingStateFilter": dict.fromkeys(
        _FIT_CHECKS,
        "the check calls fit; CrossingStateFilter is a fixed causal filter of per-frame "
        "probabilities (filter, update, reset) that learns nothing, so it has no fit",
    ),
    "StablePoseSelector": dict.fromkeys(
        _ODD_WIDTH_CHECKS + _OTHER_WIDTH_CHECKS,
        "the check fits on arbitrary column counts; a coco18 pose has 36 or 54 columns "
        "and any other width is rejected with a ValueError",
    ),
    "PoseNormalizer": dict.fromkeys(
        _ODD_WIDTH_CHECKS,
        "the check fits on an odd column count; poses are x, y pairs and an odd width "
        "is rejected with a ValueError",
    ),
    "PoseMLPClassifier": {
        "check_sample_weight_equivalence_on_dense_data": (
            "minibatch SGD from a seeded shuffle: a pose of weight 2 and the same pose twice "
            "fall into different batches, so the two fits take different steps (the weights "
            "are tested to weigh the loss in test_mlp.py)"
        ),
    },
    "TrackStateClassifier": dict.fromkeys(
        _TRACK_TABLE_CHECKS,
        "the check fits on an arbitrary numeric array; the track model reads a pose table "
        "with track, frame, per-pose probability and box columns, and refuses anything "
        "else (its fit, pickling, refit and batch = online contract on such tables is "
        "tested in test_track_model.py)",
    ),
    "FangFeatures": dict.fromkeys(
        _ODD_WIDTH_CHECKS + _TWO_COLUMN_CHECKS,
        "the check fits on 1, 2, 3 or 5 arbitrary columns; Fang features need x, y pairs "
        "of at least 2 keypoints and other widths are rejected with a ValueError",
    ),
}


def _public_estimator_classes():
    """``{name: class}`` of every BaseEstimator named in a public ``__all__``."""
    found = {}
    for namespace in PUBLIC_NAMESPACES:
        module = importlib.import_module(namespace)
        for name in module.__all__:
            obj = getattr(module, name)
            if isinstance(obj, type) and issubclass(obj, BaseEstimator):
                found[name] = obj
    return dict(sorted(found.items()))


ESTIMATOR_CLASSES = _public_estimator_classes()


def _estimators():
    return [cls(**FAST_PARAMS.get(name, {})) for name, cls in ESTIMATOR_CLASSES.items()]


def _expected_failed_checks(estimator):
    return EXPECTED_FAILED_CHECKS.get(type(estimator).__name__, {})


@parametrize_with_checks(
    _estimators(), expected_failed_checks=_expected_failed_checks, xfail_strict=True
)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)


@pytest.mark.parametrize("estimator", _estimators(), ids=list(ESTIMATOR_CLASSES))
def test_param_validation(estimator):
    # not among parametrize_with_checks' checks: a constraint per parameter,
    # and a bad type or value raises InvalidParameterError naming it
    check_param_validation(type(estimator).__name__, estimator)


def test_every_public_estimator_is_found():
    assert {
        "CrossingStateFilter",
        "FangFeatures",
        "PoseMLPClassifier",
        "PoseNormalizer",
        "StablePoseSelector",
    } <= set(ESTIMATOR_CLASSES)
    # the tables above name only estimators that exist
    assert set(FAST_PARAMS) <= set(ESTIMATOR_CLASSES)
    assert set(EXPECTED_FAILED_CHECKS) <= set(ESTIMATOR_CLASSES)


def _check_name(check):
    # the name parametrize_with_checks matches expected_failed_checks against:
    # the function's, without the keyword arguments of a partial
    check = getattr(check, "__wrapped__", check)
    return check.func.__name__ if isinstance(check, partial) else check.__name__


@pytest.mark.parametrize("estimator", _estimators(), ids=list(ESTIMATOR_CLASSES))
def test_expected_failures_name_checks_that_run(estimator):
    # a misspelt or retired check name would mark nothing and stay unnoticed
    generated = {_check_name(check) for _, check in estimator_checks_generator(estimator)}
    listed = set(_expected_failed_checks(estimator))
    assert listed <= generated, sorted(listed - generated)
