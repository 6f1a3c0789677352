"""Training a model to ship: a grouped held-out score, then a fit on all the data.

Used by ``skcross train`` and by the built-in model's recipe, so both record
the same metadata (data summary, scores, recipe).
"""

from numbers import Real

import numpy as np
import pandas as pd

from .._classes import CLASSES, check_class_groups, check_groups, check_labels
from .._pipelines import make_model, probability_params

__all__ = ["make_trainable_model", "train_model"]


def make_trainable_model(name, layout="coco18", *, params=None, random_state=0):
    """The unfitted pipeline ``skcross train --model name`` trains.

    Parameters
    ----------
    name : {"mlp", "paper", "robust", "svm", "logreg"}
        A name of :func:`skcross.make_model`: ``"mlp"`` (or its alias
        ``"paper"``) is :func:`make_paper_pipeline`, ``"robust"``
        :func:`make_robust_pipeline`; ``"svm"`` and ``"logreg"`` are the
        baselines. Every trained model gives class probabilities: the SVM is
        ``make_svm_baseline(probability=True)`` (Platt-calibrated).
    layout : str, default="coco18"
        Keypoint layout of the poses.
    params : dict, optional
        Parameters of the final estimator (e.g. ``{"max_epochs": 5}``).
    random_state : int, default=0
        Set on every ``random_state`` parameter of the pipeline not given
        in ``params``, so that training reproduces.

    Returns
    -------
    Pipeline
        The unfitted model, ending in the classifier ``name`` names.

    Raises
    ------
    ValueError
        For an unknown name, or parameters the final estimator does not have.

    Examples
    --------
    >>> from skcross.models import make_trainable_model
    >>> make_trainable_model("svm", params={"C": 10.0}).get_params()["svm__estimator__C"]
    10.0
    """
    params = dict(params or {})
    try:
        model = make_model(name, layout, **{**params, **probability_params(name)})
    except TypeError as error:
        raise ValueError(f"bad parameter for model {name!r}: {error}") from None
    seeds = {
        key: random_state
        for key in model.get_params()
        if key.endswith("random_state") and key.rpartition("__")[2] not in params
    }
    return model.set_params(**seeds)


def _classes_of(y):
    """The classes of ``y``: the crossing states in C, NC, LONG order, then any other."""
    found = pd.unique(y).tolist()
    return [c for c in CLASSES if c in found] + [v for v in found if v not in CLASSES]


def _class_counts(y):
    labels, counts = np.unique(np.asarray(y, dtype=object).astype(str), return_counts=True)
    return {str(label): int(count) for label, count in zip(labels, counts, strict=True)}


def _check_class_sizes(y, groups, n_splits, test_size):
    """StratifiedGroupKFold needs some class with at least ``n_splits`` poses; say what
    is short in skcross's terms rather than sklearn's."""
    classes, counts = np.unique(y, return_counts=True)
    if counts.max() >= n_splits:
        return
    pedestrians = [len(np.unique(groups[y == c])) for c in classes]
    sizes = ", ".join(
        f"{c} {n} ({g} pedestrian{'s' if g != 1 else ''})"
        for c, n, g in zip(classes, counts, pedestrians, strict=True)
    )
    raise ValueError(
        f"too little data for the held-out split: test_size {test_size:g} (--test-size) "
        f"makes {n_splits} folds, which needs at least {n_splits} poses in some class; "
        f"the data has {sizes}. Add poses and pedestrians per class, or raise test_size "
        f"(0.5 makes 2 folds)."
    )


