"""The pipeline builders: the paper's MLP, the baselines, and the named models.

- ``make_paper_pipeline``: select -> normalize -> impute -> mlp (the paper);
- ``make_robust_pipeline``: select -> normalize -> mlp reading missing
  keypoints itself (for real, partial poses);
- ``make_svm_baseline``: Fang & Lopez's features + SVM, and
  ``make_logreg_baseline``: logistic regression on the normalized coordinates;
- ``available_models`` / ``make_model`` / ``default_param_grid``: the names the
  comparison harness and ``skcross train`` know (``mlp``, ``robust``, ``svm``,
  ``logreg``; ``paper`` is another name of ``mlp``).
"""

from collections.abc import Callable
from typing import NamedTuple

from sklearn.impute import SimpleImputer
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from .estimators._fang import FangFeatures
from .pose._normalization import PoseNormalizer
from .pose._selection import StablePoseSelector

__all__ = [
    "available_models",
    "default_param_grid",
    "make_logreg_baseline",
    "make_model",
    "make_paper_pipeline",
    "make_robust_pipeline",
    "make_svm_baseline",
]


def pose_steps(layout, min_confidence):
    """The ``select`` and ``normalize`` steps every skcross model starts with.

    ``on_invalid="nan"``: one unusable detection (no neck, fewer than 4
    stable keypoints, flat) must not abort a whole batch, nor be trained on
    as a blown-up pose; it becomes a NaN row, is warned about
    (:class:`InvalidPoseWarning`) and is flagged by :func:`skcross.usable_mask`.
    """
    return [
        ("select", StablePoseSelector(layout=layout, min_confidence=min_confidence)),
        ("normalize", PoseNormalizer(on_invalid="nan")),
    ]


def impute_step():
    """Mean imputation of missing normalized values, keeping every column."""
    return ("impute", SimpleImputer(strategy="mean", keep_empty_features=True))


def make_paper_pipeline(layout="coco18", *, min_confidence=None, **mlp_params):
    """Build the paper's classifier as a scikit-learn :class:`~sklearn.pipeline.Pipeline`.

    Steps, by name:

    - ``select``: :class:`StablePoseSelector` keeps the 9 stable keypoints;
    - ``normalize``: :class:`PoseNormalizer` centres at the neck and scales
      by the pose height;
    - ``impute``: :class:`~sklearn.impute.SimpleImputer` fills missing
      normalized coordinates with their training mean, so a pose with a
      missing knee still gets a prediction. An unusable pose (no neck,
      fewer than 4 stable keypoints, flat: see :func:`skcross.usable_mask`)
      is not normalized: with the default ``normalize__on_invalid="nan"`` it
      becomes a row of NaN, so it trains as, and gets the answer of, the
      imputed (training-mean) pose; an :class:`InvalidPoseWarning` counts
      it, and :func:`skcross.usable_mask` is False for it -- check that mask
      before trusting a row's label (set ``normalize__on_invalid="raise"`` to
      refuse such batches instead);
    - ``mlp``: :class:`PoseMLPClassifier`.

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **mlp_params
        Passed to :class:`PoseMLPClassifier` (``hidden_layer_sizes``,
        ``max_epochs``, ``random_state``, ...).

    Returns
    -------
    Pipeline
        The unfitted select -> normalize -> impute -> mlp pipeline.

    Examples
    --------
    >>> from skcross import make_paper_pipeline
    >>> pipe = make_paper_pipeline(max_epochs=5, random_state=0)
    >>> list(pipe.named_steps)
    ['select', 'normalize', 'impute', 'mlp']
    >>> pipe.get_params()["mlp__lr"]
    0.2
    """
    # imported here: torch loads only when an MLP is built (not for the
    # baselines, nor for ``skcross compare --help``)
    from .estimators._mlp import PoseMLPClassifier

    return Pipeline(
        pose_steps(layout, min_confidence)
        + [impute_step(), ("mlp", PoseMLPClassifier(**mlp_params))]
    )


#: the robust pipeline's PoseMLPClassifier defaults (see make_robust_pipeline)
ROBUST_MLP_DEFAULTS = {
    "hidden_layer_sizes": (256, 256),
    "missing_indicator": True,
    "standardize": True,
    "keypoint_dropout": 0.05,
    "occlusion_dropout": 0.1,
    "dropout": 0.2,
    "max_epochs": 80,
}


