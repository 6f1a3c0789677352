"""The named models the comparison harness knows: ``mlp``, ``svm``, ``logreg``."""

from ._baselines import make_logreg_baseline, make_svm_baseline
from ._pipeline import make_paper_pipeline

__all__ = ["available_models", "default_param_grid", "make_model"]

_FACTORIES = {
    "mlp": make_paper_pipeline,
    "svm": make_svm_baseline,
    "logreg": make_logreg_baseline,
}

# The paper fixes the MLP's recipe (Sec. IV-C), so there is nothing to search;
# the baselines get small grids over their regularization strength.
_GRIDS = {
    "mlp": {},
    "svm": {"svm__C": [1.0, 10.0]},
    "logreg": {"logreg__C": [0.0001, 0.001, 0.01, 0.1, 1.0]},
}


def available_models():
    """Names accepted by :func:`make_model` and :func:`compare_models`.

    Examples
    --------
    >>> from skcross import available_models
    >>> available_models()
    ('mlp', 'svm', 'logreg')
    """
    return tuple(_FACTORIES)


def _check_name(name):
    if name not in _FACTORIES:
        raise ValueError(
            f"Unknown model {name!r}; known models are "
            f"{', '.join(map(repr, available_models()))} (or pass your own "
            "estimator as {name: estimator})."
        )


def make_model(name, layout="coco18", *, min_confidence=None, **params):
    """Build the named model's pipeline on raw poses.

    Parameters
    ----------
    name : {"mlp", "svm", "logreg"}
        ``"mlp"``: :func:`make_paper_pipeline`; ``"svm"``:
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

    Examples
    --------
    >>> from skcross import make_model
    >>> make_model("logreg", C=0.1).get_params()["logreg__C"]
    0.1
    """
    _check_name(name)
    return _FACTORIES[name](layout, min_confidence=min_confidence, **params)


def default_param_grid(name):
    """The grid that :func:`compare_models` searches for the named model.

    ``"mlp"`` has an empty grid (the paper's fixed recipe, fitted as is),
    ``"svm"`` searches ``svm__C`` in ``[1, 10]`` (RBF kernel, ``gamma="scale"``)
    and ``"logreg"`` searches ``logreg__C`` in ``[1e-4, 1e-3, 0.01, 0.1, 1]``. A copy
    is returned, so it can be edited and passed as ``param_grids``.

    Parameters
    ----------
    name : {"mlp", "svm", "logreg"}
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
    _check_name(name)
    return {key: list(values) for key, values in _GRIDS[name].items()}