def train_model(
    model,
    X,
    y,
    groups=None,
    *,
    labels=CLASSES,
    test_size=0.2,
    random_state=0,
    description=None,
    recipe=None,
    verbose=0,
):
    """Score ``model`` on held-out pedestrians, then fit it on all the data.

    The held-out split is the first fold of a shuffled
    :class:`~sklearn.model_selection.StratifiedGroupKFold` with
    ``round(1 / test_size)`` folds: no pedestrian has poses on both sides.
    The score is of a clone fitted on the other folds; the returned model is
    then fitted on every pose.

    Parameters
    ----------
    model : estimator
        Unfitted, e.g. from :func:`make_trainable_model`.
    X : array-like or DataFrame
        Poses.
    y : array-like of shape (n_samples,)
        Labels.
    groups : array-like of shape (n_samples,), optional
        Pedestrian of each pose. Without it every pose is its own group and
        the score may be optimistic (poses of one pedestrian on both sides);
        the metadata says so.
    labels : sequence of str or None, default=("C", "NC", "LONG")
        The classes: ``y`` must hold each of them and nothing else, as in
        :func:`~skcross.model_selection.compare_models` (so a model is not
        trained on ``"WALK"`` or ``"c"`` and later writes ``p_WALK``). None
        takes the classes of ``y``. Either way at least 2.
    test_size : float, default=0.2
        Held-out fraction, in (0, 0.5].
    random_state : int, default=0
        Seed of the split.
    description : str, optional
        Where the data came from, recorded in the metadata.
    recipe : dict, optional
        How the model was made (model name, parameters, ...), recorded as is.
    verbose : int, default=0
        1 prints a line on stderr before each of the two fits and turns on
        the epoch log of every :class:`~skcross.PoseMLPClassifier` step
        (its ``verbose``, skorch's progress bar and epoch table) during the
        fits; the returned model keeps the ``verbose`` it was given.

    Returns
    -------
    model : estimator
        ``model`` fitted on all of ``X``.
    metadata : dict
        ``data`` (description, poses, pedestrians, class counts), ``scores``
        and ``recipe``; pass it to :func:`save_model`. ``scores``, on the
        held-out poses: ``balanced_accuracy`` (the headline: the mean of the
        classes' recalls, which the majority class cannot inflate),
        ``recall`` (``{class: recall}``), ``confusion_matrix``
        (``{"labels": [...], "counts": rows of true classes, columns of
        predicted ones}``), ``accuracy``, ``f1_macro``, ``n_test``,
        ``n_test_pedestrians`` and ``split``.

    Raises
    ------
    ValueError
        For labels other than ``labels`` or fewer than 2 classes (naming the
        classes found), a bad ``test_size``, or fewer pedestrians than the
        split needs, a class with fewer than 2 pedestrians (then it is never
        both learned and scored; the message says how many it has), or too
        few poses per class for its folds (the message gives each class's
        poses and pedestrians).

    Examples
    --------
    >>> from skcross.datasets import make_crossing_poses
    >>> from skcross.models import make_trainable_model, train_model
    >>> X, y, groups = make_crossing_poses(300, random_state=0)
    >>> model, meta = train_model(make_trainable_model("logreg"), X, y, groups)
    >>> meta["data"]["n_poses"], meta["scores"]["n_test"] > 0
    (300, True)
    """
    from sklearn.base import clone
    from sklearn.model_selection import StratifiedGroupKFold

    if not isinstance(test_size, Real) or not 0 < test_size <= 0.5:
        raise ValueError(f"test_size must be in (0, 0.5]; got {test_size!r}.")
    y = np.asarray(y, dtype=object)
    # a one-class model scores 1.000 and answers that class for every pose
    classes = list(check_labels(y, _classes_of(y) if labels is None else labels))
    grouped = groups is not None
    if grouped:
        check_groups(groups)  # as compare_models: no pose without its pedestrian
    groups = np.asarray(groups) if grouped else np.arange(len(y))
    if len(groups) != len(y):
        raise ValueError(f"groups has {len(groups)} entries for {len(y)} poses.")
    n_splits = max(2, round(1 / test_size))
    n_groups = len(np.unique(groups))
    if n_groups < n_splits:
        raise ValueError(
            f"a held-out split of {test_size:g} needs at least {n_splits} pedestrians; "
            f"the data has {n_groups}."
        )
    if grouped:
        check_class_groups(y, groups, option="labels= / --labels")
    _check_class_sizes(y, groups, n_splits, test_size)
    splitter = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=random_state)
    train, test = next(splitter.split(np.zeros(len(y)), y, groups))
    held_out = clone(model)
    with _epoch_log(held_out, verbose):
        _say(verbose, f"fit 1 of 2: held-out score, on {len(train)} poses")
        held_out.fit(_rows(X, train), y[train])
    predicted = np.asarray(held_out.predict(_rows(X, test)), dtype=object)
    scores = {
        "split": (
            f"first fold of StratifiedGroupKFold(n_splits={n_splits}, shuffle=True, "
            f"random_state={random_state}) by "
            + ("pedestrian" if grouped else "pose (no pedestrian ids: may be optimistic)")
        ),
        "n_test": int(len(test)),
        "n_test_pedestrians": int(len(np.unique(groups[test]))),
        **_held_out_scores(y[test], predicted, classes),
    }
    data = {
        "description": description,
        "n_poses": int(len(y)),
        "n_pedestrians": int(n_groups) if grouped else None,
        "class_counts": _class_counts(y),
    }
    with _epoch_log(model, verbose):
        _say(verbose, f"fit 2 of 2: the model to ship, on all {len(y)} poses")
        model.fit(X, y)
    return model, {"data": data, "scores": scores, "recipe": recipe}


