"""The ``skcross`` command line: one private module per command, over the public API.

Nothing outside this package imports it, but ``python -m skcross``.
"""

from ._main import main

__all__ = ["main"]
