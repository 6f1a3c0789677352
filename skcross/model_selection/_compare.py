"""compare_models: every model on the same outer folds, with a nested grid search."""

import sys
import time
import warnings
from contextlib import nullcontext
from numbers import Integral

import numpy as np
import pandas as pd
from joblib import parallel_config
from sklearn.base import clone, is_classifier
from sklearn.metrics import accuracy_score, balanced_accuracy_score, check_scoring, recall_score
from sklearn.model_selection import (
    GridSearchCV,
    ParameterGrid,
    StratifiedGroupKFold,
    StratifiedKFold,
)
from sklearn.utils import check_random_state, indexable
from sklearn.utils._indexing import _safe_indexing
from sklearn.utils.parallel import Parallel, delayed

from .._classes import CLASSES, check_class_groups, check_groups, check_labels
from .._pipelines import available_models, default_param_grid, make_model
from .._stacklevel import user_stacklevel
from ..pose._normalization import (
    InvalidPoseWarning,
    describe_invalid_poses,
    invalid_poses_reported_by_caller,
)
from ..pose._usable import pose_steps_of, unusable_reasons
from ._result import ComparisonResult

__all__ = ["compare_models"]


def compare_models(
    models,
    X,
    y,
    *,
    groups=None,
    cv=None,
    inner_cv=3,
    param_grids=None,
    scoring=None,
    search_scoring="balanced_accuracy",
    labels=CLASSES,
    layout="coco18",
    reference=None,
    n_jobs=None,
    backend=None,
    random_state=None,
    verbose=0,
):
    """Score several models on the same outer folds, each tuned by a nested grid search.

    For every outer fold, each model's grid is searched by
    :class:`~sklearn.model_selection.GridSearchCV` on that fold's training
    part only (inner folds grouped by pedestrian too), the best candidate is
    refitted on the whole training part and scored on the test part. No test
    pose enters model choice, and every model sees exactly the same splits,
    so the per-fold differences between models are paired.

    Parameters
    ----------
    models : None, sequence or dict
        Which models to compare. None compares ``"mlp"`` (the paper's
        network), ``"svm"`` (Fang features + SVM) and ``"logreg"``
        (:func:`skcross.available_models`). A sequence holds those names
        and/or ``(name, estimator)`` pairs; a dict maps names to estimators
        (``None`` for a known name's default pipeline). Estimators take raw
        poses, like the pipelines of :func:`skcross.make_model`.
    X : array-like or DataFrame
        Raw poses in ``layout`` (any input :class:`skcross.StablePoseSelector`
        accepts).
    y : array-like of shape (n_samples,)
        States; every class of ``labels`` must be present, and nothing else.
    groups : array-like of shape (n_samples,), optional
        Pedestrian of each pose. With groups, the default outer and inner
        folds are :class:`~sklearn.model_selection.StratifiedGroupKFold`, so
        no pedestrian sits on both sides of a split; without, plain
        :class:`~sklearn.model_selection.StratifiedKFold`.
    cv : int, splitter or iterable, default=None
        Outer folds: None means 5; an int is a number of (shuffled) folds as
        above; or a scikit-learn splitter (e.g. :class:`PaperSplit`) or an
        iterable of ``(train, test)`` index arrays. The splits are drawn once
        and shared by all models.
    inner_cv : int or splitter, default=3
        Folds of the grid search inside each outer training part. Unused for
        a model whose grid has a single candidate: it is fitted directly.
    param_grids : dict, optional
        ``{model name: grid}`` replacing that model's grid (a dict of lists,
        or a list of such dicts, as for ``GridSearchCV``). Known models
        default to :func:`skcross.default_param_grid`, others to ``{}``.
        A one-point grid such as ``{"mlp__max_epochs": [10]}`` just sets the
        parameter.
    scoring : str, callable, list or dict, optional
        Test-fold metrics as scikit-learn scorers. None gives the headline
        ``balanced_accuracy`` (the mean of the classes' recalls, which the
        majority class cannot inflate), ``recall_<label>`` for each label,
        then ``accuracy``. ``fit_time`` and ``predict_time`` (seconds;
        ``fit_time`` includes the inner search) are always recorded.
    search_scoring : str or callable, default="balanced_accuracy"
        What the inner grid search maximizes.
    labels : sequence of str, default=("C", "NC", "LONG")
        The classes, at least 2.
    layout : str, default="coco18"
        Keypoint layout, for the pipelines of named models.
    reference : str, optional
        Model the paired differences are taken against; default ``"mlp"``
        when compared, else the first model.
    n_jobs : int, optional
        Model/fold fits run in parallel through joblib (None: one at a time,
        unless a joblib context says otherwise).
    backend : str, optional
        The joblib backend for those fits, e.g. ``"dask"`` (needs the ``dask``
        extra and a running ``distributed.Client``). None uses the active
        ``joblib.parallel_config``.
    random_state : int, RandomState instance or None, default=None
        Seeds the default folds and every unset ``random_state`` of the
        models (one seed per model, the same on every fold). An int makes
        the run reproducible, locally or on a cluster (bit for bit under
        the same torch and BLAS thread counts: Dask workers default to one
        thread each, and a different count may change the last bits of a
        fit, enough to flip a near-tie prediction).
    verbose : int, default=0
        1 prints a progress bar line on stderr as each model/fold finishes.

    Returns
    -------
    ComparisonResult
        Tidy per-fold scores, a summary, best parameters per fold, out-of-fold
        predictions and paired differences against ``reference``.

    Raises
    ------
    ValueError
        For an unknown model name, a grid key the model lacks, fewer than 2
        ``labels``, a class of them missing from ``y`` (or a label outside them), fewer
        pedestrians than folds, a class with fewer than 2 pedestrians (with
        ``groups`` and the default grouped folds; the message says how many it
        has), or an outer training part missing a class.

    Warns
    -----
    InvalidPoseWarning
        Once per skcross pipeline whose normalizer cannot use some poses (the
        rule of :func:`skcross.usable_mask`), with their count, why and their
        rows in ``X``; its fits and predictions on the folds do not repeat it.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from sklearn.dummy import DummyClassifier
    >>> from skcross.model_selection import compare_models
    >>> rng = np.random.RandomState(0)
    >>> y = np.repeat(["C", "NC", "LONG"], 40)
    >>> X = rng.normal(size=(120, 4)) + (y == "C")[:, None] + 2 * (y == "LONG")[:, None]
    >>> result = compare_models(
    ...     {"lr": LogisticRegression(), "dummy": DummyClassifier()}, X, y,
    ...     param_grids={"lr": {"C": [0.1, 1.0]}}, cv=3, random_state=0)
    >>> result.summary()[("accuracy", "mean")].round(3).to_dict()
    {'lr': 0.725, 'dummy': 0.325}
    >>> result.difference_summary().loc[("dummy", "accuracy"), "worse"]  # of 3 folds
    np.int64(3)
    >>> result.best_params["params"].tolist()
    [{'C': 0.1}, {'C': 0.1}, {'C': 0.1}, {}, {}, {}]
    """
    estimators = _resolve_models(models, layout)
    grids = _resolve_grids(estimators, param_grids)
    X, y, groups = indexable(X, y, groups)
    y = np.asarray(y, dtype=object)
    if groups is not None:
        check_groups(groups)
    labels = check_labels(y, labels)
    if groups is not None and (cv is None or isinstance(cv, Integral)):  # grouped folds
        check_class_groups(y, groups, option="labels= / --labels")
    y = _as_class_array(y)
    if reference is None:
        reference = "mlp" if "mlp" in estimators else next(iter(estimators))
    elif reference not in estimators:
        raise ValueError(
            f"reference={reference!r} is not among the compared models {list(estimators)}."
        )
    rng = check_random_state(random_state)
    cv_seed, inner_seed = (int(s) for s in rng.randint(np.iinfo(np.int32).max, size=2))
    splits = _outer_splits(cv, X, y, groups, cv_seed)
    _check_training_parts(splits, y, labels)
    inner = _splitter(inner_cv, groups, inner_seed)
    if any(len(ParameterGrid(grid)) > 1 for grid in grids.values()):
        _check_inner_groups(inner, splits, groups)
    reported = _report_unusable_poses(estimators, grids, X)

    tasks = []
    for name, estimator in estimators.items():
        seeded = _seed(clone(estimator), int(rng.randint(np.iinfo(np.int32).max)))
        for fold, (train, test) in enumerate(splits):
            tasks.append((name, fold, seeded, train, test))
    context = nullcontext() if backend is None else _backend_config(backend)
    progress = _Progress(len(tasks), len(splits)) if verbose else None
    outcomes = []
    with context:
        results = Parallel(n_jobs=n_jobs, return_as="generator")(
            delayed(_fit_and_score)(
                estimator,
                grids[name],
                X,
                y,
                groups,
                train,
                test,
                inner,
                scoring,
                search_scoring,
                labels,
                name in reported,
            )
            for name, fold, estimator, train, test in tasks
        )
        for (name, fold, _, _, test), outcome in zip(tasks, results, strict=True):
            outcomes.append((name, fold, test, outcome))
            if progress:
                progress.update(name, fold, outcome)
    return _collect(outcomes, y, labels, reference, list(estimators))