def make_robust_pipeline(layout="coco18", *, min_confidence=None, **mlp_params):
    """Build the recommended classifier for real, partial poses as a Pipeline.

    The paper's kind of network on the paper's keypoints, but every step
    keeps working when a pose estimator misses keypoints. Steps, by name:

    - ``select``: :class:`StablePoseSelector` keeps the 9 stable keypoints;
    - ``normalize``: :class:`PoseNormalizer` with ``scale="body"`` (the
      neck-to-ankle span estimated from whichever segments are present, so
      missing ankles do not shrink the body), ``center="neck_or_hips"`` (a
      pose without a neck is centred from its hips) and
      ``on_invalid="nan"`` (an unusable pose becomes a row of NaN, never an
      error for the whole batch);
    - ``mlp``: :class:`PoseMLPClassifier` with ``missing_indicator=True``
      (no imputer: the network sees which keypoints are missing),
      ``standardize=True`` (each input scaled by its training mean and
      spread, so a missing keypoint reads as the mean: 9 points more
      accuracy on held-out synthetic pedestrians than without),
      ``hidden_layer_sizes=(256, 256)`` (as accurate here as the paper's
      768 x 768, with a ninth of the arithmetic), ``keypoint_dropout=0.05``
      and ``occlusion_dropout=0.1`` (training poses lose keypoints at random
      and from the feet up, as real detections do: the poses of
      :func:`~skcross.datasets.load_synthetic` are already partial as real
      ones are, so a little is enough), ``dropout=0.2`` and
      ``max_epochs=80``. The figures are in ``benchmarks/README.md``
      (``eval_robust.py``).

    An unusable pose still gets a label -- the network's answer for "every
    keypoint missing" -- so mark such answers with
    :func:`usable_mask`. :func:`make_paper_pipeline` stays the paper's.

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **mlp_params
        Passed to :class:`PoseMLPClassifier`, over the defaults above
        (``hidden_layer_sizes``, ``max_epochs``, ``keypoint_dropout``,
        ``random_state``, ...).

    Returns
    -------
    Pipeline
        The unfitted select -> normalize -> mlp pipeline.

    See Also
    --------
    make_paper_pipeline : The paper's pipeline, with mean imputation.
    skcross.metrics.robustness_report : Accuracy by missing keypoints.

    Examples
    --------
    >>> from skcross import make_robust_pipeline
    >>> pipe = make_robust_pipeline(max_epochs=5, random_state=0)
    >>> list(pipe.named_steps)
    ['select', 'normalize', 'mlp']
    >>> pipe.get_params()["normalize__scale"], pipe.get_params()["mlp__missing_indicator"]
    ('body', True)
    """
    from .estimators._mlp import PoseMLPClassifier  # torch: only when a model is built

    return Pipeline(
        [
            ("select", StablePoseSelector(layout=layout, min_confidence=min_confidence)),
            (
                "normalize",
                PoseNormalizer(scale="body", center="neck_or_hips", on_invalid="nan"),
            ),
            ("mlp", PoseMLPClassifier(**{**ROBUST_MLP_DEFAULTS, **mlp_params})),
        ]
    )


def make_svm_baseline(layout="coco18", *, min_confidence=None, probability=False, **svc_params):
    """The SVM on Fang & Lopez's pose features, as a :class:`~sklearn.pipeline.Pipeline`.

    The paper cites this as the earlier single-frame approach (Sec. III-A):
    396 handcrafted features of the 9 stable keypoints fed to an SVM.
    Steps, by name:

    - ``select``: :class:`StablePoseSelector`;
    - ``normalize``: :class:`PoseNormalizer`;
    - ``fang``: :class:`FangFeatures` (396 features);
    - ``impute``: :class:`~sklearn.impute.SimpleImputer` (training mean), for
      the features of missing keypoints;
    - ``scale``: :class:`~sklearn.preprocessing.StandardScaler`;
    - ``svm``: :class:`~sklearn.svm.SVC` (RBF kernel by default), or with
      ``probability=True`` the SVC inside
      :class:`~sklearn.calibration.CalibratedClassifierCV` (sigmoid,
      ``ensemble=False``: Platt scaling, what ``SVC(probability=True)`` did
      before scikit-learn 1.9 deprecated it), so that it gives class
      probabilities (its parameters are then ``svm__estimator__C`` ...).

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    probability : bool, default=False
        Platt-calibrate the SVC, for ``predict_proba`` (``skcross train``
        does, so that every trained model gives probabilities).
    **svc_params
        Passed to :class:`~sklearn.svm.SVC` (``C``, ``gamma``, ``kernel``, ...).

    Returns
    -------
    Pipeline
        The unfitted select -> normalize -> fang -> impute -> scale -> svm pipeline.

    See Also
    --------
    default_param_grid : The grid the comparison harness searches for ``"svm"``.

    Examples
    --------
    >>> from skcross import make_svm_baseline
    >>> pipe = make_svm_baseline(C=10.0)
    >>> list(pipe.named_steps)
    ['select', 'normalize', 'fang', 'impute', 'scale', 'svm']
    >>> pipe.get_params()["svm__C"]
    10.0
    >>> make_svm_baseline(C=10.0, probability=True).get_params()["svm__estimator__C"]
    10.0
    """
    svm = SVC(**svc_params)
    if probability:
        from sklearn.calibration import CalibratedClassifierCV

        svm = CalibratedClassifierCV(svm, method="sigmoid", ensemble=False)
    return Pipeline(
        pose_steps(layout, min_confidence)
        + [
            ("fang", FangFeatures()),
            impute_step(),
            ("scale", StandardScaler()),
            ("svm", svm),
        ]
    )


