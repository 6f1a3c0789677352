"""Output files written atomically, run folders replaced whole, checked input tables.

What each function promises is in docs/guarantees.rst ("Outputs are never
inputs", "Interruption", "Reruns"); the docstrings here say how.
"""

import contextlib
import json
import os
import secrets
import shutil
import signal
import threading
from pathlib import Path

from ._version import __version__

__all__ = [
    "MANIFEST",
    "atomic_output",
    "check_not_an_input",
    "check_output_file",
    "check_output_folder",
    "check_table_complete",
    "output_folder",
    "read_table",
    "write_data_table",
    "write_figure",
    "write_json",
    "write_table",
]

# leading "_": Parquet readers (pyarrow datasets) skip it, so a run folder of
# per-video Parquet files still reads as one dataset
MANIFEST = "_manifest.json"


def _hidden(path, suffix):
    """A new hidden name beside ``path`` (``.<name>.<random><suffix>``), its missing
    parent folders created (as for every skcross output); the writer creates it,
    so it gets the umask as any file of the user's (64 random bits: no two runs
    pick the same name)."""
    path.absolute().parent.mkdir(parents=True, exist_ok=True)
    return path.parent / f".{path.name}.{secrets.token_hex(8)}{suffix}"


def _hidden_folder(path, suffix):
    """A new empty folder beside ``path``, hidden, mode 0777 less the umask."""
    folder = _hidden(path, suffix)
    with _errors_name_the_output({folder: path}):  # the user's name, not ours
        folder.mkdir(mode=0o777)
    return folder


def _user_named(error, temporaries):
    """``error`` (an OSError) with each temporary name in it replaced by the name
    the user gave; None when it names none of them. ``temporaries`` maps a
    temporary path to its final path; a path inside a temporary folder maps to
    the same path inside the final folder."""

    def final(text):
        for tmp, target in temporaries.items():
            text = text.replace(str(tmp), str(target))
        return text

    if error.errno is not None and error.strerror and error.filename is not None:
        name = final(os.fspath(error.filename))
        if name != os.fspath(error.filename):  # keeps the errno and the type
            return type(error)(error.errno, error.strerror, name)
    text = final(str(error))
    return None if text == str(error) else OSError(text)


@contextlib.contextmanager
def _errors_name_the_output(temporaries):
    """OSErrors raised inside name the user's output, never a temporary name."""
    try:
        yield
    except OSError as error:
        renamed = _user_named(error, temporaries)
        if renamed is None:
            raise
        raise renamed from None


@contextlib.contextmanager
def atomic_output(path, *, suffix=None):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    Missing parent folders are created. On any exception (including
    ``KeyboardInterrupt``) the temporary file is removed and ``path`` is left
    as it was.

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
    tmp = _hidden(path, f".part{path.suffix if suffix is None else suffix}")
    try:
        # the temporary name is the program's business: an error names the user's path
        with _errors_name_the_output({tmp: path}):
            yield tmp
            os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_table(table, path, **kwargs):
    """Write a DataFrame as CSV or Parquet (by the suffix of ``path``), atomically."""
    path = Path(path)
    with atomic_output(path) as tmp:
        _write_content(table, tmp, path, **kwargs)
    return path


def _write_content(table, tmp, path, **kwargs):
    if _is_parquet(path):
        table.to_parquet(tmp, **kwargs)
    else:
        kwargs.setdefault("index", False)
        table.to_csv(tmp, **kwargs)


def write_figure(figure, path, **kwargs):
    """Save a matplotlib figure atomically (format from the suffix of ``path``)."""
    path = Path(path)
    kwargs.setdefault("dpi", 120)
    with atomic_output(path) as tmp:
        figure.savefig(tmp, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path


def _is_parquet(path):
    return Path(path).suffix.lower() in (".parquet", ".pq")


def _writable_ancestor(path):
    """Raise unless the nearest existing ancestor of ``path`` is a writable folder."""
    parent = Path(path).absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"cannot write {path}: {parent} is not a folder.")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {path}: no permission to write in {parent}.")


