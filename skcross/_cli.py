"""The ``skcross`` command line.

Each subcommand lives beside the code it drives and registers itself with a
``register(subparsers)`` function in the modules listed in ``_SUBCOMMANDS``.
"""

import argparse
import importlib
import sys

from ._version import __version__

__all__ = ["main"]

# modules that provide ``register(subparsers)``; each adds one subcommand
_SUBCOMMANDS = ["skcross.datasets._cli", "skcross.model_selection._cli"]


def build_parser():
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="skcross",
        description="Pedestrian crossing states (C / NC / LONG) from single 2D poses.",
    )
    parser.add_argument("--version", action="version", version=f"skcross {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _SUBCOMMANDS:
        importlib.import_module(module).register(subparsers)
    return parser


def main(argv=None):
    """Run the command line; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
