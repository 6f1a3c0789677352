"""Run ``skcross`` whose MLP training signals the test once it is under way.

Used by test_training_interrupted.py in a subprocess::

    python fit_interrupt_harness.py MARKER skcross-arguments...

After the first finished epoch of any PoseMLPClassifier fit the harness
creates MARKER; training goes on (a long run), and the test sends SIGINT
while it does, as a user's Ctrl-C would. Nothing here depends on timing.
"""

import signal
import sys
from pathlib import Path

marker = None  # set by _run: nothing happens on import (doctest collection imports this)


def _run(argv):
    global marker
    marker = Path(argv[0])
    # a test suite started in the background hands its children SIGINT ignored
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from skcross.estimators import _mlp

    on_epoch_end = _mlp._StopOnNonFiniteLoss.on_epoch_end

    def signal_the_test(self, net, **kwargs):
        on_epoch_end(self, net, **kwargs)
        if not marker.exists():
            marker.write_text(str(len(net.history)))

    _mlp._StopOnNonFiniteLoss.on_epoch_end = signal_the_test
    from skcross.cli import main

    return main(argv[1:])


if __name__ == "__main__":
    sys.exit(_run(sys.argv[1:]))