def _resolve_models(models, layout):
    """``{name: unfitted estimator}`` in the order given."""
    if models is None:
        models = available_models()
    if isinstance(models, str):
        models = [models]
    items = (
        models.items()
        if isinstance(models, dict)
        else [item if isinstance(item, tuple) else (item, None) for item in models]
    )
    estimators = {}
    for name, estimator in items:
        if not isinstance(name, str):
            raise ValueError(f"Model names must be strings; got {name!r}.")
        if name in estimators:
            raise ValueError(f"Model {name!r} is given twice; names must be unique.")
        if estimator is None:
            estimator = make_model(name, layout)  # raises for unknown names
        elif not is_classifier(estimator):
            raise ValueError(
                f"Model {name!r} must be a scikit-learn classifier; got {estimator!r}."
            )
        estimators[name] = estimator
    if not estimators:
        raise ValueError("No models to compare.")
    return estimators


def _resolve_grids(estimators, param_grids):
    param_grids = dict(param_grids or {})
    extra = [name for name in param_grids if name not in estimators]
    if extra:
        raise ValueError(
            f"param_grids names {extra}, which are not being compared; the "
            f"models are {list(estimators)}."
        )
    grids = {}
    for name, estimator in estimators.items():
        if name in param_grids:
            grid = param_grids[name]
        elif name in available_models():
            grid = default_param_grid(name)
        else:
            grid = {}
        params = estimator.get_params(deep=True)
        for point in [grid] if isinstance(grid, dict) else grid:
            unknown = [key for key in point if key not in params]
            if unknown:
                tunable = [key for key in params if "__" in key] or list(params)
                raise ValueError(
                    f"The grid for model {name!r} sets {unknown}, which it does "
                    f"not have; its parameters include {tunable}."
                )
        ParameterGrid(grid)  # scikit-learn's own checks of the values
        grids[name] = grid
    return grids