def check_output_file(path, what="output file"):
    """Check, before any work, that ``path`` can be written as a file.

    Raises ``ValueError`` if it is a folder or its folder cannot be
    written (missing parent folders are created when the file is written).
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{what} {path} is a folder; give a file name.")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{what} {path} exists and cannot be overwritten.")
    _writable_ancestor(path)
    return path


def _same_file(a, b):
    """Whether two paths name one existing file (a hard link, a symlink or the same name)."""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist
        return False


def check_not_an_input(output, inputs, *, option="--out", folder=False):
    """Refuse, before any work, an output that would overwrite or hold an input.

    The one rule of every command: "No command destroys its input" in
    docs/guarantees.rst says what is refused.

    Parameters
    ----------
    output : path-like
        The output file or folder.
    inputs : iterable of (str, path-like or None)
        Each input's option (``"--data"``, ``"the input"``) and path; None
        entries (options not given) are skipped.
    option : str, default="--out"
        How errors name the output.
    folder : bool, default=False
        Whether ``output`` is a folder the run replaces whole.

    Raises
    ------
    ValueError
        Naming the output, the input and what to do instead.
    """
    output = Path(output)
    out = output.resolve()
    for name, source in inputs:
        if source is None:
            continue
        source = Path(source)
        path = source.resolve()
        if out == path or _same_file(output, source):
            raise ValueError(
                f"{option} {output} is the {name} {source}: writing it would destroy the "
                "input; give another output name."
            )
        if source.is_dir() and out.is_relative_to(path):
            raise ValueError(
                f"{option} {output} is inside the {name} folder {source}, which this "
                "command reads (it could overwrite an input file, and a later run would "
                "read it as input); write it elsewhere."
            )
        if folder and path.is_relative_to(out):
            raise ValueError(
                f"{option} {output} is replaced whole by each run, and it holds the {name} "
                f"{source}; give another output folder."
            )
    return output


def check_output_folder(path):
    """Check, before any work, that a run may be written to the folder ``path``.

    It may be missing, empty, or hold exactly one earlier skcross run ("An
    output folder holds exactly one run" in docs/guarantees.rst); anything else
    is refused with ``ValueError``.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"output folder {path} is a file; give a folder name.")
    _writable_ancestor(path / MANIFEST)
    if not path.is_dir():
        return path
    present = sorted(p.name for p in path.iterdir())
    if not present:
        return path
    listed = _manifest_entries(path / MANIFEST)
    if listed is None:
        raise ValueError(
            f"output folder {path} holds files no skcross run wrote ({_some(present)}) "
            "and no _manifest.json; give a new or empty folder."
        )
    foreign = [name for name in present if name not in listed and name != MANIFEST]
    if foreign:
        raise ValueError(
            f"output folder {path} holds files its _manifest.json does not list "
            f"({_some(foreign)}); move them away or give a new folder."
        )
    return path


def _some(names, n=3):
    return ", ".join(names[:n]) + (f" and {len(names) - n} more" if len(names) > n else "")


def _manifest_entries(path):
    """The files a manifest lists, ``{name: entry}``; None when there is no valid manifest."""
    try:
        manifest = json.loads(Path(path).read_text(encoding="utf-8"))
        return {entry["name"]: entry for entry in manifest["files"]}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _file_record(path):
    """Name and size of a written file: a copy cut short, even at a row boundary, has
    another size."""
    return {"name": Path(path).name, "bytes": Path(path).stat().st_size}


def _manifest(records, command):
    return {"written_by": f"skcross {__version__}", "command": command, "files": records}


def _dump_json(path, data):
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def write_json(data, path):
    """Write ``data`` to ``path`` as indented JSON, through a temporary name and a rename."""
    with atomic_output(path) as tmp:
        _dump_json(tmp, data)


