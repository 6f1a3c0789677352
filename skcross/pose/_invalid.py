"""Unusable poses: the warning, its words, and who says it.

The poses :func:`~skcross.pose._rules.unusable_reason` refuses are reported
here, in one wording, by every backend: :class:`PoseNormalizer`, the
compiled predictor, :func:`skcross.model_selection.compare_models`. A module
of its own, without scikit-learn, so the compiled predictor (and a
``skcross predict`` that never imports scikit-learn) can use it.
"""

import warnings
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np

from .._classes import format_rows
from .._stacklevel import user_stacklevel
from ._rules import UNUSABLE_REASONS

__all__ = [
    "NAN_ROWS_NOTE",
    "InvalidPoseWarning",
    "describe_invalid_poses",
    "invalid_poses_reported_by_caller",
    "report_invalid_poses",
]

#: What becomes of unusable poses, the end of every backend's warning: the
#: classifier still labels them, and :func:`skcross.usable_mask` says they are not
#: usable (one answer in the API, the compiled predictor, ONNX and the CLI).
NAN_ROWS_NOTE = (
    "They are returned as NaN rows, which a classifier after this step still labels "
    "(the robust pipeline as a pose without keypoints, the paper pipeline as the "
    "imputed pose): skcross.usable_mask is False for them."
)


class InvalidPoseWarning(UserWarning):
    """Some poses were not usable and were returned as NaN rows.

    Emitted by :class:`PoseNormalizer` with ``on_invalid="nan"``; the message
    counts the poses and names their rows.

    Each fit and transform warns about the poses it is given, so
    scikit-learn's cross-validation (``cross_val_predict``,
    ``GridSearchCV``) warns on every fit and predict of every fold, as it
    does with its own estimators' warnings, each time counting rows within
    that part. :func:`skcross.model_selection.compare_models` warns once per
    model instead, on the rows of its ``X``; elsewhere, count them once with
    :func:`skcross.usable_mask` and filter this warning.

    Examples
    --------
    >>> import warnings
    >>> import numpy as np
    >>> from skcross import InvalidPoseWarning, PoseNormalizer
    >>> pose = np.full((1, 18), np.nan)  # nothing detected
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     _ = PoseNormalizer(on_invalid="nan").fit_transform(pose)
    >>> caught[0].category is InvalidPoseWarning
    True
    """


#: True while a caller has reported the unusable poses of the data itself
#: (:func:`skcross.model_selection.compare_models`, once per model): the
#: normalizer would repeat it on every fit and transform of every fold. A
#: context variable, so a setting in one thread (a joblib or Dask worker)
#: never silences another's.
_REPORTED_BY_CALLER = ContextVar("skcross_invalid_poses_reported_by_caller", default=False)


@contextmanager
def invalid_poses_reported_by_caller():
    """Within this block, :class:`PoseNormalizer` does not warn about unusable
    poses (it still returns them as NaN rows): the caller has said it once."""
    token = _REPORTED_BY_CALLER.set(True)
    try:
        yield
    finally:
        _REPORTED_BY_CALLER.reset(token)


def describe_invalid_poses(reason, row_labels=None):
    """How many poses are unusable, why and where, for errors and warnings.

    ``reason`` is :func:`~skcross.pose._rules.unusable_reason`'s (0 for a
    usable pose); ``row_labels`` names the rows (e.g. a DataFrame's index),
    default their positions.
    """
    reason = np.asarray(reason)
    rows = np.flatnonzero(reason)
    counts = np.bincount(reason[rows], minlength=len(UNUSABLE_REASONS) + 1)
    why = "; ".join(
        f"{counts[code]} {text}"
        for code, text in enumerate(UNUSABLE_REASONS, start=1)
        if counts[code]
    )
    if row_labels is not None:
        rows = np.asarray(row_labels)[rows]
    return f"{len(rows)} pose(s) cannot be normalized -- {why} -- at row(s) {format_rows(rows)}."


def report_invalid_poses(reason, on_invalid, row_labels=None):
    """Raise or warn about unusable poses, by ``on_invalid``: every backend's words.

    ``reason`` is :func:`~skcross.pose._rules.unusable_reason`'s (0 for a
    usable pose; nothing is said when all are); ``on_invalid="raise"`` raises
    a ``ValueError``, ``"nan"`` warns with :class:`InvalidPoseWarning` what
    becomes of them (:data:`NAN_ROWS_NOTE`). ``row_labels`` as for
    :func:`describe_invalid_poses`.
    """
    reason = np.asarray(reason)
    if not reason.any():
        return
    what = describe_invalid_poses(reason, row_labels)
    if on_invalid == "raise":
        raise ValueError(f"{what} Drop them, or pass on_invalid='nan' to emit NaN rows instead.")
    if _REPORTED_BY_CALLER.get():  # the caller has said it once, for all of its data
        return
    warnings.warn(f"{what} {NAN_ROWS_NOTE}", InvalidPoseWarning, stacklevel=user_stacklevel())
