"""scikit-learn's estimator checks over every public estimator.

The pose transformers read a fixed layout: ``StablePoseSelector`` needs
``2K`` or ``3K`` columns for its layout (36 or 54 for COCO-18),
``PoseNormalizer`` needs ``x, y`` pairs (an even width) and ``FangFeatures``
needs ``x, y`` pairs of at least two keypoints (an even width >= 4). Some of
scikit-learn's checks fit on 1, 3 or 5 arbitrary columns, which no pose has,
so those checks are listed below as expected failures, each with the reason.
What they verify (pickling, idempotent fit, order and subset invariance,
read-only input, DataFrames, feature-count errors ...) is tested on
pose-shaped data in ``test_estimator_contract.py``.
"""

from sklearn.utils.estimator_checks import parametrize_with_checks

from skcross import FangFeatures, PoseMLPClassifier, PoseNormalizer, StablePoseSelector

# checks that fit on an odd number of arbitrary columns (1, 3 or 5)
_ODD_WIDTH_CHECKS = [
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_estimators_dtypes",
    "check_estimators_pickle",
    "check_estimators_pickle(readonly_memmap=True)",
    "check_f_contiguous_array_estimator",
    "check_fit2d_predict1d",
    "check_fit_idempotent",
    "check_fit_score_takes_y",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_pipeline_consistency",
    "check_transformer_data_not_an_array",
    "check_transformer_general",
    "check_transformer_general(readonly_memmap=True)",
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
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit",
    "check_readonly_memmap_input",
]
# the checks among those that fit on 2 columns: a single keypoint, which has
# no pairs or triangles to describe
_TWO_COLUMN_CHECKS = [
    "check_estimators_fit_returns_self",
    "check_estimators_overwrite_params",
    "check_fit_check_is_fitted",
    "check_n_features_in",
    "check_readonly_memmap_input",
]


def _expected_failed_checks(estimator):
    if isinstance(estimator, StablePoseSelector):
        reason = (
            "the check fits on arbitrary column counts; a coco18 pose has 36 or "
            "54 columns and any other width is rejected with a ValueError"
        )
        return dict.fromkeys(_ODD_WIDTH_CHECKS + _OTHER_WIDTH_CHECKS, reason)
    if isinstance(estimator, PoseNormalizer):
        reason = (
            "the check fits on an odd column count; poses are x, y pairs and an "
            "odd width is rejected with a ValueError"
        )
        return dict.fromkeys(_ODD_WIDTH_CHECKS, reason)
    if isinstance(estimator, FangFeatures):
        reason = (
            "the check fits on 1, 2, 3 or 5 arbitrary columns; Fang features need "
            "x, y pairs of at least 2 keypoints and other widths are rejected "
            "with a ValueError"
        )
        return dict.fromkeys(_ODD_WIDTH_CHECKS + _TWO_COLUMN_CHECKS, reason)
    return {}


def _estimators():
    return [
        StablePoseSelector(),
        PoseNormalizer(),
        FangFeatures(),
        PoseMLPClassifier(hidden_layer_sizes=(16, 16), max_epochs=20, random_state=0),
    ]


@parametrize_with_checks(_estimators(), expected_failed_checks=_expected_failed_checks)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)
