"""Argument types of the command line: each number is checked when it is parsed.

A bad value is an argparse usage error (one line, exit 2) before any work,
never a silent fallback to a default (``--folds 0`` is refused, not read as 5).
"""

import argparse
import math

__all__ = [
    "DefaultsOnceFormatter",
    "capped_n_jobs",
    "fraction",
    "int_at_least",
    "n_jobs",
    "nonnegative_float",
    "nonnegative_int",
    "positive_float",
    "positive_int",
]


def int_at_least(minimum):
    """An argparse type: an integer of at least ``minimum``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer; got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}; got {value}")
        return value

    parse.__name__ = f"int_at_least_{minimum}"
    return parse


positive_int = int_at_least(1)
nonnegative_int = int_at_least(0)


def _number(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number; got {text}")
    return value


def positive_float(text):
    """An argparse type: a finite number greater than 0."""
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be above 0; got {text}")
    return value


def nonnegative_float(text):
    """An argparse type: a finite number of at least 0."""
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0; got {text}")
    return value


def fraction(text):
    """An argparse type: a number from 0 to 1."""
    value = _number(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1; got {text}")
    return value


def n_jobs(text):
    """An argparse type: joblib's ``n_jobs``, a positive integer or -1 (all cores)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer; got {text!r}") from None
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"must be a positive integer or -1; got {value}")
    return value


def capped_n_jobs(n_jobs, n_tasks, *, command, tasks, local=True, more=False):
    """The workers to start for ``--n-jobs``: at most the tasks there are and (for
    local workers) the cores; a line on stderr says so when that is fewer than
    asked (``--n-jobs 48`` for 3 videos on 2 cores starts 2). ``-1`` asks for
    every core; None is 1. The one rule of ``skcross compare`` and ``predict``.

    Parameters
    ----------
    n_jobs : int or None
        The parsed ``--n-jobs`` (:func:`n_jobs`).
    n_tasks : int
        How many independent pieces of work there are.
    command : str
        ``skcross <command>`` prefixes the line.
    tasks : str
        What the pieces are, plural (``"videos"``).
    local : bool, default=True
        Whether the workers are processes of this machine (not a Dask cluster's).
    more : bool, default=False
        There are more than ``n_tasks`` tasks (only so many were looked at).
    """
    import sys

    from joblib import cpu_count

    if n_jobs is None:
        return 1
    if not local and n_jobs == -1:
        return -1  # every worker of the cluster: it schedules the work
    limits = {tasks: max(n_tasks, 1)}
    counted = {tasks: f"{max(n_tasks, 1)}{'+' if more else ''}"}
    if local:
        limits["cores"] = cpu_count()
        counted["cores"] = str(limits["cores"])
    wanted = limits["cores"] if n_jobs == -1 else n_jobs
    used = min(wanted, *limits.values())
    if used < wanted:
        why = ", ".join(f"{count} {name}" for name, count in counted.items())
        print(
            f"skcross {command}: --n-jobs {n_jobs}: starting {used} worker(s) ({why}).",
            file=sys.stderr,
        )
    return used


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