def _held_out_scores(y_true, y_pred, labels):
    """The held-out scores :func:`train_model` records: balanced accuracy, recall per
    class, the confusion matrix, accuracy and macro F1, as plain JSON values."""
    import warnings

    from sklearn.metrics import (
        accuracy_score,
        balanced_accuracy_score,
        confusion_matrix,
        f1_score,
        recall_score,
    )

    labels = list(labels)
    with warnings.catch_warnings():
        # a class missing from the held-out poses gets NaN recall, said in the output
        warnings.simplefilter("ignore", UserWarning)
        recall = recall_score(y_true, y_pred, labels=labels, average=None, zero_division=np.nan)
        balanced = balanced_accuracy_score(y_true, y_pred)
        f1 = f1_score(y_true, y_pred, average="macro")
    counts = confusion_matrix(y_true, y_pred, labels=labels)
    return {
        "balanced_accuracy": float(balanced),
        "recall": {
            str(label): None if np.isnan(r) else float(r)
            for label, r in zip(labels, recall, strict=True)
        },
        "confusion_matrix": {
            "labels": [str(label) for label in labels],
            "counts": counts.astype(int).tolist(),
        },
        "accuracy": float(accuracy_score(y_true, y_pred)),
        "f1_macro": float(f1),
    }


def _say(verbose, text):
    if verbose:
        import sys

        print(f"skcross train: {text}", file=sys.stderr, flush=True)


class _epoch_log:
    """Turn on the epoch log of every :class:`PoseMLPClassifier` step of ``model``
    for a fit (``verbose``), and give each its own ``verbose`` back after it."""

    def __init__(self, model, verbose):
        self.model, self.saved = model, {}
        if verbose:
            from ..estimators._mlp import PoseMLPClassifier

            params = model.get_params(deep=True)
            self.saved = {
                f"{key}__verbose": params[f"{key}__verbose"]
                for key, value in params.items()
                if isinstance(value, PoseMLPClassifier)
            }
            if isinstance(model, PoseMLPClassifier):
                self.saved["verbose"] = model.verbose

    def __enter__(self):
        if self.saved:
            self.model.set_params(**dict.fromkeys(self.saved, 1))

    def __exit__(self, *exc):
        if self.saved:
            self.model.set_params(**self.saved)


def _rows(X, index):
    return X.iloc[index] if hasattr(X, "iloc") else np.asarray(X)[index]
