"""Which poses a model can use (:func:`usable_mask`): the rule of its own pose steps,
read here so that what labels poses never asks the pipeline factories."""

import warnings

import numpy as np
from sklearn.base import clone

from ._invalid import InvalidPoseWarning
from ._layouts import KeypointLayout
from ._normalization import PoseNormalizer
from ._selection import StablePoseSelector

__all__ = ["pose_steps_of", "unusable_reasons", "usable_and_proba", "usable_mask"]


def usable_mask(model, X):
    """Which poses a prediction can be trusted on.

    A pose is *usable* when its centre (the neck, or with
    ``center="neck_or_hips"`` the hips) is present, at least 4 of its 9
    stable keypoints are present, it is not flat (``max(y) - min(y)`` above
    0 and at least 1 % of ``max(x) - min(x)``: a 0.001 px tall pose is not)
    and its scale is a positive finite number. It is one rule,
    :func:`skcross.pose._rules.unusable_reason`: the poses
    :class:`PoseNormalizer` normalizes are exactly the usable ones, and the
    ONNX graph's ``normalizable`` output is this mask.

    ``predict`` still answers for an unusable pose -- it comes out of the
    normalizer as a row of NaN, so the paper pipeline gives it the imputed
    (training-mean) pose's answer and the robust pipeline its answer for
    "every keypoint missing" -- or raises with ``normalize__on_invalid="raise"``;
    mask those answers with this.

    Parameters
    ----------
    model : Pipeline, CompiledPipeline, str or KeypointLayout
        A fitted pipeline starting ``select -> normalize`` (its selector's
        layout and threshold, its normalizer's ``scale`` and ``center``; a
        pipeline whose selector no normalizer follows gets the paper's
        normalizer), a :class:`CompiledPipeline`, or a layout (the paper's
        defaults).
    X : array-like or DataFrame
        Raw poses, as ``model.predict`` takes them.

    Returns
    -------
    usable : ndarray of bool of shape (n_poses,)
        True where the pose is usable.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import get_layout, usable_mask
    >>> poses = np.tile(np.arange(36, dtype=float), (3, 1))  # COCO-18, x, y
    >>> neck = get_layout("coco18").index("neck")
    >>> poses[1, 2 * neck : 2 * neck + 2] = np.nan  # no neck
    >>> poses[2, 1::2] = 7.0  # flat: every keypoint at one height
    >>> usable_mask("coco18", poses).tolist()
    [True, False, False]
    """
    if hasattr(model, "usable_mask"):  # CompiledPipeline
        return model.usable_mask(X)
    return unusable_reasons(model, X) == 0


def usable_and_proba(model, X):
    """:func:`usable_mask` and ``model.predict_proba`` of ``X`` for a fitted pipeline (as
    :meth:`CompiledPipeline.usable_and_proba`), from one pass of its selector over
    ``X``, without an :class:`~skcross.InvalidPoseWarning`: the mask counts the
    unusable poses; a model that refuses them (``on_invalid="raise"``) gives them NaN
    probabilities."""
    selector, normalizer = pose_steps_of(model)
    stable = selector.transform(X)  # the rest of the pipeline reads what it gives
    usable = (normalizer or PoseNormalizer()).unusable_reasons(stable) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InvalidPoseWarning)
        try:
            return usable, model[1:].predict_proba(stable)
        except ValueError:
            if usable.all():
                raise
        # normalize__on_invalid="raise": the usable poses alone
        proba = np.full((len(usable), len(model.classes_)), np.nan)
        if usable.any():
            proba[usable] = model[1:].predict_proba(stable[usable])
        return usable, proba


def pose_steps_of(model):
    """A pipeline's first steps: its :class:`StablePoseSelector` and the
    :class:`PoseNormalizer` right after it (None when another step follows the
    selector); ``(None, None)`` for a model that does not start with a selector."""
    steps = [step for _, step in getattr(model, "steps", [])]
    if not steps or not isinstance(steps[0], StablePoseSelector):
        return None, None
    normalizer = steps[1] if len(steps) > 1 and isinstance(steps[1], PoseNormalizer) else None
    return steps[0], normalizer


def unusable_reasons(model, X):
    """Why each pose is unusable by ``model``'s rule (0: usable): :func:`usable_mask`'s
    codes (:data:`skcross.pose._rules.UNUSABLE_REASONS`), by the pipeline's
    normalizer (:meth:`PoseNormalizer.unusable_reasons`; the paper's,
    ``PoseNormalizer()``, when no normalizer follows its selector). The rule
    reads only the parameters of the pipeline's first two steps, so an
    unfitted pipeline works too (its selector is fitted on ``X``, a clone, to
    read it)."""
    selector, normalizer = pose_steps_of(model)
    if isinstance(model, (str, KeypointLayout)):
        selector = StablePoseSelector(layout=model).fit(X)
    elif selector is None:
        raise TypeError(
            "usable_mask needs a pipeline starting with StablePoseSelector (and "
            f"PoseNormalizer), a CompiledPipeline or a layout; got {model!r}."
        )
    elif not hasattr(selector, "n_features_in_"):  # unfitted
        selector = clone(selector).fit(X)
    stable = selector.transform(X)
    return (normalizer or PoseNormalizer()).unusable_reasons(stable)
