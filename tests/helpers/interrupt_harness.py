"""Run ``skcross`` with writers that stop in the middle of a file until interrupted.

Used by test_interrupted_runs.py in a subprocess::

    python interrupt_harness.py MARKER N skcross-arguments...

The N-th file written through pandas' ``to_csv``, matplotlib's ``savefig`` or
``Path.write_text`` is left half written; the harness then creates MARKER
(holding that file's name) and sleeps, so the test knows exactly when to send
SIGINT: while a file is being written. Nothing here depends on timing.
"""

import signal
import sys
import time
from pathlib import Path

import matplotlib.figure
import pandas as pd

# set by _run: nothing happens on import (pytest's doctest collection imports this file)
marker = None
nth = None
written = 0
_write_text = Path.write_text


def _stall(path):
    global written
    written += 1
    if written != nth:
        return
    path = Path(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # the file is half written...
    _write_text(marker, str(path))
    time.sleep(300)  # ...when Ctrl-C arrives


def _wrap(method):
    def write(self, target=None, *args, **kwargs):
        result = method(self, target, *args, **kwargs)
        if isinstance(target, (str, Path)):
            _stall(target)
        return result

    return write


def _path_write_text(self, *args, **kwargs):
    result = _write_text(self, *args, **kwargs)
    if self != marker:
        _stall(self)
    return result


def _run(argv):
    global marker, nth
    marker, nth = Path(argv[0]), int(argv[1])
    # a test suite started in the background (``cmd &`` without job control)
    # hands its children SIGINT ignored; a user's Ctrl-C is what is tested
    signal.signal(signal.SIGINT, signal.default_int_handler)
    pd.DataFrame.to_csv = _wrap(pd.DataFrame.to_csv)
    matplotlib.figure.Figure.savefig = _wrap(matplotlib.figure.Figure.savefig)
    Path.write_text = _path_write_text

    from skcross.cli import main  # after the writers are wrapped

    return main(argv[2:])


if __name__ == "__main__":
    sys.exit(_run(sys.argv[1:]))
