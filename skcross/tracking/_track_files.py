"""The built-in track model's file: a fitted :class:`TrackStateClassifier` as JSON.

A track model is a few hundred numbers (a logistic regression on its track
features), so it is stored as plain JSON (no pickle): its parameters, its
fitted arrays and how it was trained.
"""

import json
from pathlib import Path

import numpy as np

from .._io import atomic_output

__all__ = ["BUILTIN_TRACK_MODEL", "load_track_model", "save_track_model"]

#: The file ``skcross predict --smoother track`` uses (``python -m
#: skcross.tracking.build_track_model`` writes it).
BUILTIN_TRACK_MODEL = Path(__file__).parent / "builtin" / "track_model.json"

_FORMAT = "skcross-track-model"
_ARRAYS = ("classes_", "coef_", "intercept_", "prior_", "mean_", "scale_")
_VALUES = ("feature_names_", "n_unlabelled_", "n_no_state_", "n_features_in_", "feature_names_in_")


def save_track_model(model, path, *, metadata=None):
    """Write a fitted :class:`TrackStateClassifier` to a JSON file, atomically.

    Parameters
    ----------
    model : TrackStateClassifier
        Fitted.
    path : str or path-like
        The file to write.
    metadata : dict, optional
        JSON-able facts stored with it (e.g. how it was trained).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from skcross.tracking import load_track_model, save_track_model
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = save_track_model(load_track_model(), Path(folder) / "track.json")
    ...     load_track_model(path).classes_.tolist()
    ['C', 'LONG', 'NC']
    """
    params = model.get_params()
    params = {k: list(v) if isinstance(v, tuple) else v for k, v in params.items()}
    state = {a: np.asarray(getattr(model, a)).tolist() for a in _ARRAYS}
    for name in _VALUES:
        value = getattr(model, name)
        state[name] = value.tolist() if isinstance(value, np.ndarray) else value
    content = {"format": _FORMAT, "params": params, "state": state, "metadata": metadata or {}}
    path = Path(path)
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(content, indent=1, sort_keys=True) + "\n")
    return path


def load_track_model(path=None, *, return_metadata=False):
    """Read a track model file (default: the built-in track model).

    Parameters
    ----------
    path : str or path-like, optional
        A file of :func:`save_track_model`; default
        :data:`BUILTIN_TRACK_MODEL`.
    return_metadata : bool, default=False
        Also return the file's metadata.

    Returns
    -------
    model : TrackStateClassifier
        Fitted.
    metadata : dict
        Only with ``return_metadata=True``.

    Examples
    --------
    >>> from skcross.tracking import load_track_model
    >>> model = load_track_model()
    >>> model.classes_.tolist()
    ['C', 'LONG', 'NC']
    """
    from ._track_model import TrackStateClassifier

    path = Path(BUILTIN_TRACK_MODEL if path is None else path)
    try:
        content = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"{path}: not a readable track model file ({error}).") from None
    if not isinstance(content, dict) or content.get("format") != _FORMAT:
        raise ValueError(f"{path}: not a track model file (format {_FORMAT!r}).")
    params = dict(content["params"])
    # files written before the aspect-ratio feature have none
    params.setdefault("aspect", False)
    for key in ("classes", "box", "half_lives"):
        if params.get(key) is not None:
            params[key] = tuple(params[key])
    model = TrackStateClassifier(**params)
    state = content["state"]
    for name in _ARRAYS:
        setattr(model, name, np.asarray(state[name], dtype=object if name == "classes_" else float))
    for name in _VALUES:
        value = state[name]
        setattr(
            model, name, np.asarray(value, dtype=object) if name == "feature_names_in_" else value
        )
    return (model, content["metadata"]) if return_metadata else model
