"""Trained models: model files safe to share, the built-in model, training.

- :func:`save_model` / :func:`load_model` / :func:`read_model_metadata`: a
  model file is a ZIP of ``metadata.json`` and the estimator stored with
  :mod:`skops.io`, so loading one runs no code from it, and of the compiled
  predictor's JSON and ``.npy`` arrays, which ``load_model()`` reads by
  default with numpy alone (``kind="pipeline"``: the estimator, through
  skops; see :mod:`skcross.models._files`);
- ``load_model()`` without a path: the built-in model, shipped in the
  package, trained by :data:`BUILTIN_RECIPE` (:func:`build_builtin_model`;
  rebuild it with ``python -m skcross.models.build_builtin``);
- :func:`make_trainable_model` / :func:`train_model`: what ``skcross train``
  does, a pedestrian-grouped held-out score and then a fit on all the data.
"""

import lazy_loader as _lazy

__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_builtin": ["BUILTIN_RECIPE", "build_builtin_model"],
        "_files": [
            "BUILTIN_MODEL",
            "load_model",
            "read_model_metadata",
            "save_model",
        ],
        "_training": ["make_trainable_model", "train_model"],
    },
)

__all__ = [
    "BUILTIN_MODEL",
    "BUILTIN_RECIPE",
    "build_builtin_model",
    "load_model",
    "make_trainable_model",
    "read_model_metadata",
    "save_model",
    "train_model",
]
