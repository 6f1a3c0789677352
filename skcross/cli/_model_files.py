"""Model files read for a command of the ``skcross`` CLI (``predict``, ``tte``):
their errors are one line naming the file, their warnings ``skcross <command>:
warning: ...``."""

import sys
import warnings

from .._io import CommandError

__all__ = ["check_model_file_output", "check_model_path", "load_model_file"]

#: Suffixes of the other files skcross reads and writes (tables, pose results,
#: figures, ONNX graphs, pickles): a model file named so would be taken for one.
_NOT_MODEL_SUFFIXES = frozenset(
    ".csv .parquet .pq .json .txt .png .svg .pdf .onnx .pkl .pickle .joblib".split()
)


def check_model_file_output(path, option):
    """Refuse, before any work, a model-file output named like another kind of file
    (``skcross train --out model.csv`` would write a ZIP archive under a table's name)."""
    suffix = path.suffix.lower()
    if suffix in _NOT_MODEL_SUFFIXES:
        raise CommandError(
            f"{option} {path}: a model file is a ZIP archive (what skcross predict --model "
            f"and skcross.load_model read), not a {suffix} file; name it "
            f"{path.with_suffix('.skcross').name} (.skcross is the model-file suffix)."
        )
    return path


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
    from ..models._files import has_predictor, load_model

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
