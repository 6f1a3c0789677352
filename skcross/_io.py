"""Output files written atomically, and the one error type of the command line.

Every file the package writes goes through :func:`atomic_output`: the content
is written to a temporary name in the same folder and renamed over the target
only once it is complete, so an interrupted run (Ctrl-C, a crash, a full disk)
never leaves a truncated file under the final name.
"""

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["CommandError", "atomic_output", "atomic_output_dir", "write_figure", "write_table"]


class CommandError(Exception):
    """A problem the command line reports in one line and exits 2 for.

    Raise it (or ``ValueError`` / ``FileNotFoundError``) from a subcommand;
    ``skcross`` prints ``skcross <command>: error: <message>`` without a
    traceback unless ``--debug`` is given.
    """


@contextlib.contextmanager
def atomic_output(path, *, suffix=None):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    On any exception (including ``KeyboardInterrupt``) the temporary file is
    removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or path-like
        The final file name.
    suffix : str, optional
        Suffix of the temporary name (default: the suffix of ``path``, so that
        writers that pick a format by extension still do).

    Yields
    ------
    pathlib.Path
        Where to write the content.
    """
    path = Path(path)
    suffix = path.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".part{suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_output_dir(path):
    """Yield a temporary folder beside ``path``; rename it to ``path`` on success.

    ``path`` must not exist, or be an empty folder (which is replaced). On
    any exception the temporary folder and its content are removed and
    ``path`` is left as it was.
    """
    path = Path(path)
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise CommandError(f"{path} exists and is not an empty folder; choose a new one.")
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent))
    try:
        yield tmp
        if path.exists():
            path.rmdir()
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_table(table, path, **kwargs):
    """Write a DataFrame as CSV or Parquet (by the suffix of ``path``), atomically."""
    path = Path(path)
    with atomic_output(path) as tmp:
        if path.suffix.lower() in (".parquet", ".pq"):
            table.to_parquet(tmp, **kwargs)
        else:
            kwargs.setdefault("index", False)
            table.to_csv(tmp, **kwargs)
    return path


def write_figure(figure, path, **kwargs):
    """Save a matplotlib figure atomically (format from the suffix of ``path``)."""
    path = Path(path)
    kwargs.setdefault("dpi", 120)
    with atomic_output(path) as tmp:
        figure.savefig(tmp, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path