def _as_class_array(y):
    """``y`` in a dtype scikit-learn's splitters recognise as classes.

    An object array of integers is an 'unknown' target to them, so integer
    labels become int64 (strings and mixed labels stay objects).
    """
    if all(isinstance(v, Integral) and not isinstance(v, bool) for v in y):
        return y.astype(np.int64)
    return y


def _outer_splits(cv, X, y, groups, seed):
    if cv is None or isinstance(cv, int):
        cv = _splitter(5 if cv is None else cv, groups, seed)
    if groups is not None and hasattr(cv, "get_n_splits"):
        n_splits = cv.get_n_splits(X, y, groups)
        n_groups = len(np.unique(groups))
        if n_groups < n_splits:
            raise ValueError(
                f"{n_splits} folds need at least {n_splits} pedestrians (groups), "
                f"since a pedestrian's poses stay in one fold; the data has "
                f"{n_groups}. Use {n_groups} folds or fewer (cv={n_groups}, or "
                "skcross compare --folds), or add pedestrians."
            )
    if hasattr(cv, "split"):
        with warnings.catch_warnings():
            # scikit-learn warns when a class has fewer pedestrians than
            # folds; the resulting test parts without that class are
            # reported below, and a training part without it is an error.
            warnings.filterwarnings("ignore", "The least populated class", UserWarning)
            splits = list(cv.split(X, y, groups))
    else:
        splits = list(cv)
    if not splits:
        raise ValueError(f"cv={cv!r} gave no splits.")
    return [(np.asarray(train), np.asarray(test)) for train, test in splits]


