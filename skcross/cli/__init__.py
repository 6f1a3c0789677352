"""The ``skcross`` command line: one private module per command, each a thin layer
over the public API. No library module imports it; no ``__all__``: no API of its own."""

from ._main import main  # noqa: F401
