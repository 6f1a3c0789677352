"""The built-in model: its training recipe and how to rebuild it.

The model file ``skcross/models/builtin/default.skcross`` ships inside the
package, so ``skcross.load_model()`` and ``skcross predict`` work at once:
nothing is downloaded at run time (the package must work offline and in CI),
and no one waits minutes for a first-use training run or needs a writable
cache folder. Its 27 -> 256 -> 256 -> 3 net (18 coordinates and 9 missing-keypoint
indicators in) is about 74k float32 parameters, so the file is about 0.3 MB.

Rebuild it (after changing the recipe, the pipeline or the version)::

    python -m skcross.models.build_builtin

which trains :data:`BUILTIN_RECIPE` on :func:`skcross.datasets.load_synthetic`
(about 3 minutes on 2 cores) and writes the file atomically. The same recipe
gives the same weights.
"""

__all__ = ["BUILTIN_RECIPE", "build_builtin_model"]

#: How the built-in model is trained. ``model`` is a ``skcross train --model``
#: name: the recommended pipeline for real, partial poses (make_robust_pipeline).
BUILTIN_RECIPE = {
    "model": "robust",
    "layout": "coco18",
    "params": {},
    "data": "skcross.datasets.load_synthetic(as_frame=True, random_state=0)",
    "data_seed": 0,
    "test_size": 0.2,
    "random_state": 0,
}


def build_builtin_model(recipe=None):
    """Train the built-in model by its recipe; returns ``(model, metadata)``.

    Parameters
    ----------
    recipe : dict, optional
        Defaults to :data:`BUILTIN_RECIPE`; a changed copy trains a variant
        (tests use a tiny net).

    Returns
    -------
    model : Pipeline
        Fitted on all of the synthetic data set.
    metadata : dict
        Data summary, held-out scores (a pedestrian-grouped split) and the
        recipe, for :func:`skcross.save_model`.

    Examples
    --------
    >>> from skcross.models import BUILTIN_RECIPE, build_builtin_model
    >>> tiny = dict(BUILTIN_RECIPE, model="logreg")
    >>> model, meta = build_builtin_model(tiny)
    >>> meta["recipe"]["model"], meta["data"]["n_poses"]
    ('logreg', 12756)
    """
    from ..datasets import load_synthetic
    from ._training import make_trainable_model, train_model

    recipe = dict(BUILTIN_RECIPE if recipe is None else recipe)
    # a table, so that the model (and its metadata) knows its input columns by name
    data = load_synthetic(as_frame=True, random_state=recipe["data_seed"], layout=recipe["layout"])
    model = make_trainable_model(
        recipe["model"],
        recipe["layout"],
        params=recipe["params"],
        random_state=recipe["random_state"],
    )
    return train_model(
        model,
        data.data,
        data.target.to_numpy(dtype=object),
        data.groups.to_numpy(),
        test_size=recipe["test_size"],
        random_state=recipe["random_state"],
        description=f"synthetic default data set, {recipe['data']}",
        recipe=recipe,
    )