def make_logreg_baseline(layout="coco18", *, min_confidence=None, **logreg_params):
    """Logistic regression on the normalized 18 coordinates, as a Pipeline.

    A linear reference with the paper MLP's input: how much do the hidden
    layers add? Steps, by name: ``select``, ``normalize``, ``impute``,
    ``scale`` (:class:`~sklearn.preprocessing.StandardScaler`) and
    ``logreg`` (:class:`~sklearn.linear_model.LogisticRegression`,
    multinomial).

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **logreg_params
        Passed to :class:`~sklearn.linear_model.LogisticRegression`;
        ``max_iter`` defaults to 1000 here.

    Returns
    -------
    Pipeline
        The unfitted logistic-regression baseline.

    Examples
    --------
    >>> from skcross import make_logreg_baseline
    >>> list(make_logreg_baseline().named_steps)
    ['select', 'normalize', 'impute', 'scale', 'logreg']
    """
    logreg_params.setdefault("max_iter", 1000)
    return Pipeline(
        pose_steps(layout, min_confidence)
        + [
            impute_step(),
            ("scale", StandardScaler()),
            ("logreg", LogisticRegression(**logreg_params)),
        ]
    )


class _NamedModel(NamedTuple):
    factory: Callable
    aliases: tuple = ()
    grid: dict = {}  # what compare_models searches
    probability_params: dict = {}  # what makes it give probabilities (skcross train)


# The one table of named models (``make_model``, ``skcross compare --models``,
# ``skcross train --model``). The paper fixes the MLP's recipe (Sec. IV-C), so
# there is nothing to search; the baselines get small grids over their
# regularization strength.
_MODELS = {
    "mlp": _NamedModel(make_paper_pipeline, aliases=("paper",)),
    "robust": _NamedModel(make_robust_pipeline),
    "svm": _NamedModel(
        make_svm_baseline, grid={"svm__C": [1.0, 10.0]}, probability_params={"probability": True}
    ),
    "logreg": _NamedModel(
        make_logreg_baseline, grid={"logreg__C": [0.0001, 0.001, 0.01, 0.1, 1.0]}
    ),
}
_ALIASES = {alias: name for name, row in _MODELS.items() for alias in row.aliases}


def available_models():
    """Return the names accepted by :func:`make_model` and :func:`compare_models`.

    Returns
    -------
    tuple of str
        The model names, in the order :func:`compare_models` runs them.

    Examples
    --------
    >>> from skcross import available_models
    >>> available_models()
    ('mlp', 'robust', 'svm', 'logreg')
    """
    return tuple(_MODELS)


def model_names_text():
    """The model names and aliases, for help and errors: ``'mlp', ... (alias 'paper' of 'mlp')``."""
    aliases = ", ".join(f"{alias!r} of {name!r}" for alias, name in _ALIASES.items())
    return ", ".join(map(repr, available_models())) + (f" (alias {aliases})" if aliases else "")


def probability_params(name):
    """The parameters of :func:`make_model` that make the named model give class
    probabilities (``{"probability": True}`` for the SVM, none for the others)."""
    return dict(_MODELS[canonical_model_name(name)].probability_params)


def canonical_model_name(name):
    """The :func:`available_models` name of ``name`` (an alias or itself), or a clear error."""
    canonical = _ALIASES.get(name, name)
    if canonical not in _MODELS:
        raise ValueError(f"Unknown model {name!r}; known models are {model_names_text()}.")
    return canonical


def make_model(name, layout="coco18", *, min_confidence=None, **params):
    """Build the named model's pipeline on raw poses.

    Parameters
    ----------
    name : {"mlp", "robust", "svm", "logreg"}
        ``"mlp"`` (or its alias ``"paper"``): :func:`make_paper_pipeline`; ``"robust"``:
        :func:`make_robust_pipeline`; ``"svm"``:
        :func:`make_svm_baseline`; ``"logreg"``: :func:`make_logreg_baseline`.
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **params
        Passed to the final estimator.

    Returns
    -------
    Pipeline
        The unfitted pipeline of that model.

    Examples
    --------
    >>> from skcross import make_model
    >>> make_model("logreg", C=0.1).get_params()["logreg__C"]
    0.1
    """
    factory = _MODELS[canonical_model_name(name)].factory
    return factory(layout, min_confidence=min_confidence, **params)


def default_param_grid(name):
    """The grid that :func:`compare_models` searches for the named model.

    ``"mlp"`` and ``"robust"`` have empty grids (the paper's fixed recipe,
    fitted as is),
    ``"svm"`` searches ``svm__C`` in ``[1, 10]`` (RBF kernel, ``gamma="scale"``)
    and ``"logreg"`` searches ``logreg__C`` in ``[1e-4, 1e-3, 0.01, 0.1, 1]``. A copy
    is returned, so it can be edited and passed as ``param_grids``.

    Parameters
    ----------
    name : {"mlp", "robust", "svm", "logreg"}
        Model name.

    Returns
    -------
    dict
        Pipeline parameter name -> list of values.

    Examples
    --------
    >>> from skcross import default_param_grid
    >>> default_param_grid("svm")
    {'svm__C': [1.0, 10.0]}
    """
    grid = _MODELS[canonical_model_name(name)].grid
    return {key: list(values) for key, values in grid.items()}
