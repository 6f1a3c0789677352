"""Model files read for a command of the ``skcross`` CLI (``predict``, ``tte``):
their errors are one line naming the file, their warnings ``skcross <command>:
warning: ...``."""

import sys
import warnings

from .._io import CommandError

__all__ = ["check_model_path", "load_model_file"]


def check_model_path(path):
    """A ``--model`` path that is not a file, refused (None: the built-in model)."""
    if path is not None and not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file.")


def load_model_file(path, *, command, any_version=False, predictor=False):
    """The fitted model of a model file (the built-in one for None) for the CLI
    ``command``, and how errors name it; file problems name the file, other load
    warnings are printed as ``skcross <command>: warning: ...``. With
    ``predictor=True``, the file's compiled predictor when it has one (read with
    numpy alone: no skops, torch or scikit-learn), else its pipeline."""
    from .._persistence import InconsistentSkcrossVersionWarning
    from ._files import has_predictor, load_model

    check_model_path(path)
    name = "the built-in model" if path is None else str(path)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            light = predictor and has_predictor(path)
            model = load_model(path, kind="predictor" if light else "pipeline")
    except (ValueError, KeyError, OSError) as error:
        message = str(error)
        raise CommandError(message if str(path) in message else f"{path}: {message}") from None
    for warning in caught:
        if issubclass(warning.category, InconsistentSkcrossVersionWarning) and not any_version:
            raise CommandError(f"{warning.message} (--any-version uses it anyway)")
        print(f"skcross {command}: warning: {warning.message}", file=sys.stderr)
    return model, name
