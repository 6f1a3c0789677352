"""The ``skcross`` command line.

Each subcommand lives beside the code it drives and registers itself with a
``register(subparsers)`` function in the module listed in ``_SUBCOMMANDS``.
Only the module of the command being run is imported: ``skcross --version``
and ``skcross --help`` list the commands from ``_SUBCOMMANDS`` alone and so
import neither torch nor skorch (nor pandas and scikit-learn).

Errors: a subcommand raises :class:`skcross.cli._common.CommandError` (or
``ValueError`` / ``FileNotFoundError`` / ``OSError``) and ``main`` prints one
line, ``skcross <command>: error: <message>``, and returns 2; ``--debug``
shows the traceback instead. Usage errors (an unknown option, a bad number)
are one line in the same form, exit 2.
"""

import argparse
import importlib
import shlex
import sys

from .._version import __version__

__all__ = ["main"]

# command -> (module providing ``register(subparsers)``, one-line summary for --help)
_SUBCOMMANDS = {
    "data": ("skcross.cli._data", "write a labelled pose table to CSV"),
    "compare": (
        "skcross.cli._compare",
        "compare the paper MLP, the robust MLP and the SVM and logistic-regression baselines",
    ),
    "train": (
        "skcross.cli._train",
        "train a model, print its held-out score and write it to a model file",
    ),
    "predict": (
        "skcross.cli._predict",
        "per-detection crossing states of pose-estimator output (OpenPose, YOLO, ...)",
    ),
    "tte": (
        "skcross.cli._tte",
        "Time-To-Event test: how soon the classifier follows a state change",
    ),
}

# the errors a user can cause and fix (CommandError is a ValueError); anything else is
# a bug and shows its traceback
USER_ERRORS = (ValueError, FileNotFoundError, OSError)


class _Parser(argparse.ArgumentParser):
    """A parser whose usage errors are one line, like the subcommands' own errors.

    Subparsers are built with the parser's class, so ``skcross compare
    --folds 0`` prints ``skcross compare: error: argument --folds: ...``.
    """

    def __init__(self, *args, top=False, **kwargs):
        super().__init__(*args, **kwargs)
        self._top = top

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        if extras and not self._top:
            # a subcommand takes every argument after its name: report them as its own
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(command=None):
    """The argument parser; ``command``'s own arguments are registered, the others listed.

    Every subcommand appears in ``skcross --help``; only ``command`` (if any)
    has its module imported and its arguments added.
    """
    parser = _Parser(
        top=True,
        prog="skcross",
        description="Pedestrian crossing states (C / NC / LONG) from single 2D poses.",
    )
    parser.add_argument("--version", action="version", version=f"skcross {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, summary) in _SUBCOMMANDS.items():
        if name == command:
            importlib.import_module(module).register(subparsers)
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
    return parser


def _command(argv):
    """The subcommand named in ``argv`` (its first argument that is not an option).

    None when top-level help is asked for before any command, so that
    ``skcross --help compare`` lists every command with its summary.
    """
    for arg in argv:
        if arg in ("-h", "--help"):
            return None
        if not arg.startswith("-"):
            return arg
    return None


def main(argv=None):
    """Run the command line; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command(argv))
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    # recorded in the manifest of what the command writes
    args.command_line = shlex.join(["skcross", *map(str, argv)])
    command = " ".join(filter(None, [args.command, getattr(args, "data_command", None)]))
    try:
        return int(args.func(args) or 0)
    except USER_ERRORS as error:
        if args.debug:
            raise
        print(f"skcross {command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"skcross {command}: interrupted; no partial output was kept", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