def _check_training_parts(splits, y, labels):
    for fold, (train, _) in enumerate(splits):
        absent = [label for label in labels if not np.any(y[train] == label)]
        if absent:
            raise ValueError(
                f"Outer fold {fold}'s training part has no poses of class "
                f"{absent} (they all come from pedestrians in its test part), so "
                "no model can learn them; use fewer folds or data with more "
                "pedestrians of that class."
            )
    for fold, (_, test) in enumerate(splits):
        untested = [label for label in labels if not np.any(y[test] == label)]
        if untested:
            warnings.warn(
                f"Outer fold {fold}'s test part has no poses of class {untested}; "
                "their recall on that fold is NaN and left out of the summary.",
                UserWarning,
                stacklevel=user_stacklevel(),
            )


def _splitter(cv, groups, seed):
    """``cv`` folds, shuffled with ``seed``: grouped by pedestrian when there are groups;
    a splitter given is kept."""
    if not isinstance(cv, int):
        return cv
    if groups is not None:
        return StratifiedGroupKFold(cv, shuffle=True, random_state=seed)
    return StratifiedKFold(cv, shuffle=True, random_state=seed)


def _check_inner_groups(inner, splits, groups):
    n_inner = getattr(inner, "n_splits", None)
    if groups is None or n_inner is None:
        return
    for fold, (train, _) in enumerate(splits):
        n_groups = len(np.unique(_safe_indexing(groups, train)))
        if n_groups < n_inner:
            raise ValueError(
                f"The grid search needs {n_inner} inner folds, but outer fold "
                f"{fold}'s training part holds only {n_groups} pedestrians; pass "
                f"inner_cv={n_groups} or fewer, or one-point grids."
            )


def _report_unusable_poses(estimators, grids, X):
    """Warn once per model about the poses its normalizer cannot use; the names
    of the models whose per-fit and per-predict warnings this replaces.

    A skcross pipeline (``select -> normalize`` with ``on_invalid="nan"``) would
    warn on every fit and transform of every fold (and of every inner fold of
    its grid search), each time about the part of the data at hand with rows
    counted within it; the rule (:func:`skcross.usable_mask`'s) gives the count
    once, on the caller's rows. A model whose grid changes its first two steps,
    or that is built otherwise, keeps its own warnings.
    """
    labels = X.index if hasattr(X, "index") else None
    reported = set()
    for name, estimator in estimators.items():
        _, normalizer = pose_steps_of(estimator)
        if normalizer is None or normalizer.on_invalid != "nan":
            continue
        if _grid_sets_steps(grids[name], [step_name for step_name, _ in estimator.steps[:2]]):
            continue
        reason = unusable_reasons(estimator, X)
        if reason.any():
            warnings.warn(
                f"Model {name!r}: {describe_invalid_poses(reason, labels)} It is fitted and "
                "scored on them as NaN rows in every fold (said once here, not on each fit "
                "and predict); skcross.usable_mask finds them, to drop them first.",
                InvalidPoseWarning,
                stacklevel=user_stacklevel(),
            )
            reported.add(name)
    return reported


def _grid_sets_steps(grid, step_names):
    """Whether any grid point sets one of these steps or their parameters."""
    return any(
        key.split("__", 1)[0] in step_names
        for point in ([grid] if isinstance(grid, dict) else grid)
        for key in point
    )


def _seed(estimator, seed):
    """Give every unset ``random_state`` of ``estimator`` the same seed."""
    unset = {
        key: seed
        for key, value in estimator.get_params(deep=True).items()
        if (key == "random_state" or key.endswith("__random_state")) and value is None
    }
    return estimator.set_params(**unset)


def _backend_config(backend):
    if backend == "dask":
        try:
            from distributed import get_client
        except ImportError:  # pragma: no cover - the extra is missing
            raise ImportError(
                "backend='dask' needs dask[distributed]: pip install 'skcross[dask]'."
            ) from None
        try:
            get_client()
        except ValueError:
            raise ValueError(
                "backend='dask' needs a running distributed.Client; create one "
                "first, e.g. Client('tcp://scheduler:8786') or "
                "Client(LocalCluster())."
            ) from None
    return parallel_config(backend=backend)