@contextlib.contextmanager
def _no_interrupt():
    """Hold Ctrl-C back while a few renames run, so they happen all or none.

    Kept: without it, Ctrl-C between the two renames of a run folder loses the
    previous run (tests/test_io.py). A Python handler, not a signal mask: the
    kernel gives SIGINT to any thread that does not block it (torch's, say)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda *_: caught.append(True))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:  # now the renames are done
            signal.raise_signal(signal.SIGINT)


@contextlib.contextmanager
def output_folder(path, *, command=None):
    """Yield a fresh staging folder; on success it replaces ``path`` whole.

    The files written into the staging folder get a ``_manifest.json``; then
    the staging folder is renamed to ``path`` and the previous run there (as
    checked by :func:`check_output_folder`) is removed. On any exception,
    including ``KeyboardInterrupt``, the staging folder is deleted and
    ``path`` is left as it was.

    Parameters
    ----------
    path : str or path-like
        The output folder.
    command : str, optional
        Recorded in the manifest (e.g. the command line).

    Yields
    ------
    pathlib.Path
        The staging folder to write the run's files into.
    """
    path = check_output_folder(path)
    staging = _hidden_folder(path, ".part")
    try:
        with _errors_name_the_output({staging: path}):
            yield staging
            records = [_file_record(p) for p in sorted(staging.iterdir()) if p.is_file()]
            write_json(_manifest(records, command), staging / MANIFEST)
            _replace_folder(staging, path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _replace_folder(new, path):
    """Put the folder ``new`` in place of ``path`` (removing the old one), all or nothing."""
    old = None
    if path.exists():
        old = _hidden_folder(path, ".old")
    try:
        with _no_interrupt():
            if old is not None:
                os.replace(path, old / path.name)
            try:
                os.replace(new, path)
            except BaseException:
                if old is not None:  # put the previous run back
                    os.replace(old / path.name, path)
                raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _sidecar(path):
    path = Path(path)
    return path.with_name(path.name + ".manifest.json")


def write_data_table(table, path, *, command=None, **kwargs):
    """Write a table atomically with a sidecar manifest ``<name>.manifest.json``
    (its size and rows), both renamed together ("Reruns" in docs/guarantees.rst)."""
    path = Path(path)
    temporaries = {_hidden(p, f".part{p.suffix}"): p for p in (path, _sidecar(path))}
    table_tmp, sidecar_tmp = temporaries
    try:
        with _errors_name_the_output(temporaries):
            _write_content(table, table_tmp, path, **kwargs)
            record = {**_file_record(table_tmp), "name": path.name, "rows": len(table)}
            _dump_json(sidecar_tmp, _manifest([record], command))
            with _no_interrupt():
                for tmp, final in temporaries.items():
                    os.replace(tmp, final)
    except BaseException:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)
        raise
    return path


def _recorded(path):
    """The manifest record of ``path``: from its sidecar or its run folder's manifest."""
    for manifest_path in (_sidecar(path), path.parent / MANIFEST):
        if manifest_path.is_file():
            entries = _manifest_entries(manifest_path)
            if entries is None:
                raise ValueError(f"{manifest_path} is not a valid skcross manifest.")
            if path.name in entries:
                return entries[path.name], manifest_path
    return None, None


def check_table_complete(path):
    """Refuse a CSV or Parquet table that was cut short (or changed after skcross
    wrote it): the one rule of :func:`read_table` and ``skcross predict``, as
    "Reruns" in docs/guarantees.rst says (Parquet files carry their own footer,
    which pyarrow checks).

    Raises
    ------
    ValueError
        If the file does not match its manifest, or a CSV ends mid-row.
    """
    path = Path(path)
    record, manifest_path = _recorded(path)
    if record is not None:
        size = path.stat().st_size
        if size != record["bytes"]:
            raise ValueError(
                f"{path} does not match {manifest_path} ({size:,} bytes, "
                f"{record['bytes']:,} recorded): it was cut short or changed after "
                "skcross wrote it; write it again."
            )
    elif not _is_parquet(path) and path.stat().st_size:
        with open(path, "rb") as f:
            f.seek(-1, os.SEEK_END)
            last = f.read(1)
        if last not in (b"\n", b"\r"):
            raise ValueError(
                f"{path} ends in the middle of a row (no newline at its end): it looks "
                "cut short. If it is complete, end it with a newline."
            )


def read_table(path, what="data file"):
    """Read a CSV or Parquet table, refusing a file that was cut short
    (:func:`check_table_complete`).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file does not match its manifest, or a CSV ends mid-row.
    """
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    check_table_complete(path)
    try:
        if _is_parquet(path):
            return pd.read_parquet(path)
        return pd.read_csv(path)
    # ValueError: pyarrow's ArrowInvalid (e.g. no Parquet footer) names no file
    except (UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable {what} ({exc}).") from None
