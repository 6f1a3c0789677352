"""What every command shares: argument types, model-file options and :class:`CommandError`.

A bad number is an argparse usage error (one line, exit 2) before any work, never a
silent default (``--folds 0`` is refused, not read as 5); a model file's problems are
one line naming it, its warnings ``skcross <command>: warning: ...``.
"""

import argparse
import math
import sys
import warnings

from .._version import InconsistentSkcrossVersionWarning
from ..models._files import has_predictor, load_model

__all__ = [
    "CommandError",
    "DefaultsOnceFormatter",
    "check_model_file_output",
    "check_model_path",
    "fraction",
    "int_at_least",
    "load_model_file",
    "n_jobs",
    "nonnegative_float",
    "nonnegative_int",
    "number_type",
    "positive_float",
    "positive_int",
]


class CommandError(ValueError):
    """A problem the command line reports in one line and exits 2 for.

    Raise it (or ``ValueError`` / ``FileNotFoundError``) from a subcommand;
    ``skcross`` prints ``skcross <command>: error: <message>`` without a
    traceback unless ``--debug`` is given. A ``ValueError``, so that
    ``skcross.cli._main`` catches it without importing this module.
    """


def _integer(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer; got {text!r}") from None


def int_at_least(minimum):
    """An argparse type: an integer of at least ``minimum``."""

    def parse(text):
        value = _integer(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}; got {value}")
        return value

    parse.__name__ = f"int_at_least_{minimum}"
    return parse


positive_int = int_at_least(1)
nonnegative_int = int_at_least(0)


def number_type(accepts, rule):
    """An argparse type: a finite number that ``accepts`` (a test), else ``must be <rule>``."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number; got {text}")
        if not accepts(value):
            raise argparse.ArgumentTypeError(f"must be {rule}; got {text}")
        return value

    parse.__doc__ = f"An argparse type: a finite number {rule}."
    return parse


positive_float = number_type(lambda v: v > 0, "above 0")
nonnegative_float = number_type(lambda v: v >= 0, "at least 0")
fraction = number_type(lambda v: 0 <= v <= 1, "between 0 and 1")


def n_jobs(text):
    """An argparse type: joblib's ``n_jobs``, a positive integer or -1 (all cores)."""
    value = _integer(text)
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"must be a positive integer or -1; got {value}")
    return value


class DefaultsOnceFormatter(argparse.HelpFormatter):
    """Adds ``(default: X)`` to an option's help, unless it already names its default.

    Options without a value (flags) or with a None default are left alone.
    """

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "default" in text or default is None or default is False or default == argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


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