def _fit_and_score(
    estimator, grid, X, y, groups, train, test, inner, scoring, search_scoring, labels, reported
):
    """Fit one model on one outer training part and score it on the test part.

    ``reported``: its unusable poses were warned about once for all folds
    (:func:`_report_unusable_poses`), so its normalizer stays quiet here.
    """
    with invalid_poses_reported_by_caller() if reported else nullcontext():
        # a fresh copy: with threads (joblib threading, Dask) tasks share arguments
        estimator = clone(estimator)
        X_train, y_train = _safe_indexing(X, train), y[train]
        X_test, y_test = _safe_indexing(X, test), y[test]
        candidates = ParameterGrid(grid)
        start = time.perf_counter()
        if len(candidates) == 1:  # nothing to choose: fit the one candidate
            best_params, inner_score = candidates[0], np.nan
            fitted = estimator.set_params(**best_params).fit(X_train, y_train)
        else:
            search = GridSearchCV(
                estimator, grid, scoring=search_scoring, cv=inner, refit=True, error_score="raise"
            )
            search.fit(
                X_train, y_train, groups=None if groups is None else _safe_indexing(groups, train)
            )
            fitted, best_params = search.best_estimator_, search.best_params_
            inner_score = search.best_score_
        fit_time = time.perf_counter() - start
        start = time.perf_counter()
        y_pred = _as_class_array(np.asarray(fitted.predict(X_test), dtype=object))
        predict_time = time.perf_counter() - start
        if scoring is None:
            metrics = _default_metrics(y_test, y_pred, labels)
        else:
            score = check_scoring(fitted, scoring=scoring)(fitted, X_test, y_test)
            metrics = score if isinstance(score, dict) else {_scorer_name(scoring): score}
        metrics = {key: float(value) for key, value in metrics.items()}
        metrics.update(fit_time=fit_time, predict_time=predict_time)
        return {
            "metrics": metrics,
            "y_pred": y_pred,
            "best_params": best_params,
            "inner_score": float(inner_score),
        }


def _default_metrics(y_true, y_pred, labels):
    with warnings.catch_warnings():
        # a prediction outside the classes present in this test part is
        # simply wrong; a class absent from it gets NaN recall (warned above)
        warnings.simplefilter("ignore", UserWarning)
        # the headline first: balanced accuracy and the recalls, which the
        # majority class cannot inflate (73 % of the real JAAD poses are C)
        metrics = {"balanced_accuracy": balanced_accuracy_score(y_true, y_pred)}
        recalls = recall_score(
            y_true, y_pred, labels=list(labels), average=None, zero_division=np.nan
        )
    metrics.update({f"recall_{label}": value for label, value in zip(labels, recalls, strict=True)})
    metrics["accuracy"] = accuracy_score(y_true, y_pred)
    return metrics


def _scorer_name(scoring):
    return scoring if isinstance(scoring, str) else "score"


class _Progress:
    """One line per finished model/fold on stderr: a bar, the fold, its score."""

    def __init__(self, total, n_folds, width=24):
        self.total, self.n_folds, self.width, self.done = total, n_folds, width, 0

    def update(self, name, fold, outcome):
        self.done += 1
        filled = round(self.width * self.done / self.total)
        metrics = outcome["metrics"]
        first = next(iter(metrics))
        print(
            f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done:>3}/{self.total} "
            f"{name:<8} fold {fold + 1}/{self.n_folds}  {first} {metrics[first]:.4f}  "
            f"fit {metrics['fit_time']:.1f} s",
            file=sys.stderr,
            flush=True,
        )


def _collect(outcomes, y, labels, reference, models):
    scores, params, predictions = [], [], []
    for name, fold, test, outcome in outcomes:
        scores += [(name, fold, metric, value) for metric, value in outcome["metrics"].items()]
        params.append((name, fold, outcome["best_params"], outcome["inner_score"]))
        columns = {"sample": test, "y_true": y[test], "y_pred": outcome["y_pred"]}
        predictions.append(pd.DataFrame({"model": name, "fold": fold, **columns}))
    return ComparisonResult(
        scores=pd.DataFrame(scores, columns=["model", "fold", "metric", "value"]),
        best_params=pd.DataFrame(params, columns=["model", "fold", "params", "inner_score"]),
        predictions=pd.concat(predictions, ignore_index=True),
        labels=labels,
        reference=reference,
        models=tuple(models),
    )
